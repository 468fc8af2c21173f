"""What the README and docs/*.md print for a user to type, and the sample outputs they show.

* :func:`printed_commands` — every command line of a page: the lines of its ``sh`` blocks and
  its inline code spans that start with ``make``, ``drake-mon`` (or ``.venv/bin/drake-mon``),
  ``.venv/bin/jupyter`` or ``python``;
* :func:`samples` — each ``text`` block that follows an ``sh`` block: one sample line per
  command of that block;
* :func:`python_blocks` — each ``python`` block with the ``# `` comment lines that follow its
  ``print`` calls (what they print);
* :func:`sample_matches` — a sample line against a fresh output: the text equal, each number
  within the precision it is printed with, ``…`` standing for anything.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

STARTS = re.compile(r"^(make\s+[a-z]|(\.venv/bin/)?drake-mon(\s|$)|\.venv/bin/jupyter\s|"
                    r"(\.venv/bin/)?python\s+\S+\.py)")
"""How a printed command line starts."""

PLACEHOLDER = re.compile(r"…|\[|\(|\||\b[A-Z][A-Z_]*[A-Z]\b(?!=)|\b(N|P|S|F|B)\b")
"""A synopsis, not a line to type: an ellipsis, an optional part, a choice, a metavariable
(SCENARIO.yaml, DIR, N)."""


@dataclass
class Block:
    lang: str
    lines: list
    start: int  # line number of the opening fence (1-based)


@dataclass
class Command:
    text: str  # the command as printed, whitespace collapsed, without its comment
    page: str
    line: int
    synopsis: bool = field(default=False)


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a markdown page (fences may be indented)."""
    out, lang, body, start = [], None, [], 0
    for k, line in enumerate(text.splitlines(), 1):
        m = re.match(r"^\s*```(\S*)\s*$", line)
        if m and lang is None:
            lang, body, start = m.group(1) or "text", [], k
        elif m and lang is not None and not m.group(1):
            out.append(Block(lang, body, start))
            lang = None
        elif lang is not None:
            body.append(line)
    return out


def _command(text: str) -> str:
    """A line of an sh block without its comment (`` # …`` after the command)."""
    text = re.split(r"\s+#\s", " " + text.strip(), maxsplit=1)[0]
    return " ".join(text.split())


def printed_commands(text: str, page: str) -> list[Command]:
    """Every command line of a page, in the order it appears."""
    found = []
    fenced = set()
    for b in blocks(text):
        fenced.update(range(b.start, b.start + len(b.lines) + 2))
        if b.lang != "sh":
            continue
        for k, line in enumerate(b.lines, b.start + 1):
            cmd = _command(line)
            if cmd and STARTS.match(cmd):
                found.append(Command(cmd, page, k))
    # Inline code spans outside the fenced blocks (a span may wrap onto the next line).
    lines = text.splitlines()
    prose = "\n".join("" if k in fenced else line for k, line in enumerate(lines, 1))
    for m in re.finditer(r"(?<!`)`([^`\n]+(?:\n[^`\n]+)?)`(?!`)", prose):
        cmd = " ".join(m.group(1).split())
        if STARTS.match(cmd):
            found.append(Command(cmd, page, prose.count("\n", 0, m.start()) + 1))
    found.sort(key=lambda c: c.line)
    for c in found:
        c.synopsis = bool(PLACEHOLDER.search(c.text.partition(" ")[2]))
    return found


def samples(text: str) -> list[tuple[list[str], list[str]]]:
    """(commands, sample lines) of each ``text`` block right after an ``sh`` block."""
    out = []
    bs = blocks(text)
    for a, b in zip(bs, bs[1:]):
        if a.lang == "sh" and b.lang == "text":
            commands = [_command(x) for x in a.lines if _command(x)]
            out.append((commands, [x.strip() for x in b.lines if x.strip()]))
    return out


def python_blocks(text: str) -> list[tuple[str, list[str]]]:
    """(code, printed samples) of each ``python`` block: a sample is the ``# `` comment that
    follows a line holding ``print(``."""
    out = []
    for b in blocks(text):
        if b.lang != "python":
            continue
        shown = [b.lines[k + 1].strip()[2:] for k in range(len(b.lines) - 1)
                 if "print(" in b.lines[k] and b.lines[k + 1].strip().startswith("# ")]
        out.append(("\n".join(b.lines), shown))
    return out


NUMBER = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def _pattern(sample: str) -> tuple[str, list[str]]:
    """A regex for the sample (numbers captured, ``…`` anything) and its numbers."""
    parts, numbers = [], []
    for k, piece in enumerate(sample.split("…")):
        if k:
            parts.append(".*?")
        last = 0
        for m in re.finditer(NUMBER, piece):
            parts.append(re.escape(piece[last:m.start()]))
            parts.append(f"({NUMBER})")
            numbers.append(m.group(0))
            last = m.end()
        parts.append(re.escape(piece[last:]))
    return "".join(parts), numbers


def sample_matches(sample: str, output: str) -> str:
    """"" when ``output`` is what ``sample`` shows (its text, each number to the last digit
    the sample prints: 0.078 holds 0.0775 … 0.0785), else what differs."""
    regex, numbers = _pattern(sample)
    m = re.fullmatch(regex, output.strip(), re.S)
    if m is None:
        return f"the text differs:\n  sample: {sample}\n  fresh:  {output.strip()}"
    wrong = []
    for printed, got in zip(numbers, m.groups()):
        decimals = len(printed.split("e")[0].partition(".")[2])
        exponent = int(printed.split("e")[1]) if "e" in printed else 0
        tolerance = 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9)
        if abs(float(got) - float(printed)) > tolerance:
            wrong.append(f"{printed} (fresh: {got})")
    if wrong:
        return (f"numbers differ beyond their printed precision: {', '.join(wrong)}\n"
                f"  sample: {sample}\n  fresh:  {output.strip()}")
    return ""
