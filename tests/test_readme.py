"""The README's promises that a file can check: its test command is what CI runs, its Python
example prints what it says, it stays short, and every figure, file and page it points at exists."""

import contextlib
import io
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_ci_runs_exactly_the_readmes_test_command():
    commands = [line for line in README.splitlines() if line.startswith("python3 -m venv .venv") and "pytest" in line]
    assert len(commands) == 1, commands
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.startswith("python3 -m venv")]
    assert ci == commands
    assert "[test,ray,gym,docs,bo]" in commands[0] and "sphinx-build -W" in commands[0]  # one install, docs built after the tests
    assert commands[0].index("pytest") < commands[0].index("sphinx-build")


def test_the_main_command_installs_and_learns():
    commands = [line for line in README.splitlines() if line.startswith("python3 -m venv .venv") and "biped learn" in line]
    assert commands == ["python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/biped learn --out runs/paper"]


def test_the_readme_is_the_front_door_not_the_notebook():
    assert len(README.splitlines()) <= 150
    assert len(re.findall(r"!\[[^\]]*\]\(", README)) == 1  # one figure


def test_the_python_example_prints_what_the_readme_says():
    blocks = re.findall(r"```(python|text)\n(.*?)```", README, re.S)
    pairs = [(code, out) for (kind, code), (next_kind, out) in zip(blocks, blocks[1:]) if kind == "python" and next_kind == "text"]
    assert len(pairs) == 1
    code, expected = pairs[0]
    assert len([line for line in code.splitlines() if line.strip()]) <= 10
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(code, "README.md", "exec"), {})
    assert printed.getvalue() == expected


def test_every_image_and_repository_path_the_readme_names_exists():
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README)
    assert images and all((ROOT / image).is_file() for image in images), [i for i in images if not (ROOT / i).is_file()]
    paths = set(re.findall(r"`((?:biped|benchmarks|docs|tests)/[\w./-]+\.(?:py|toml|json|md|png))`", README))
    links = set(re.findall(r"\]\(((?:docs|biped|tests|benchmarks)/[^)#]+)\)", README))
    assert paths and links
    missing = sorted(p for p in paths | links if not (ROOT / p).exists())
    assert not missing, missing


def test_every_docs_section_is_linked_from_the_readme():
    for section in ("tutorials", "howto", "reference", "explanation", "results"):
        pages = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "docs" / section).glob("*.md") if p.name != "index.md")
        unlinked = [page for page in pages if f"({page})" not in README]
        assert not unlinked, unlinked
