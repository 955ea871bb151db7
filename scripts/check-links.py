#!/usr/bin/env python3
"""Every relative Markdown link of README.md and docs/*.md (or of the files given) resolves:
the linked file exists and, for `path#anchor` or `#anchor`, the anchor is one of the target's
headings (GitHub's rule: lower case, punctuation dropped, spaces to hyphens, "-1", "-2", ... for
repeats). Prints each broken link as `file:line: link: why` and exits 1 if there is one.

    python3 scripts/check-links.py            # README.md and docs/*.md
    python3 scripts/check-links.py FILE.md ...
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")


def lines_outside_code(text):
    """(line number, line) of the lines outside fenced code blocks."""
    fenced = False
    for n, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield n, line


def slug(heading):
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link shows its text
    text = text.replace("`", "").replace("*", "")
    text = text.strip().lower()
    text = "".join(c for c in text if c.isalnum() or c in "_- ")
    return text.replace(" ", "-")


def anchors(path, cache={}):
    if path not in cache:
        seen = {}
        out = set()
        for _, line in lines_outside_code(path.read_text(encoding="utf-8")):
            m = HEADING.match(line)
            if not m:
                continue
            s = slug(m.group(2))
            k = seen.get(s, 0)
            seen[s] = k + 1
            out.add(s if k == 0 else f"{s}-{k}")
        cache[path] = out
    return cache[path]


def check(md):
    broken = []
    count = 0
    for n, line in lines_outside_code(md.read_text(encoding="utf-8")):
        line = re.sub(r"``[^`]*``|`[^`]*`", "x", line)  # links are not looked for in code spans
        for m in LINK.finditer(line):
            target = m.group(1)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:, ...
                continue
            count += 1
            path, _, anchor = target.partition("#")
            dest = (md.parent / path).resolve() if path else md
            if not dest.exists():
                broken.append(f"{md.relative_to(ROOT)}:{n}: {target}: no such file")
            elif anchor and dest.is_file() and dest.suffix == ".md":
                if anchor not in anchors(dest):
                    broken.append(f"{md.relative_to(ROOT)}:{n}: {target}: no heading #{anchor}")
            elif anchor:
                broken.append(f"{md.relative_to(ROOT)}:{n}: {target}: an anchor into a non-Markdown file")
    return count, broken


def main():
    files = [Path(a).resolve() for a in sys.argv[1:]] or [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    total, broken = 0, []
    for md in files:
        c, b = check(md)
        total += c
        broken += b
    for b in broken:
        print(b)
    print(f"{total} relative links in {len(files)} files, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
