"""The README's set-up commands and CI must not drift apart."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_commands() -> list[str]:
    return re.findall(r"```sh\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)


def test_readme_has_exactly_two_setup_commands():
    commands = readme_commands()
    assert len(commands) == 2, commands
    assert all("\n" not in c for c in commands), "each is one copy-paste line"


def test_ci_runs_the_readme_test_command():
    test_command = readme_commands()[1]
    assert "cargo test --workspace" in test_command and "pytest" in test_command
    ci_lines = (ROOT / ".ci" / "run").read_text().splitlines()
    # `|| exit 1`: under `set -e` a failure inside an `&&` list would not stop the script.
    assert test_command + " || exit 1" in ci_lines


def test_readme_is_a_front_door_of_at_most_200_lines():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; details belong in docs/"


def test_every_doc_the_readme_links_exists():
    links = re.findall(r"\]\((docs/[^)#]+)", (ROOT / "README.md").read_text())
    assert links, "the README points into docs/"
    for link in links:
        assert (ROOT / link).is_file(), link
