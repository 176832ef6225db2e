"""The docs cannot drift from the tree: every repository path the README and the docs name (in
backticks, or as a link from the README) exists, every CMake target they tell a user to link is
one the project exports, and the guide's table of parts names every experiment the app has."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "examples").glob("*.md"))]
#: The repository's top folders a named path can start with.
FOLDERS = ("examples", "src", "tests", "bench", "scripts", "docs", "include", "cmake", ".ci")
PATH = re.compile(r"`((?:" + "|".join(re.escape(folder) for folder in FOLDERS) + r")/[^`\s]+)`")
LINK = re.compile(r"\]\(((?!https?:|#|mailto:)[^)\s#]+)")
TARGET = re.compile(r"`(agonist::[a-z_]+)`")


def _exported_targets() -> set:
    """The targets ``install(EXPORT ... NAMESPACE agonist::)`` exports, by their export names."""
    cmake = (ROOT / "CMakeLists.txt").read_text()
    return {f"agonist::{name}" for name in re.findall(r"EXPORT_NAME (\w+)", cmake)}


def _named(pattern: re.Pattern, page: Path) -> list:
    return [(number, found) for number, line in enumerate(page.read_text().splitlines(), 1)
            for found in pattern.findall(line)]


def _placeholder(path: str) -> bool:
    """A path with a part to fill in (``docs/results/NAME.md``, ``runs/<name>``) or a pattern."""
    return any(mark in path for mark in ("NAME", "<", "*", "{", "..."))


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_path_a_page_names_exists(page):
    missing = [f"line {number}: {path}" for number, path in _named(PATH, page)
               if not _placeholder(path) and not (ROOT / path.rstrip(".,:;)")).exists()]
    if page.name == "README.md" and page.parent == ROOT:
        missing += [f"line {number}: link {target}" for number, target in _named(LINK, page)
                    if not (ROOT / target).exists()]
    assert not missing, f"{page.relative_to(ROOT)} names what the tree does not have: {missing}"


def test_every_cmake_target_the_docs_name_is_exported():
    exported = _exported_targets()
    assert exported == {"agonist::core", "agonist::model"}, exported  # what CMakeLists.txt's install exports
    named = {(page.relative_to(ROOT), number, target) for page in PAGES for number, target in _named(TARGET, page)
             if re.search(r"target|link|CMake", page.read_text().splitlines()[number - 1])}
    assert named, "the docs tell a user which targets to link"
    wrong = [entry for entry in named if entry[2] not in exported]
    assert not wrong, f"not exported (the install exports {sorted(exported)}): {wrong}"


def test_the_table_of_parts_names_every_experiment():
    from agonist.app import registry

    row = next(line for line in (ROOT / "docs" / "guide" / "parts.md").read_text().splitlines()
               if line.startswith("| experiments |"))
    named = set(re.findall(r"`([a-z0-9-]+)`", row))
    known = set(registry.experiments())
    assert known <= named, f"docs/guide/parts.md does not name {sorted(known - named)}"
    assert named <= known, f"docs/guide/parts.md names experiments the app does not have: {sorted(named - known)}"
