"""BENCHMARKS.md's sections: each bench script owns one, between its begin and end markers, and rewrites only that."""

from __future__ import annotations

from pathlib import Path

__all__ = ["markers", "write_section"]


def markers(tag: str) -> tuple[str, str]:
    """The begin and end markers of the section ``tag`` (HTML comments, invisible when rendered)."""
    return f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"


def write_section(path: Path, section: str, tag: str) -> None:
    """Replace the section ``tag`` of the Markdown file at ``path`` by ``section`` (which carries the markers).

    A file without that section gets it appended; a missing file is created
    with a ``# Benchmarks`` title.
    """
    begin, end = markers(tag)
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    if begin in text and end in text:
        pre, rest = text.split(begin, 1)
        post = rest.split(end, 1)[1].lstrip("\n")
        text = pre + section + ("\n" + post if post else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    path.write_text(text)
