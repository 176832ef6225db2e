"""Renders Doxygen's XML of include/agonist/ into the documentation site's C++ reference.

    python scripts/doxygen_markdown.py XML_DIR OUT_DIR

writes one Markdown page per header (``OUT_DIR/fic.md``, ``OUT_DIR/arm/tasks.md``, ...) and an
index (``OUT_DIR/index.md``): each header's purpose (its first comment line), its free enums,
types and functions, and its classes with their public members, each with the text of its
``///`` comment. Standard library only, so that the docs build needs nothing beyond Doxygen.
"""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

#: The public member sections of a class, in the order a page shows them.
CLASS_SECTIONS = (("public-type", "Types"), ("public-func", "Functions"), ("public-static-func", "Static functions"),
                  ("public-attrib", "Fields"), ("public-static-attrib", "Static fields"))
#: The sections of a header's free members.
FILE_SECTIONS = (("enum", "Enumerations"), ("typedef", "Types"), ("func", "Functions"), ("var", "Variables"))


def escape(text: str) -> str:
    """Plain text made safe for Markdown: no accidental emphasis, links or HTML."""
    return (text.replace("\\", "\\\\").replace("*", "\\*").replace("[", "\\[").replace("]", "\\]")
            .replace("<", "&lt;").replace(">", "&gt;").replace("`", "\\`"))


def inline(node) -> str:
    """The Markdown of a Doxygen inline element and its children."""
    if node is None:
        return ""
    if node.tag == "computeroutput":
        code = "".join(node.itertext())
        return f"`{code}`" if code else ""
    parts = [escape(node.text or "")]
    for child in node:
        if child.tag in ("itemizedlist", "orderedlist", "parameterlist", "simplesect", "programlisting",
                         "verbatim"):
            parts.append("\n\n" + block(child) + "\n\n")
        elif child.tag == "linebreak":
            parts.append("  \n")
        else:
            parts.append(inline(child))
        parts.append(escape(child.tail or ""))
    return "".join(parts)


def block(node) -> str:
    """The Markdown of a Doxygen block element (a description, a list, a parameter list)."""
    if node is None:
        return ""
    if node.tag in ("itemizedlist", "orderedlist"):
        marker = "-" if node.tag == "itemizedlist" else "1."
        items = []
        for item in node.findall("listitem"):
            text = " ".join(block(para).replace("\n", " ") for para in item)
            items.append(f"{marker} {text.strip()}")
        return "\n".join(items)
    if node.tag == "parameterlist":
        rows = []
        for item in node.findall("parameteritem"):
            names = ", ".join(f"`{''.join(n.itertext())}`" for n in item.iter("parametername"))
            rows.append(f"- {names}: {squash(block(item.find('parameterdescription')))}")
        return "\n".join(rows)
    if node.tag == "simplesect":
        kind = {"return": "Returns", "note": "Note", "see": "See", "pre": "Requires", "post": "Ensures"}.get(
            node.get("kind"), node.get("kind", "").capitalize())
        return f"*{kind}:* " + squash(" ".join(block(para) for para in node))
    if node.tag in ("programlisting", "verbatim"):
        lines = ["".join(line.itertext()) for line in node.iter("codeline")] or ["".join(node.itertext())]
        return "```cpp\n" + "\n".join(lines).strip("\n") + "\n```"
    if node.tag == "para":
        return inline(node).strip()
    return "\n\n".join(text for text in (block(child) for child in node) if text)


