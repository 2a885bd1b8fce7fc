"""Offline link check of the repository's Markdown pages: every relative link and image resolves.

A link ``[text](path#anchor)`` or an image ``![alt](path)`` in README.md, CHANGELOG.md and docs/**.md
must name a file (or folder) committed to the repository -- never one outside it or one only this
machine has, such as an ignored results folder (git decides what is committed; without git, the
file must exist) -- and, for ``#anchor`` into a Markdown page, a heading of that page under
GitHub's anchor rule (lower case; punctuation but ``-`` and ``_`` dropped; spaces to ``-``; a
repeated heading gets ``-1``, ``-2`` ...). Web addresses (http, https, mailto) are not fetched:
the check runs without a network.

    python tools/check_links.py            # one line per broken link; exit 1 if any
"""

from __future__ import annotations

import functools
import re
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path
from urllib.parse import unquote

ROOT = Path(__file__).resolve().parents[1]

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
_CODE = re.compile(r"`[^`\n]*`")
_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_HTML = re.compile(r"<(?:img|a)\s[^>]*?(?:src|href)=[\"']([^\"']+)[\"']", re.I)
_ID = re.compile(r"<a\s[^>]*?(?:id|name)=[\"']([^\"']+)[\"']", re.I)
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$", re.M)


def pages(root: Path = ROOT) -> list[Path]:
    """The Markdown pages checked: the top-level ones and everything under docs/ (no build output)."""
    found = [p for p in (root / "README.md", root / "CHANGELOG.md") if p.exists()]
    found += sorted(p for p in (root / "docs").rglob("*.md") if "_build" not in p.parts)
    return found


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text (the rule myst_heading_anchors follows too)."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links keep their text
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every anchor a Markdown page defines: its headings' slugs and explicit ``<a id=...>``."""
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    seen: dict[str, int] = {}
    out = set(_ID.findall(text))
    for _, title in _HEADING.findall(text):
        s = slug(title)
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    return out


def links(page: Path) -> Iterable[tuple[int, str]]:
    """(line, target) of every link and image of a page, outside code blocks and code spans."""
    text = page.read_text(encoding="utf-8")
    text = _FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    for lineno, line in enumerate(text.splitlines(), 1):
        line = _CODE.sub("", line)
        for target in [*_LINK.findall(line), *_HTML.findall(line)]:
            yield lineno, target


@functools.cache
def committed(root: Path = ROOT) -> frozenset[Path] | None:
    """The files git tracks under ``root`` and their folders (None: not a git checkout)."""
    try:
        proc = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if proc.returncode != 0:
        return None
    files = {(root / f).resolve() for f in proc.stdout.decode().split("\0") if f}
    return frozenset(files | {d for f in files for d in f.parents if d.is_relative_to(root)})


def broken(page: Path, root: Path = ROOT) -> list[str]:
    """One message per link of ``page`` that does not resolve inside ``root``."""
    out = []
    for lineno, target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:, data:
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / unquote(path)).resolve() if path else page
        where = f"{page.relative_to(root)}:{lineno}: {target}"
        if not dest.is_relative_to(root):
            out.append(f"{where}: points outside the repository")
        elif not dest.exists():
            out.append(f"{where}: no such file")
        elif (tracked := committed(root)) is not None and dest not in tracked:
            out.append(f"{where}: not committed (git add it, or link a committed file)")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            out.append(f"{where}: no heading with anchor #{anchor} in {dest.relative_to(root)}")
    return out


def main(argv: list[str] | None = None) -> int:
    """Check the given pages (default: :func:`pages`); print the broken links; 1 if any."""
    todo = [Path(a).resolve() for a in argv] if argv else pages()
    problems = [msg for p in todo for msg in broken(p)]
    for msg in problems:
        print(msg)
    print(f"{len(todo)} pages, {len(problems)} broken links", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
