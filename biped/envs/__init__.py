"""Gymnasium environments of the biped; importing this package registers them.

* ``biped/PassiveBiped-v0`` (:class:`biped.envs.torque.PassiveBipedEnv`): the
  robot at the torque level, one step per 3 ms control tick; the agent plays
  the paper's controller.
* ``biped/PassiveBipedResidual-v0``
  (:class:`biped.envs.residual.PassiveBipedResidualEnv`): a gain set's
  controller walks, the agent adds bounded residual torques on top.
* ``biped/PassiveBipedGains-v0`` (:class:`biped.envs.gains.PassiveBipedGainsEnv`):
  the paper's task, the 13 gains in, one whole walk per step, F_t out.

Gymnasium is an optional dependency (``pip install 'biped[gym]'``): nothing
else in biped imports this package, so ``import biped`` works without it.
The environments truncate their own episodes (``max_episode_duration``), so
they are registered without ``max_episode_steps``: a TimeLimit wrapper would
not follow a changed duration.
"""

try:
    import gymnasium
except ImportError:  # one line that names the fix
    raise ImportError("biped.envs needs gymnasium: pip install 'biped[gym]'") from None

from biped.envs.gains import PassiveBipedGainsEnv
from biped.envs.residual import PassiveBipedResidualEnv
from biped.envs.torque import PassiveBipedEnv

TORQUE_ID = "biped/PassiveBiped-v0"
RESIDUAL_ID = "biped/PassiveBipedResidual-v0"
GAINS_ID = "biped/PassiveBipedGains-v0"

#: Every registered id and its entry point (tests iterate over it).
ENVIRONMENTS = {
    TORQUE_ID: "biped.envs.torque:PassiveBipedEnv",
    RESIDUAL_ID: "biped.envs.residual:PassiveBipedResidualEnv",
    GAINS_ID: "biped.envs.gains:PassiveBipedGainsEnv",
}

for _id, _entry_point in ENVIRONMENTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry_point)

__all__ = ["ENVIRONMENTS", "GAINS_ID", "RESIDUAL_ID", "TORQUE_ID", "PassiveBipedEnv", "PassiveBipedGainsEnv", "PassiveBipedResidualEnv"]
