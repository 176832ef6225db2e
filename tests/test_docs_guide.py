"""The documentation site's Python examples run as written, and its results section covers every
experiment of the registry."""

import pathlib
import re

import pytest

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs"
GUIDE = sorted((DOCS / "guide").glob("*.md"))
PYTHON_PAGES = [page for page in GUIDE if "```python" in page.read_text()]
#: The pages whose examples drive a simulated robot in real time (run alone: see pyproject's markers).
PACED_PAGES = ("real-robot",)


def test_the_guide_has_python_examples():
    assert len(PYTHON_PAGES) >= 6


@pytest.mark.parametrize("page", [pytest.param(page, marks=pytest.mark.paced) if page.stem in PACED_PAGES else page
                                  for page in PYTHON_PAGES], ids=lambda page: page.stem)
def test_a_guide_pages_python_blocks_run_in_order(page, capsys):
    namespace = {}
    for block in re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S):
        exec(compile(block, str(page), "exec"), namespace)
    assert capsys.readouterr().out, f"{page.name}: its examples print what they show"


def test_every_experiment_has_a_results_page_in_the_nav():
    from agonist.app.registry import experiments

    nav = (DOCS.parent / "mkdocs.yml").read_text()
    for name in experiments():
        page = DOCS / "results" / f"{name}.md"
        assert page.is_file(), f"no results page for {name}: run agonist reproduce {name} --docs docs/results"
        assert f"results/{name}.md" in nav, f"mkdocs.yml's nav does not list results/{name}.md"
        assert "This page was written by the run itself" in page.read_text()
