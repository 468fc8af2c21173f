"""The API reference: HTML pages from drake_mon's docstrings, by pdoc (``make docs``).

    python docs/build_api.py [OUT]       # default out/api/; open OUT/index.html

Any warning pdoc raises while it imports and renders the package (a module that does not
import, a docstring it cannot parse, a reference it cannot resolve) fails the build, as CI
runs it (``tests/test_docs.py``); warnings from other packages imported on the way (Drake,
matplotlib) do not count.
"""

from __future__ import annotations

import functools
import re
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

ROLE = re.compile(r":(?:func|mod|class|meth|attr|data|obj|exc):"
                  r"`~?(?:[^`<]*?<([^>`]+)>|([^`]+))`")
"""A Sphinx cross-reference (``:func:`name```, ``:meth:`text <target>```): the docstrings
use them, pdoc does not read them; each becomes a backticked name, which pdoc links."""


def _read_roles(convert):
    @functools.wraps(convert)
    def with_roles(docstring, docformat, source_file):
        text = ROLE.sub(lambda m: "`" + (m.group(1) or m.group(2)).lstrip(".") + "`", docstring)
        return convert(text, docformat, source_file)
    cached = functools.lru_cache(maxsize=None)(with_roles)
    cached.reads_roles = True
    return cached


def build(out: Path) -> list[str]:
    """Writes the reference into ``out``; returns the warnings that count (empty: success)."""
    import matplotlib

    matplotlib.use("Agg")
    import pdoc
    import pdoc.render

    import drake_mon.campaign as campaign

    for name in campaign.__all__:  # its names load on first use; pdoc reads the module's dict
        getattr(campaign, name)
    pdoc_dir = str(Path(pdoc.__file__).parent)
    ours = str(ROOT / "drake_mon")
    import pdoc.render_helpers

    if not getattr(pdoc.docstrings.convert, "reads_roles", False):
        pdoc.docstrings.convert = _read_roles(pdoc.docstrings.convert)
    import drake_mon.mission as mission

    for name in mission.__all__:  # the diagram's names, re-exported on first use
        getattr(mission, name)
    # No embedded source (it made the reference 17 MB): each page links its module's file.
    pdoc.render.configure(docformat="google", show_source=False,
                          footer_text="drake_mon — API reference from the docstrings")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc("drake_mon", output_directory=out)
    _land_on_the_package(Path(out))
    return [f"{w.filename}:{w.lineno}: {w.category.__name__}: {w.message}" for w in caught
            if w.filename.startswith((pdoc_dir, ours))]


def _land_on_the_package(out: Path) -> None:
    """index.html opens the package's page, whose docstring starts with "Start here" (pdoc's
    own index is a bare list of modules)."""
    (out / "index.html").write_text(
        '<!doctype html><meta charset="utf-8"><title>drake_mon API reference</title>'
        '<meta http-equiv="refresh" content="0; url=drake_mon.html">'
        '<p>Start here: <a href="drake_mon.html">drake_mon</a>.</p>\n')


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else ROOT / "out" / "api"
    problems = build(out)
    for p in problems:
        print(f"docs: warning as error: {p}", file=sys.stderr)
    if problems:
        return 1
    print(f"wrote the API reference to {out}/ (open {out / 'index.html'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
