"""The repository explains itself: its code, tests, benchmarks and scenarios cite only what
ships with it or is public, never a file outside it or an issue tracker's numbers, and
docs/architecture.md names only modules that exist."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("imu_emulator", "analysis", "tests", "bench", "scenarios")
SUFFIXES = {".py", ".toml", ".md"}
# a file outside the repository, or an issue number of a tracker the reader does not have
OUTSIDE_REFERENCE = re.compile(
    r"(\.\./shared|DESIGN\.md|FACTS\.md|STYLE\.md|[Ii]ssues? #?[0-9]+\b)")
ARCHITECTURE = ROOT / "docs" / "architecture.md"
MODULE_PATH = re.compile(r"\bimu_emulator/[\w/]*\w(?:\.py|\.cpp)?")


def outside_references(files: list[Path]) -> list[str]:
    """``file:line: text`` of every line matching :data:`OUTSIDE_REFERENCE`."""
    return [f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
            for path in files
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
            if OUTSIDE_REFERENCE.search(line)]


def checked_files() -> list[Path]:
    return sorted(path for folder in FOLDERS for path in (ROOT / folder).rglob("*")
                  if path.suffix in SUFFIXES and path.is_file()
                  and path.resolve() != Path(__file__).resolve())


def test_the_pattern_finds_what_it_must():
    # samples joined at run time, so that this file itself holds no such reference
    samples = [a + b for a, b in (("see FACTS", ".md"), ("(DESIGN", ".md, Time)"),
                                  ("../sha", "red/x"), ("STYLE", ".md"), ("(issue", " 8)"),
                                  ("Targets (issue", " 4):"), ("issues", " #12"))]
    hits = [line for line in samples if OUTSIDE_REFERENCE.search(line)]
    assert len(hits) == 7
    assert not OUTSIDE_REFERENCE.search("docs/architecture.md, Conventions; issue a warning")


def test_no_references_outside_the_repository():
    files = checked_files()
    assert len(files) > 100, f"only {len(files)} files found under {', '.join(FOLDERS)}"
    hits = outside_references(files)
    assert not hits, ("references to files outside the repository or to issue numbers; cite "
                      "docs/architecture.md or a public source instead:\n" + "\n".join(hits))


def test_pyproject_and_readme_cite_nothing_outside():
    hits = outside_references([ROOT / "pyproject.toml", ROOT / "README.md"])
    assert not hits, "\n".join(hits)


def test_architecture_names_only_modules_that_exist():
    text = ARCHITECTURE.read_text(encoding="utf-8")
    named = sorted(set(MODULE_PATH.findall(text)))
    assert len(named) > 50, f"docs/architecture.md names only {len(named)} modules"
    missing = [name for name in named if not (ROOT / name).exists()]
    assert not missing, f"docs/architecture.md names modules that do not exist: {missing}"


def test_architecture_lists_every_module():
    text = ARCHITECTURE.read_text(encoding="utf-8")
    modules = sorted(str(path.relative_to(ROOT)) for path in (ROOT / "imu_emulator").rglob("*.py")
                     if path.name != "__init__.py" or path.parent.name == "imu_emulator")
    unlisted = [m for m in modules if f"`{m}`" not in text]
    assert not unlisted, f"docs/architecture.md does not list: {unlisted}"