def squash(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def description(member) -> str:
    """A member's brief and detailed descriptions as Markdown paragraphs."""
    parts = [block(member.find("briefdescription")), block(member.find("detaileddescription"))]
    return "\n\n".join(part for part in parts if part)


def template(compound) -> str:
    params = compound.find("templateparamlist")
    if params is None:
        return ""
    names = []
    for param in params.findall("param"):
        kind = "".join(param.find("type").itertext()) if param.find("type") is not None else ""
        name = param.findtext("declname") or ""
        default = param.find("defval")
        text = f"{kind} {name}".strip()
        if default is not None:
            text += " = " + "".join(default.itertext())
        names.append(text)
    return f"template <{', '.join(names)}>\n"


def signature(member) -> str:
    """A member's declaration as C++ (one code line)."""
    kind = member.get("kind")
    name = member.findtext("name")
    if kind == "enum":
        return f"enum class {name}" if member.get("strong") == "yes" else f"enum {name}"
    if kind == "typedef":
        return squash(member.findtext("definition") or f"using {name}")
    text = "".join(member.find("type").itertext()) if member.find("type") is not None else ""
    text = f"{text} {name}{member.findtext('argsstring') or ''}"
    if kind == "variable" and member.find("initializer") is not None:
        text += " " + "".join(member.find("initializer").itertext())
    prefix = template(member)
    if member.get("static") == "yes" and kind == "function":
        prefix += "static "
    return prefix + squash(text)


def member_markdown(member) -> list:
    lines = ["```cpp", signature(member), "```", ""]
    text = description(member)
    if text:
        lines += [text, ""]
    if member.get("kind") == "enum":
        for value in member.findall("enumvalue"):
            explanation = squash(description(value).replace("\n\n", " "))
            lines.append(f"- `{value.findtext('name')}`" + (f": {explanation}" if explanation else ""))
        lines.append("")
    return lines


def class_markdown(xml_dir: Path, refid: str, level: int = 2) -> list:
    compound = ET.parse(xml_dir / f"{refid}.xml").getroot().find("compounddef")
    name = compound.findtext("compoundname")
    heading = "#" * level
    lines = [f"{heading} `{name}`", ""]
    declaration = template(compound) + f"{compound.get('kind')} {name}"
    bases = [base.text for base in compound.findall("basecompoundref") if base.get("prot") == "public"]
    if bases:
        declaration += " : public " + ", public ".join(bases)
    lines += ["```cpp", declaration, "```", ""]
    text = description(compound)
    if text:
        lines += [text, ""]
    for kind, title in CLASS_SECTIONS:
        members = members_of(compound, kind)
        if members:
            lines += [f"**{title}**", ""]
            for member in members:
                lines += member_markdown(member)
    for inner in compound.findall("innerclass"):
        if inner.get("prot") == "public":
            lines += class_markdown(xml_dir, inner.get("refid"), min(level + 1, 6))
    return lines


def members_of(compound, kind: str) -> list:
    """The member definitions of one section kind (e.g. ``public-func``) of a compound."""
    return [member for section in compound.findall("sectiondef") if section.get("kind") == kind
            for member in section.findall("memberdef")]


def purpose(header: Path) -> str:
    """The header's opening comment (its first ``//`` lines), without the ``// agonist:`` lead."""
    lines = []
    for line in header.read_text().splitlines():
        if not line.startswith("//") or line.startswith("///"):
            break
        lines.append(line[2:].strip())
    return re.sub(r"^agonist( [a-z ]+)?(, part \d+)?:\s*", "", " ".join(lines)).strip()


def header_page(xml_dir: Path, compound, include_root: Path) -> tuple:
    """(relative page path, title, purpose, Markdown) of one header."""
    location = compound.find("location").get("file")
    relative = location.split("include/", 1)[-1] if "include/" in location else location
    header = include_root / relative
    text = purpose(header) if header.is_file() else ""
    lines = [f"# `{relative}`", ""]
    if text:
        lines += [escape(text[0].upper() + text[1:]) + ("" if text.endswith(".") else "."), ""]
    lines += ["```cpp", f"#include <{relative}>", "```", ""]
    for kind, title in FILE_SECTIONS:
        members = members_of(compound, kind)
        if members:
            lines += [f"## {title}", ""]
            for member in members:
                lines.append(f"### `{member.findtext('name')}`")
                lines.append("")
                lines += member_markdown(member)
    for inner in compound.findall("innerclass"):
        if "::" in inner.text.split("agonist::", 1)[-1]:
            continue  # a nested class is shown inside its parent
        lines += class_markdown(xml_dir, inner.get("refid"))
    page = Path(relative).relative_to("agonist").with_suffix(".md")
    return page, relative, text, "\n".join(lines).rstrip() + "\n"


def main(xml_dir: str, out_dir: str, include_root: str = "include") -> int:
    xml_dir, out_dir, include_root = Path(xml_dir), Path(out_dir), Path(include_root)
    index = ET.parse(xml_dir / "index.xml").getroot()
    pages = []
    for entry in index.findall("compound"):
        if entry.get("kind") != "file":
            continue
        compound = ET.parse(xml_dir / f"{entry.get('refid')}.xml").getroot().find("compounddef")
        pages.append(header_page(xml_dir, compound, include_root))
    if not pages:
        print(f"no headers in {xml_dir}", file=sys.stderr)
        return 1
    pages.sort(key=lambda page: (len(page[0].parts), str(page[0])))
    for page, _, _, markdown in pages:
        (out_dir / page).parent.mkdir(parents=True, exist_ok=True)
        (out_dir / page).write_text(markdown)
    lines = ["# C++ reference", "",
             "The header-only core (`include/agonist/`, Eigen only) and the model layer with the control tree "
             "(`include/agonist/arm/`, on Pinocchio), generated by Doxygen from the headers' `///` comments. "
             "`#include <agonist/agonist.hpp>` brings in the core; CMake targets `agonist::core` (the core) "
             "and `agonist::model` (the model layer and the control tree).", "",
             "| header | what it holds |", "|---|---|"]
    for page, relative, text, _ in pages:
        lines.append(f"| [`{relative}`]({page.as_posix()}) | {escape(text).replace('|', '&#124;')} |")
    (out_dir / "index.md").write_text("\n".join(lines) + "\n")
    print(f"{len(pages)} header pages written to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
