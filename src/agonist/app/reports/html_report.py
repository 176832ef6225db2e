"""``report.html``: one self-contained page of a run, written into its output folder by the
``agonist`` command after every run (finished or interrupted).

The page holds the run's report (its Markdown as HTML), every PNG figure the run wrote inlined
as base64 with its path below the folder as the caption, every MP4 as a relative link and a
``<video controls>`` element, the command line, the options and the configuration as run (JSON),
and the versions and git revision that produced it. It loads nothing from the network and needs
no JavaScript; all text is escaped. An interrupted run's page says so at the top.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Optional

from agonist.app.outputs import finite_json, write_text
from agonist.app.reports.docs_pages import promote_headings
from agonist.app.reports.markdown_html import to_html

#: The page's file name in the output folder.
PAGE = "report.html"

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem; color: #222; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
thead th { background: #f0f0f0; }
pre { background: #f6f6f6; padding: 0.75rem; overflow-x: auto; font-size: 0.85rem; }
figure { margin: 1.5rem 0; }
figure img, figure video { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85rem; color: #555; }
.interrupted { background: #fde2e1; border: 1px solid #c0392b; padding: 0.75rem; font-weight: bold; }
"""


def media(files: Iterable, out_dir, suffix: str) -> list:
    """The existing files with ``suffix`` among ``files``, once each, in order, as (path,
    relative name) with the name relative to ``out_dir`` (the file's name if it is outside)."""
    found, seen = [], set()
    root = Path(out_dir).resolve()
    for file in files:
        path = Path(file)
        if path.suffix.lower() != suffix or not path.is_file() or path.resolve() in seen:
            continue
        seen.add(path.resolve())
        try:
            relative = path.resolve().relative_to(root).as_posix()
        except ValueError:
            relative = path.name
        found.append((path, relative))
    return found


def _figure(path: Path, name: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    label = html.escape(name)
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{label}">'
            f"<figcaption>{label}</figcaption></figure>")


def _video(name: str) -> str:
    link = html.escape(name, quote=True)
    return (f'<figure><video controls preload="metadata" src="{link}"></video>'
            f'<figcaption><a href="{link}">{html.escape(name)}</a></figcaption></figure>')


def _json(value) -> str:
    return html.escape(json.dumps(finite_json(value)[0], indent=2, default=str))


def page(experiment: str, report: str, files: Iterable, out_dir, config: dict, *, interrupted: bool = False,
         command: str = "", options: Optional[dict] = None, versions: Optional[dict] = None,
         revision: str = "unknown", elapsed_s: Optional[float] = None) -> str:
    """The HTML of the page (see the module docstring): ``report`` is the run's Markdown report,
    ``files`` what it wrote (its figures and videos are shown), ``out_dir`` its output folder,
    ``config`` the configuration as run, ``elapsed_s`` its wall-clock time [s]."""
    files = list(files)
    heading, body = promote_headings(report)
    title = html.escape(heading or experiment)
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>agonist: {title}</title>", f"<style>{STYLE}</style>", "</head>", "<body>", f"<h1>{title}</h1>"]
    if interrupted:
        parts.append('<p class="interrupted">Interrupted (Ctrl-C): this run did not finish; the report, figures '
                     "and files below are what it had written, and its numbers are partial.</p>")
    facts = [f"revision <code>{html.escape(revision)}</code>"]
    if command:
        facts.insert(0, f"command <code>{html.escape(command)}</code>")
    if elapsed_s is not None:
        facts.append(f"wall-clock time {elapsed_s:.1f} s")
    parts.append("<p>" + ", ".join(facts) + "</p>")
    parts += ['<section id="report">', to_html(body), "</section>"]
    figures = media(files, out_dir, ".png")
    if figures:
        parts += ['<section id="figures">', "<h2>Figures</h2>"] + [_figure(path, name) for path, name in figures]
        parts.append("</section>")
    videos = media(files, out_dir, ".mp4")
    if videos:
        parts += ['<section id="videos">', "<h2>Videos</h2>"] + [_video(name) for _, name in videos] + ["</section>"]
    parts += ['<section id="configuration">', "<h2>Configuration as run</h2>"]
    if options:
        parts += ["<h3>Options</h3>", f"<pre><code>{_json(options)}</code></pre>"]
    parts += [f"<pre><code>{_json(config)}</code></pre>", "</section>"]
    rows = "".join(f"<tr><td>{html.escape(str(key))}</td><td>{html.escape(str(value))}</td></tr>"
                   for key, value in {**(versions or {}), "git revision": revision}.items())
    parts += ['<section id="versions">', "<h2>Versions</h2>", f"<table><tbody>{rows}</tbody></table>", "</section>",
              "</body>", "</html>", ""]
    return "\n".join(parts)


def write_report(out_dir, experiment: str, report: str, files: Iterable, config: dict, *,
                 interrupted: bool = False, command: str = "", options: Optional[dict] = None,
                 elapsed_s: Optional[float] = None) -> Path:
    """Writes ``out_dir/report.html`` atomically (see :func:`page`), with the versions and git
    revision of the installed package; returns its path. For an interrupted run whose ``files``
    name no figure or video (a partial list, or none), those in ``out_dir`` are shown."""
    from agonist.app.runs import git_revision, versions

    out_dir = Path(out_dir)
    files = list(files)
    if interrupted and not media(files, out_dir, ".png") and not media(files, out_dir, ".mp4"):
        files += sorted(out_dir.rglob("*.png")) + sorted(out_dir.rglob("*.mp4"))
    text = page(experiment, report, files, out_dir, config, interrupted=interrupted, command=command,
                options=options, versions=versions(), revision=git_revision(), elapsed_s=elapsed_s)
    return write_text(out_dir / PAGE, text)
