"""Reading a class's Google-style docstring, so that one description serves the code, the
docs' tables and the command lines' ``--help``."""

from __future__ import annotations

import re


def attribute_docs(kind: type) -> dict[str, str]:
    """Each attribute of ``kind`` → its description, read from the docstring's ``Attributes``
    section (continuation lines joined; a line naming several attributes, ``a, b: ...``, gives
    each of them its text). Empty if the class has no such section."""
    doc = kind.__doc__ or ""
    if "Attributes:" not in doc:
        return {}
    described: dict[str, list[str]] = {}
    current: list[str] = []
    entry_indent: int | None = None
    for line in doc.split("Attributes:", 1)[1].splitlines():
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        entry_indent = indent if entry_indent is None else entry_indent
        if indent < entry_indent:
            break  # the next section
        head, colon, rest = line.strip().partition(": ")
        if (
            indent == entry_indent
            and colon
            and all(n.strip().isidentifier() for n in head.split(","))
        ):
            current = [rest]
            for name in head.split(","):
                described[name.strip()] = current
        elif current:
            current.append(line.strip())
    return {name: " ".join(lines) for name, lines in described.items()}


def markdown_roles(text: str) -> str:
    """Sphinx roles and literals as Markdown: ``x`` → `x`; :class:`~a.b.C` → `C`."""
    text = re.sub(r":\w+:`~?([\w.]+)`", lambda m: f"`{m.group(1).rsplit('.', 1)[-1]}`", text)
    return text.replace("``", "`")


def plain_roles(text: str) -> str:
    """Sphinx roles and literals as plain text, for a terminal: ``x`` → x; :class:`~a.b.C` → C."""
    return markdown_roles(text).replace("`", "")
