"""The Markdown of the runs' reports as HTML: the subset the reports use, converted by hand so that
the page needs no Markdown package. Blocks: ATX headings (``#`` to ``######``), pipe tables
(a header row, a ``|---|`` row, the body rows), bullet lists (``-`` or ``*``, nested by
indentation), fenced code blocks and paragraphs (consecutive lines). Inline: ``**bold**``,
``*emphasis*`` and `` `code` ``. Every piece of text is escaped; nothing else is markup."""

from __future__ import annotations

import html
import re

_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_BULLET = re.compile(r"^(\s*)[-*]\s+(.*)$")
_TABLE_RULE = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")
_INLINE = re.compile(r"`([^`]+)`|\*\*(.+?)\*\*|(?<![\w*])\*(?![\s*])(.+?)(?<![\s*])\*(?![\w*])")


def inline(text: str) -> str:
    """One line's text as HTML: code spans, bold and emphasis marked up, everything escaped."""
    parts, last = [], 0
    for match in _INLINE.finditer(text):
        parts.append(html.escape(text[last:match.start()]))
        code, bold, emphasis = match.groups()
        if code is not None:
            parts.append(f"<code>{html.escape(code)}</code>")
        elif bold is not None:
            parts.append(f"<strong>{inline(bold)}</strong>")
        else:
            parts.append(f"<em>{inline(emphasis)}</em>")
        last = match.end()
    parts.append(html.escape(text[last:]))
    return "".join(parts)


def _cells(row: str) -> list:
    row = row.strip()
    if row.startswith("|"):
        row = row[1:]
    if row.endswith("|") and not row.endswith("\\|"):
        row = row[:-1]
    return [cell.strip() for cell in re.split(r"(?<!\\)\|", row)]


def _table(lines: list) -> str:
    header, body = _cells(lines[0]), [_cells(line) for line in lines[2:]]
    out = ["<table>", "<thead><tr>" + "".join(f"<th>{inline(cell)}</th>" for cell in header) + "</tr></thead>",
           "<tbody>"]
    for row in body:
        row = row + [""] * (len(header) - len(row))
        out.append("<tr>" + "".join(f"<td>{inline(cell)}</td>" for cell in row) + "</tr>")
    return "\n".join(out + ["</tbody>", "</table>"])


def _list(lines: list) -> str:
    """Bullet items (with their indentation) as nested <ul>; a continuation line joins its item."""
    items = []  # (indent, text)
    for line in lines:
        bullet = _BULLET.match(line)
        if bullet:
            items.append((len(bullet.group(1).expandtabs(4)), bullet.group(2)))
        else:
            indent, text = items[-1]
            items[-1] = (indent, f"{text} {line.strip()}")
    out, open_levels = [], []
    for indent, text in items:
        if not open_levels or indent > open_levels[-1]:
            out.append("<ul>")
            open_levels.append(indent)
        else:
            out.append("</li>")
            while len(open_levels) > 1 and indent < open_levels[-1]:
                out.append("</ul></li>")
                open_levels.pop()
        out.append(f"<li>{inline(text)}")
    out.append("</li>")
    while open_levels:
        out.append("</ul>")
        open_levels.pop()
        if open_levels:
            out.append("</li>")
    return "".join(out)


def to_html(markdown: str) -> str:
    """The report ``markdown`` as an HTML fragment (see the module docstring for the subset)."""
    lines = markdown.replace("\r\n", "\n").split("\n")
    blocks, i = [], 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.lstrip().startswith("```"):
            end = next((j for j in range(i + 1, len(lines)) if lines[j].lstrip().startswith("```")), len(lines))
            blocks.append("<pre><code>" + html.escape("\n".join(lines[i + 1:end])) + "</code></pre>")
            i = end + 1
        elif _HEADING.match(line):
            hashes, text = _HEADING.match(line).groups()
            blocks.append(f"<h{len(hashes)}>{inline(text)}</h{len(hashes)}>")
            i += 1
        elif "|" in line and i + 1 < len(lines) and _TABLE_RULE.match(lines[i + 1]):
            end = i + 2
            while end < len(lines) and lines[end].strip() and "|" in lines[end]:
                end += 1
            blocks.append(_table(lines[i:end]))
            i = end
        elif _BULLET.match(line):
            end = i + 1
            while end < len(lines) and lines[end].strip() and (_BULLET.match(lines[end]) or lines[end][:1].isspace()):
                end += 1
            blocks.append(_list(lines[i:end]))
            i = end
        else:
            end = i + 1
            while end < len(lines) and lines[end].strip() and not _starts_block(lines, end):
                end += 1
            blocks.append("<p>" + inline(" ".join(part.strip() for part in lines[i:end])) + "</p>")
            i = end
    return "\n".join(blocks)


def _starts_block(lines: list, index: int) -> bool:
    line = lines[index]
    table = "|" in line and index + 1 < len(lines) and bool(_TABLE_RULE.match(lines[index + 1]))
    return bool(_HEADING.match(line) or _BULLET.match(line) or line.lstrip().startswith("```") or table)
