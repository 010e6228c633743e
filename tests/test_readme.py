"""The README's promises that a file can check: its test command is what CI runs, and every
figure and file it points at exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_ci_runs_exactly_the_readmes_test_command():
    commands = [line for line in README.splitlines() if line.startswith("python3 -m venv .venv") and "pytest" in line]
    assert len(commands) == 1, commands
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.startswith("python3 -m venv")]
    assert ci == commands


def test_every_image_and_repository_path_the_readme_names_exists():
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README)
    assert images and all((ROOT / image).is_file() for image in images), [i for i in images if not (ROOT / i).is_file()]
    paths = set(re.findall(r"`((?:biped|benchmarks|docs|tests)/[\w./-]+\.(?:py|toml|json|md|png))`", README))
    assert paths
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, missing
