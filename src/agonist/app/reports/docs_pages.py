"""Results pages for the documentation site, written by the run itself.

``agonist reproduce NAME --docs DIR`` (or ``agonist run FILE --docs DIR``) writes ``DIR/NAME.md``:
the report the run printed, as Markdown, under a header that names the command, the revision and
the versions that produced it and how long it took, followed by every figure the run drew, copied
into ``DIR/NAME/`` (as 256-colour PNGs, to keep the repository small). Because the page is the
run's own output, its numbers cannot drift from the code: rerunning the command rewrites the page.
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Optional

from agonist.app.experiment import RunResult
from agonist.app.outputs import write_text

#: The figures a page shows: the PNG files among a run's written files.
FIGURE_SUFFIX = ".png"


def command_line(argv: Iterable) -> str:
    """The ``agonist`` command line of ``argv`` without its ``--docs DIR`` (or ``--docs=DIR``):
    the command that reproduces the run, as a page shows it."""
    kept, skip = [], False
    for argument in argv:
        if skip:
            skip = False
        elif argument == "--docs":
            skip = True
        elif not argument.startswith("--docs="):
            kept.append(argument)
    return " ".join(["agonist", *kept])


def promote_headings(report: str) -> tuple:
    """(title, body) of a report whose first line is a level-2 heading: the title is that
    heading's text and every heading of the body goes up one level, so that the page has one
    level-1 title. Lines inside fenced code blocks are left alone. A report without a leading
    level-2 heading is returned whole, with no title."""
    lines = report.strip("\n").splitlines()
    if not lines or not lines[0].startswith("## "):
        return None, report.strip("\n")
    title, body, fenced = lines[0][3:].strip(), [], False
    for line in lines[1:]:
        if line.lstrip().startswith("```"):
            fenced = not fenced
        body.append(line[1:] if not fenced and re.match(r"#{2,6} ", line) else line)
    return title, "\n".join(body).strip("\n")


def figures(files: Iterable) -> list:
    """The PNG figures among a run's written files, in the order they were written, once each."""
    seen, found = set(), []
    for file in files:
        path = Path(file)
        if path.suffix == FIGURE_SUFFIX and path.is_file() and path.resolve() not in seen:
            seen.add(path.resolve())
            found.append(path)
    return found


def figure_name(path: Path, out_dir: Optional[Path]) -> str:
    """A flat file name for a figure: its path below the run's output folder with ``/`` as ``-``
    (``original/end_effector.png`` -> ``original-end_effector.png``)."""
    try:
        relative = path.resolve().relative_to(Path(out_dir).resolve()) if out_dir is not None else Path(path.name)
    except ValueError:
        relative = Path(path.name)
    return "-".join(relative.parts)


def caption(name: str) -> str:
    """A figure's caption from its flat file name: ``original-end_effector.png`` -> ``original: end effector``."""
    parts = Path(name).stem.split("-")
    words = [part.replace("_", " ") for part in parts]
    return ": ".join([", ".join(words[:-1]), words[-1]]) if len(words) > 1 else words[0]


def copy_figure(source: Path, target: Path) -> None:
    """Copies a figure for the site as a 256-colour PNG (a third of the size of matplotlib's
    RGBA output, the same pixels to the eye), or byte for byte where Pillow is missing."""
    try:
        from PIL import Image
    except ImportError:
        shutil.copyfile(source, target)
        return
    with Image.open(source) as image:
        image.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(target, "PNG", optimize=True)


def write_page(name: str, result: RunResult, docs_dir, command: str, out_dir=None,
               elapsed_s: Optional[float] = None, description: str = "", revision: Optional[str] = None,
               versions: Optional[dict] = None) -> Path:
    """Writes ``docs_dir/<name>.md`` from one finished run and copies its figures to
    ``docs_dir/<name>/`` (replacing the figures a previous run left there); returns the page's
    path.

    ``command`` is the command line that produced ``result`` (shown on the page so that a reader
    can rerun it), ``out_dir`` the run's output folder (to name the figures after their place in
    it), ``elapsed_s`` the run's wall-clock time [s]. ``revision`` and ``versions`` default to the
    installed package's git revision and the versions of what ran. An interrupted run is
    refused (ValueError): its report is partial.
    """
    if result.interrupted:
        raise ValueError(f"{name}: the run was interrupted; a results page needs a finished run")
    if revision is None or versions is None:
        from agonist.app.runs import git_revision
        from agonist.app.runs import versions as current_versions

        revision = git_revision() if revision is None else revision
        versions = current_versions() if versions is None else versions
    docs_dir = Path(docs_dir)
    figure_dir = docs_dir / name
    if figure_dir.is_dir():
        for old in figure_dir.glob(f"*{FIGURE_SUFFIX}"):
            old.unlink()
    drawn = figures(result.files)
    if drawn:
        figure_dir.mkdir(parents=True, exist_ok=True)
    names = []
    for path in drawn:
        target = figure_name(path, out_dir)
        copy_figure(path, figure_dir / target)
        names.append(target)
    title, body = promote_headings(result.report)
    took = f" in {elapsed_s:.0f} s" if elapsed_s is not None else ""
    stack = ", ".join(f"{key} {value}" for key, value in (versions or {}).items())
    lines = [f"# {title or name}", ""]
    if description:
        lines += [description[0].upper() + description[1:] + ".", ""]
    lines += [f"This page was written by the run itself: `{command}`, at revision `{revision}`{took}"
              + (f" ({stack})." if stack else "."), "Rerunning the command rewrites it.", "", body, ""]
    if names:
        lines += ["## Figures", ""]
        for target in names:
            lines += [f"![{caption(target)}]({name}/{target})", ""]
    return write_text(docs_dir / f"{name}.md", "\n".join(lines))
