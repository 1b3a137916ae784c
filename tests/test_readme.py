"""The README stays true: its scenario-key reference is the schema's own rendering, and the
commands it documents exist."""

from pathlib import Path

from imu_emulator.cli import build_parser
from imu_emulator.scenario_schema import keys_markdown

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_readme_key_table_is_the_schema():
    start, end = "<!-- keys:start -->\n", "<!-- keys:end -->"
    table = README[README.index(start) + len(start):README.index(end)]
    assert table == keys_markdown(), "regenerate the README key table from keys_markdown()"


def test_readme_starts_with_the_two_commands():
    head = README.split("\n## ")[0]
    assert "make run" in head and "make test" in head


def test_every_subcommand_is_documented():
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    for name in commands:
        assert f"`imu-emulator {name}" in README, f"README does not document '{name}'"
