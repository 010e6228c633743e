"""biped.envs: registration, the optional dependency, and the README's Gymnasium section."""

import contextlib
import io
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import biped.envs  # noqa: E402
from biped.envs import gains as gains_module  # noqa: E402
from biped.envs import torque as torque_module  # noqa: E402
from biped.envs.torque import OBSERVATION  # noqa: E402

# The Gymnasium section moved from the README into the RL tutorial of the docs.
README = Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "rl.md"


def _gym_section() -> str:
    text = README.read_text()
    start = text.index("## Plug it in: Gymnasium")
    return text[start : text.index("\n## ", start + 1)]


@pytest.mark.slow
def test_importing_biped_does_not_need_gymnasium():
    code = "import sys; sys.modules['gymnasium'] = None; import biped; biped.simulate('p0', duration=0.1)"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


@pytest.mark.slow
def test_importing_biped_envs_without_gymnasium_says_how_to_install_it():
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "try:\n    import biped.envs\nexcept ImportError as exc:\n    print(exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip().splitlines() == ["biped.envs needs gymnasium: pip install 'biped[gym]'"]


@pytest.mark.parametrize("env_id, cls", [(biped.envs.TORQUE_ID, "PassiveBipedEnv"), (biped.envs.GAINS_ID, "PassiveBipedGainsEnv")])
def test_both_ids_are_registered_and_made_by_gymnasium(env_id, cls):
    env = gymnasium.make(env_id)
    assert type(env.unwrapped).__name__ == cls
    assert "render_fps" in env.unwrapped.metadata
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and isinstance(info, dict)
    env.close()


def test_readme_examples_run_and_print_what_the_readme_says():
    section = _gym_section()
    blocks = re.findall(r"```(python|text)\n(.*?)```", section, re.S)
    pairs = [(code, out) for (kind, code), (next_kind, out) in zip(blocks, blocks[1:]) if kind == "python" and next_kind == "text"]
    assert len(pairs) == 2
    torque_example = pairs[0][0]
    assert len([line for line in torque_example.splitlines() if line.strip()]) == 10  # "ten lines"
    namespace: dict = {}
    for code, expected in pairs:
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            exec(compile(code, str(README), "exec"), namespace)
        assert printed.getvalue() == expected


@pytest.mark.parametrize("doc", ["readme", "module"], ids=["README", "torque.py docstring"])
def test_the_observation_tables_list_the_observation_vector(doc):
    text = _gym_section() if doc == "readme" else torque_module.__doc__
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| ([^|]+) \| ([^|]+) \|$", text, re.M)
    assert [(int(i), name, unit.strip(), meaning.strip()) for i, name, unit, meaning in rows] == [
        (i, *entry) for i, entry in enumerate(OBSERVATION)
    ]


def test_the_readme_states_the_torque_limits_and_episode_length_of_the_defaults():
    section = _gym_section()
    env = biped.envs.PassiveBipedEnv()
    spec = env.sim.robot
    assert f"±{spec.hip_torque_limit:g} N m hips, ±{spec.ankle_torque_limit:g} N m ankles" in section
    assert f"({env.max_episode_steps} steps)" in section
    assert np.array_equal(gains_module.LOW, biped.envs.PassiveBipedGainsEnv().action_space.low)
