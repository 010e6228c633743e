"""Gymnasium environments of the biped; importing this package registers them.

* ``biped/PassiveBiped-v0`` (:class:`biped.envs.torque.PassiveBipedEnv`): the
  robot at the torque level, one step per 3 ms control tick; the agent plays
  the paper's controller.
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
from biped.envs.torque import PassiveBipedEnv

TORQUE_ID = "biped/PassiveBiped-v0"
GAINS_ID = "biped/PassiveBipedGains-v0"

for _id, _entry_point in (
    (TORQUE_ID, "biped.envs.torque:PassiveBipedEnv"),
    (GAINS_ID, "biped.envs.gains:PassiveBipedGainsEnv"),
):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry_point)

__all__ = ["GAINS_ID", "TORQUE_ID", "PassiveBipedEnv", "PassiveBipedGainsEnv"]
