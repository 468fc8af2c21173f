"""Pictures of a Diagram: Drake's ``GetGraphvizString`` rendered by Graphviz's ``dot``.

The SVG carries the SHA-256 of the DOT source it was rendered from in a comment, so a test can
tell whether a committed picture is out of date without needing ``dot`` itself.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
from pathlib import Path

from drake_mon.util.errors import DrakeMonError
from drake_mon.util.files import atomic_file

_STAMP = re.compile(r"<!-- drake_mon dot-sha256: ([0-9a-f]{64}) -->")


_SYSTEM_ID = re.compile(r"(\b_|\bs|cluster)(\d+)")


def graphviz_source(diagram, max_depth: int = 1) -> str:
    """The diagram's DOT source (its blocks, not their insides, at ``max_depth`` = 1).

    Drake names DOT nodes after the systems' process-wide ids, which depend on how many
    systems were made before, and emits the edges in an order that varies from run to run;
    ids are renumbered in order of appearance and the edges sorted, so that the same diagram
    always gives the same source.
    """
    source = diagram.GetGraphvizString(max_depth=max_depth)
    renumber = {}

    def canonical(m):
        number = renumber.setdefault(m.group(2), str(len(renumber)))
        return m.group(1) + number

    lines = _SYSTEM_ID.sub(canonical, source).splitlines()
    edges = iter(sorted(line for line in lines if " -> " in line))
    return "\n".join(next(edges) if " -> " in line else line for line in lines) + "\n"


def dot_digest(source: str) -> str:
    return hashlib.sha256(source.encode()).hexdigest()


def stamped_digest(svg_path) -> str | None:
    """The DOT digest recorded in an SVG written by :func:`write_diagram_picture`."""
    m = _STAMP.search(Path(svg_path).read_text(errors="replace"))
    return m.group(1) if m else None


def write_diagram_picture(diagram, output, max_depth: int = 1) -> Path:
    """Writes the diagram as .dot, .svg or .png (atomically)."""
    output = Path(output)
    source = graphviz_source(diagram, max_depth)
    fmt = output.suffix.lstrip(".").lower()
    if fmt == "dot":
        payload = source.encode()
    elif fmt in ("svg", "png"):
        dot = shutil.which("dot")
        if dot is None:
            raise DrakeMonError("diagram", "Graphviz 'dot' is not installed (apt-get install "
                                "graphviz); write a .dot file instead")
        run = subprocess.run([dot, f"-T{fmt}"], input=source.encode(), capture_output=True,
                             check=False)
        if run.returncode != 0:
            raise DrakeMonError("diagram", f"dot failed: {run.stderr.decode().strip()}")
        payload = run.stdout
        if fmt == "svg":
            text = payload.decode()
            stamp = f"<!-- drake_mon dot-sha256: {dot_digest(source)} -->\n"
            head, sep, rest = text.partition("<svg")
            payload = (head + stamp + sep + rest).encode()
    else:
        raise DrakeMonError("diagram", f"unknown picture format {output.suffix!r} "
                            "(use .svg, .png or .dot)")
    with atomic_file(output) as tmp:
        tmp.write_bytes(payload)
    return output
