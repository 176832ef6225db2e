"""report.html (agonist.app.reports.html_report): written by the command line after every run,
finished or interrupted; one self-contained page (no network, no script) with the report's
Markdown as HTML, every figure inlined, every video linked, the configuration as run and the
versions; and it renders in a real headless browser (Debian's chromium) with its tables and
images decoded and no console error."""

import base64
import html
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest
from PIL import Image

from agonist.app import experiment as experiment_module
from agonist.app import registry
from agonist.app.cli import main
from agonist.app.experiment import RunResult
from agonist.app.outputs import finite_json
from agonist.app.reports.html_report import PAGE, page
from agonist.app.reports.markdown_html import inline, to_html
from agonist.app.runs import git_revision, versions
from extras import needed, unavailable
from offscreen import require_offscreen_opengl


class Elements(HTMLParser):
    """Every element of a page as (tag, attributes, text inside it up to the next tag)."""

    def __init__(self, text: str):
        super().__init__()
        self.elements, self.stack = [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.elements.append([tag, dict(attrs), ""])
        if tag not in ("img", "meta", "br", "source"):
            self.stack.append(self.elements[-1])

    def handle_endtag(self, tag):
        while self.stack and self.stack.pop()[0] != tag:
            pass

    def handle_data(self, data):
        for element in self.stack:
            element[2] += data

    def all(self, tag: str) -> list:
        return [element for element in self.elements if element[0] == tag]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A 0.5 s figure-of-8 run with one rule, through the command line: (out folder, page text)."""
    out = tmp_path_factory.mktemp("html_report") / "figure8"
    assert main(["reproduce", "figure8", "--duration", "0.5", "--rule", "antagonist", "--out", str(out),
                 "--no-progress"]) == 0
    return out, (out / PAGE).read_text()


def test_the_page_renders_the_reports_tables_cell_for_cell(short_run):
    out, text = short_run
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("|") and not line.startswith("|---")]
    cells = [[html.unescape(inline(cell.strip())) for cell in row.strip().strip("|").split("|")] for row in rows]
    parsed = Elements(text)
    flat = [cell[2].strip() for cell in parsed.elements if cell[0] in ("th", "td")]
    assert rows and flat[:sum(len(row) for row in cells)] == [cell for row in cells for cell in row]
    assert len(parsed.all("tr")) >= len(rows)
    assert "|---" not in text and "**" not in text


def test_every_figure_is_inlined_with_its_path_as_caption(short_run):
    out, text = short_run
    drawn = sorted(path.relative_to(out).as_posix() for path in out.rglob("*.png"))
    assert drawn, "the run drew figures"
    parsed = Elements(text)
    images = {element[1]["alt"]: element[1]["src"] for element in parsed.all("img")}
    assert sorted(images) == drawn
    for name, source in images.items():
        assert source.startswith("data:image/png;base64,")
        assert base64.b64decode(source.split(",", 1)[1]) == (out / name).read_bytes()
    captions = [element[2] for element in parsed.all("figcaption")]
    assert sorted(captions) == drawn


def test_the_page_holds_the_configuration_as_run_and_the_versions(short_run):
    out, text = short_run
    config = registry.resolve("figure8", {"run.duration_s": 0.5, "run.rules": ["antagonist"]})
    blocks = [html.unescape(element[2]) for element in Elements(text).all("code")]
    assert finite_json(config)[0] in [json.loads(block) for block in blocks if block.startswith("{")]
    options = next(json.loads(block) for block in blocks if block.startswith('{\n  "workers"'))
    assert options["video"] is False and options["quick"] is False
    cells = [element[2] for element in Elements(text).all("td")]
    for key, value in {**versions(), "git revision": git_revision()}.items():
        assert key in cells and str(value) in cells
    assert "agonist reproduce figure8 --duration 0.5" in text


def test_the_page_is_self_contained_and_needs_no_script(short_run):
    _, text = short_run
    assert "<script" not in text.lower()
    parsed = Elements(text)
    references = [value for _, attributes, _ in parsed.elements for key, value in attributes.items()
                  if key in ("src", "href")]
    assert references
    assert not [value for value in references if re.match(r"^(https?:)?//", value)], "nothing from the network"
    assert not re.search(r"url\(|@import", text), "no external stylesheet or font"
    assert "Interrupted" not in text


def test_videos_are_linked_relative_and_played_by_a_video_element(tmp_path):
    (tmp_path / "antagonist").mkdir()
    clip = tmp_path / "antagonist" / "video.mp4"
    clip.write_bytes(b"\x00\x00\x00\x18ftypmp42")
    text = page("demo", "## demo\n\nA run.\n", [clip, tmp_path / "missing.mp4"], tmp_path, {"run": {}})
    parsed = Elements(text)
    assert [element[1]["src"] for element in parsed.all("video")] == ["antagonist/video.mp4"]
    assert "controls" in parsed.all("video")[0][1]
    assert [element[1]["href"] for element in parsed.all("a")] == ["antagonist/video.mp4"]


def test_text_is_escaped_everywhere(tmp_path):
    hostile = "<script>alert(1)</script> & \"quotes\""
    report = f"## {hostile}\n\n| a | {hostile} |\n|---|---|\n| **{hostile}** | `{hostile}` |\n\n- {hostile}\n"
    text = page(hostile, report, [], tmp_path, {"run": {"name": hostile}}, command=hostile, options={"x": hostile},
                versions={hostile: hostile}, revision=hostile)
    assert "<script" not in text
    assert text.count("&lt;script&gt;") >= 8


def test_the_markdown_subset_becomes_the_right_elements():
    markdown = ("## Title\n\nA paragraph\nover two lines with **bold**, *emphasis* and `x_b < 1`.\n\n"
                "### Claims\n\n- first\n  continued\n- second\n  - nested **deep**\n- third\n\n"
                "| k | v |\n|---|---:|\n| a | 1 |\n| b |\n\n```\n| not | a table |\n**not bold**\n```\n")
    parsed = Elements(to_html(markdown))
    assert [element[2] for element in parsed.all("h2")] == ["Title"]
    assert [element[2] for element in parsed.all("h3")] == ["Claims"]
    paragraph = parsed.all("p")[0][2]
    assert paragraph == "A paragraph over two lines with bold, emphasis and x_b < 1."
    assert [element[2] for element in parsed.all("strong")] == ["bold", "deep"]
    assert [element[2] for element in parsed.all("em")] == ["emphasis"]
    items = [element[2].split("\n")[0] for element in parsed.all("li")]
    assert items[0].startswith("first continued") and len(parsed.all("ul")) == 2 and len(items) == 4
    assert [element[2] for element in parsed.all("th")] == ["k", "v"]
    assert [element[2] for element in parsed.all("td")] == ["a", "1", "b", ""]
    assert parsed.all("pre")[0][2] == "| not | a table |\n**not bold**"
    assert len(parsed.all("table")) == 1


@pytest.mark.parametrize("how", ["raises KeyboardInterrupt", "returns a result marked interrupted"])
def test_an_interrupted_run_gets_a_page_that_says_so(how, tmp_path, monkeypatch):
    seen = {}

    def interrupted_run(config, out_dir, progress=False, **options):
        seen.update(options)
        (out_dir / "antagonist").mkdir(parents=True)
        figure = out_dir / "antagonist" / "end_effector_tracking.png"
        Image.new("RGB", (16, 8), (200, 40, 40)).save(figure)
        if how.startswith("raises"):
            raise KeyboardInterrupt
        return RunResult({"antagonist": {"interrupted": True}}, "## figure8\n\n**Interrupted**\n", [figure])

    real = registry.get("figure8")
    monkeypatch.setitem(experiment_module._EXPERIMENTS, "figure8",
                        experiment_module.Experiment("figure8", real.description, interrupted_run, "figure8",
                                                     videos=True))
    out = tmp_path / "figure8"
    assert main(["reproduce", "figure8", "--duration", "0.5", "--out", str(out), "--no-progress", "--video"]) == 130
    assert seen["video"] is True, "--video reaches the experiment as video=True"
    text = (out / PAGE).read_text()
    first = Elements(text).all("p")[0]
    assert first[1].get("class") == "interrupted" and "Interrupted" in first[2]
    assert [element[1]["alt"] for element in Elements(text).all("img")] == ["antagonist/end_effector_tracking.png"]
    assert not [path for path in out.rglob("*") if ".tmp" in path.name]


def chromium() -> str:
    """The chromium binary, or a skip (a failure in CI: CI must run this test)."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        unavailable("chromium is not on PATH (apt-get install chromium)")
    return found


#: Injected into a copy of the page (the page itself has no script): counts what rendered.
CHECK = """<script>
window.addEventListener("load", () => {
  const images = [...document.images];
  const result = {images: images.length, decoded: images.filter(i => i.complete && i.naturalWidth > 0).length,
                  tables: document.querySelectorAll("table").length,
                  cells: document.querySelectorAll("td").length};
  const out = document.createElement("pre");
  out.id = "agonist-check";
  out.textContent = JSON.stringify(result);
  document.body.appendChild(out);
});
</script>"""


def in_browser(page_text: str, folder, check: str, profile) -> tuple:
    """(the check's JSON result, the browser's console lines) of ``page_text`` opened from
    ``folder`` in headless chromium with the script ``check`` added (it writes its result into
    a <pre id="agonist-check">)."""
    binary = chromium()
    checked = folder / "checked.html"
    checked.write_text(page_text.replace("</body>", check + "</body>"))
    try:
        done = subprocess.run([binary, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
                               "--v=0", f"--user-data-dir={profile}", "--virtual-time-budget=8000",
                               "--dump-dom", checked.as_uri()], capture_output=True, text=True, timeout=180)
    finally:
        checked.unlink()
    assert done.returncode == 0, done.stderr[-2000:]
    found = re.search(r'<pre id="agonist-check">(.*?)</pre>', done.stdout)
    assert found, f"the check did not run: {done.stdout[-1000:]}\n{done.stderr[-2000:]}"
    console = [line for line in done.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    return json.loads(html.unescape(found.group(1))), console


def test_a_headless_browser_renders_the_page_with_its_images_and_no_error(short_run, tmp_path):
    out, text = short_run
    result, console = in_browser(text, out, CHECK, tmp_path / "profile")
    figures = len(list(out.rglob("*.png")))
    assert result["images"] == figures and result["decoded"] == figures, result
    assert result["tables"] >= 2 and result["cells"] > 10, result
    assert not console, console


#: Injected into a page with a video: its size once the browser has decoded its first frame.
VIDEO_CHECK = """<script>
const report = (result) => {
  const out = document.createElement("pre");
  out.id = "agonist-check";
  out.textContent = JSON.stringify(result);
  document.body.appendChild(out);
};
const video = document.querySelector("video");
video.addEventListener("loadeddata", () => report({width: video.videoWidth, height: video.videoHeight,
                                                   duration: video.duration}));
video.addEventListener("error", () => report({error: video.error && video.error.code}));
video.load();
</script>"""


def test_a_headless_browser_plays_a_runs_video(tmp_path):
    video = needed("agonist.app.reports.video")
    import mujoco
    import numpy as np

    from agonist.arm import models

    chromium()
    require_offscreen_opengl()
    model = mujoco.MjModel.from_xml_path(str(models.path("kuka_lwr4")))
    times = np.arange(0.0, 0.5, 0.01)
    clip = video.write_video(tmp_path / "run" / "arm.mp4", model, np.outer(times, np.ones(model.nq)), times,
                             fps=10, width=160, height=128)
    text = page("demo", "## demo\n", [clip], tmp_path / "run", {"run": {}})
    result, console = in_browser(text, tmp_path / "run", VIDEO_CHECK, tmp_path / "profile")
    assert result.get("width") == 160 and result.get("height") == 128, result
    assert abs(result["duration"] - 0.5) <= 0.1 + 1e-9, result
    assert not console, console
