"""Every command line the README and docs/*.md print works as printed, and every sample
output the README prints is what a fresh run prints (numbers within their printed precision).

The commands run in one scratch folder (``diagrams/`` linked in, the README's own scenario
recipe written there), in the order the pages print them, in process (``cli.main``). A
``drake-mon`` line runs as printed unless :data:`QUICK` gives it a quick variant (then its
real run is in the long set); a synopsis (``drake-mon run SCENARIO.yaml -o DIR``) and a
fragment (``drake-mon plan --warm-start``) name a subcommand and options that exist; a
``make`` line is its Makefile recipe (``make demo`` its ``drake-mon`` line; ``make notebooks``
and ``make notebook`` run against a stand-in ``jupyter`` that records its arguments, and the
real notebook in the long set); a line no test here runs is in :data:`ELSEWHERE` with the
test that covers it or why not. A new printed line that is none of these fails
:func:`test_every_printed_command_is_accounted_for`.

The long set (``DRAKE_MON_LONG=1``; the default suite deselects it, see conftest.py): the
real campaign and gain map, and ``make notebook`` with Jupyter.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from drake_mon import cli

from readme_commands import (blocks, printed_commands, python_blocks, sample_matches,
                             samples)

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

ELSEWHERE = {
    "make test": "the suite itself (.ci/run)",
    "make docs": "tests/test_docs.py::test_api_reference_builds_without_warnings runs its "
                 "recipe, checked by test_make_docs_is_the_api_build",
    "make bench": "the benchmarks: minutes to hours (benchmarks/RESULTS.md)",
    "make mutation": "mutation testing: 40 min to 3 h (benchmarks/MUTATION.md)",
    "python notebooks/nbhelpers.py --store-plans": "re-makes the tracked stored plans: by hand",
    "drake-mon sweep diagrams/campaign_dropout.yaml -o out/dropout --scheduler "
    "tcp://head:8786": "an example address of a Dask cluster (parsed here, not run)",
}
"""Printed lines this test does not run: why, or which test runs them."""


def _quick_campaign(scratch: Path) -> str:
    """campaign_dropout.yaml with two dropout levels, one run each, 12 s missions."""
    data = yaml.safe_load((ROOT / "diagrams" / "campaign_dropout.yaml").read_text())
    data["base"] = str(ROOT / "diagrams" / data["base"])
    data["parameters"][0].pop("linspace", None)
    data["parameters"][0]["values"] = [0.0, 0.5]
    data.update(runs=1, fixed={"t_final": 12.0})
    path = scratch / "quick" / "campaign_dropout.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(yaml.safe_dump(data))
    return str(path)


QUICK = {
    "drake-mon sweep diagrams/campaign_dropout.yaml -o out/dropout":
        lambda s: ["sweep", _quick_campaign(s), "-o", "out/dropout", "--workers", "0"],
    "drake-mon sweep diagrams/campaign_dropout.yaml -o out/dropout --workers 1":
        lambda s: ["sweep", _quick_campaign(s), "-o", "out/dropout", "--workers", "1"],
    "drake-mon gain-map diagrams/paper_3uav.yaml diagrams/five_uav_two_leaders.yaml -o "
    "out/gain_map": lambda s: ["gain-map", "diagrams/paper_3uav.yaml",
                               "diagrams/five_uav_two_leaders.yaml", "-o", "out/gain_map",
                               "--grid", "3"],
}
"""Printed lines that run as a quick variant here (argv in the scratch folder); the long set
runs them as printed."""


def _all_commands():
    out = []
    for page in PAGES:
        out += printed_commands(page.read_text(), str(page.relative_to(ROOT)))
    return out


COMMANDS = _all_commands()


def _argv(text: str) -> list[str] | None:
    """The drake-mon arguments of a printed line, or None for another program."""
    words = shlex.split(text)
    if words and re.fullmatch(r"(\.venv/bin/)?drake-mon", words[0]):
        return words[1:]
    return None


def _recipe(target: str) -> list[str]:
    lines = (ROOT / "Makefile").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{target}:"))
    body = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        body.append(line.strip().lstrip("@"))
    return body


def _demo_argv() -> list[str]:
    makefile = (ROOT / "Makefile").read_text()
    out = re.search(r"^OUT \?= (\S+)", makefile, re.M).group(1)
    line = next(c for c in _recipe("demo") if "drake-mon" in c)
    return _argv(line.replace("$(BIN)/", "").replace("$(OUT)", out))


def _parses(argv) -> bool:
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            cli.build_parser().parse_args(argv)
        return True
    except (cli.DrakeMonError, SystemExit):
        return False


def _kind(c) -> str:
    """How a printed line is checked: run, quick, synopsis, fragment, make, elsewhere."""
    if c.text in ELSEWHERE:
        return "elsewhere"
    if c.text.startswith("make "):
        return "make"
    argv = _argv(c.text)
    if argv is None:
        return "unknown"
    if c.synopsis:
        return "synopsis"
    key = " ".join(["drake-mon", *argv])
    if key in QUICK:
        return "quick"
    positional = [w for w in argv[1:] if not w.startswith("-")]
    if not _parses(argv) and not positional:
        return "fragment"
    return "run"


def test_every_printed_command_is_accounted_for():
    """Each printed line is one this test checks, and each ELSEWHERE and QUICK entry is
    still printed (a stale entry is an error too)."""
    unknown = [f"{c.page}:{c.line}: {c.text}" for c in COMMANDS if _kind(c) == "unknown"]
    assert not unknown, f"printed command lines that no test runs: {unknown}"
    printed = {c.text for c in COMMANDS} | {" ".join(["drake-mon", *(_argv(c.text) or [])])
                                             for c in COMMANDS}
    assert set(ELSEWHERE) <= printed
    assert set(QUICK) <= printed


def test_synopses_and_fragments_name_real_subcommands_and_options():
    """``drake-mon run SCENARIO.yaml -o DIR [--plan P]``, ``drake-mon plan --warm-start``: the
    subcommand exists and so does every option printed; an example the parser must read
    (the scheduler's address) parses."""
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction)).choices
    wrong = []
    for c in COMMANDS:
        kind = _kind(c)
        argv = _argv(c.text)
        if kind not in ("synopsis", "fragment", "elsewhere") or argv is None:
            continue
        words = [w for w in re.split(r"[\s\[\]()|…]+", " ".join(argv)) if w]
        name = words[0] if words else ""
        if name in ("", "COMMAND", "--version", "--help"):  # the program alone, its options
            continue
        if name not in sub:
            wrong.append(f"{c.page}:{c.line}: no subcommand {name!r}")
            continue
        options = {o for a in sub[name]._actions for o in a.option_strings}
        wrong += [f"{c.page}:{c.line}: {name} has no option {w}" for w in words[1:]
                  if w.startswith("-") and w not in options]
        if kind == "elsewhere" and not _parses(argv):
            wrong.append(f"{c.page}:{c.line}: does not parse")
    assert not wrong, wrong


# --- the lines that run --------------------------------------------------------------------

@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """The folder the printed commands run in: ``diagrams/`` and ``notebooks/`` linked in,
    every scenario the README writes out (a ``yaml`` block starting ``name: X``) as X.yaml."""
    folder = tmp_path_factory.mktemp("readme")
    (folder / "diagrams").symlink_to(ROOT / "diagrams")
    for page in PAGES:
        for b in blocks(page.read_text()):
            m = re.match(r"name: (\w+)$", b.lines[0].strip()) if b.lines else None
            if b.lang == "yaml" and m and "vehicles:" in "\n".join(b.lines):
                (folder / f"{m.group(1)}.yaml").write_text("\n".join(b.lines) + "\n")
    return folder


STDERR: list = []


def _run(argv, scratch: Path, monkeypatch, capsys) -> str:
    monkeypatch.chdir(scratch)
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert status == 0, f"drake-mon {' '.join(argv)} ended with {status}: {err}"
    STDERR.append(err.strip())
    return out.strip()


RUN = []
for _c in COMMANDS:
    if _kind(_c) in ("run", "quick") or _c.text == "make demo":
        key = " ".join(_demo_argv() if _c.text == "make demo" else _argv(_c.text))
        if key not in RUN:
            RUN.append(key)
OUTPUTS: dict = {}


@pytest.mark.slow
@pytest.mark.parametrize("command", RUN)
def test_printed_command_runs(command, scratch, monkeypatch, capsys):
    """Each printed drake-mon line (once, in the order printed; ``make demo`` as its recipe's
    line) ends with status 0 in the scratch folder; QUICK lines as their quick variant."""
    argv = shlex.split(command)
    if f"drake-mon {command}" in QUICK:
        argv = QUICK[f"drake-mon {command}"](scratch)
    if argv[0] == "diagram" and shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is missing (make system-deps installs it)")
    OUTPUTS[command] = _run(argv, scratch, monkeypatch, capsys)
    if argv[0] == "sweep":  # its one result line on stdout, nothing on stderr
        assert STDERR[-1] == "", STDERR[-1]


def _sample_cases():
    out = []
    text = (ROOT / "README.md").read_text()
    for commands, lines in samples(text):
        assert len(commands) == len(lines), (commands, lines)
        for command, line in zip(commands, lines):
            argv = _demo_argv() if command == "make demo" else _argv(command)
            out.append((" ".join(argv), line))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("command, sample", _sample_cases())
def test_readme_sample_output_is_a_fresh_runs(command, sample, scratch, monkeypatch, capsys):
    """The README's sample line of a command (the ``text`` block after its ``sh`` block) is
    what the command prints today: its words, and its numbers to their last printed digit.
    When a change moves a figure, update the README's line."""
    assert command in RUN and f"drake-mon {command}" not in QUICK
    out = OUTPUTS.get(command)
    if out is None:  # run alone (-k): fly it here
        out = _run(shlex.split(command), scratch, monkeypatch, capsys)
    problem = sample_matches(sample, out)
    assert not problem, f"README's sample of `{command}`: {problem}"


@pytest.mark.slow
def test_readme_python_prints_what_its_comments_say(scratch, monkeypatch, capsys):
    """The README's Python blocks run in the scratch folder and print, line by line, what
    the ``# `` comment after each ``print`` shows."""
    monkeypatch.chdir(scratch)
    cases = python_blocks((ROOT / "README.md").read_text())
    assert cases and all(shown for _, shown in cases)
    for code, shown in cases:
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})  # noqa: S102
        printed = capsys.readouterr().out.strip().splitlines()
        assert len(printed) == len(shown), printed
        for sample, line in zip(shown, printed):
            problem = sample_matches(sample, line)
            assert not problem, f"README's Python: {problem}"


@pytest.mark.slow
def test_the_readmes_committed_figures_say_what_a_fresh_run_draws(scratch):
    """A picture the README shows from diagrams/ (Fig. 6: each intercept's outcome and miss
    in its panel titles) says what the same figure of the fresh ``make demo`` says: the
    titles every figure keeps as its PNG ``Description`` (drake_mon.viz.figures.titles).
    Re-make it with ``make demo`` and copy it when this fails."""
    from PIL import Image

    demo = scratch / _demo_argv()[_demo_argv().index("-o") + 1]
    if not demo.is_dir():
        pytest.skip("run with test_printed_command_runs (make demo) first")
    shown = re.findall(r"\]\(diagrams/(\w+\.png)\)", (ROOT / "README.md").read_text())
    checked = 0
    for name in shown:
        fresh = demo / name
        if not fresh.is_file():
            continue
        with Image.open(ROOT / "diagrams" / name) as a, Image.open(fresh) as b:
            committed, now = a.info.get("Description"), b.info.get("Description")
        assert now and committed == now, (name, committed, now)
        checked += 1
    assert checked, shown


# --- make --------------------------------------------------------------------------------

def test_make_demo_and_docs_are_the_lines_printed():
    """``make demo`` is the README's drake-mon line (the comment after it says so), ``make
    docs`` is the API build tests/test_docs.py runs."""
    readme = (ROOT / "README.md").read_text()
    demo = " ".join(["drake-mon", *_demo_argv()])
    assert re.search(r"make demo\s+# = \.venv/bin/" + re.escape(demo), readme)
    assert _recipe("docs") == ["$(BIN)/python docs/build_api.py out/api"]


def _fake_venv(folder: Path) -> Path:
    """A stand-in .venv whose stamps are up to date and whose ``jupyter`` records its
    arguments (one line per call in folder/jupyter.args)."""
    venv = folder / "venv"
    (venv / "bin").mkdir(parents=True)
    for name in ("python", "jupyter"):
        script = venv / "bin" / name
        script.write_text(f"#!/bin/sh\necho \"$@\" >> {folder}/{name}.args\n")
        script.chmod(0o755)
    (folder / "pyproject.toml").write_text("")
    for stamp in (".installed", ".installed-notebooks"):
        os.utime(folder / "pyproject.toml", (1, 1))
        (venv / stamp).write_text("")
    return venv


def _make(folder: Path, *args, env=None) -> str:
    if shutil.which("make") is None:
        pytest.skip("make is missing")
    venv = _fake_venv(folder) if not (folder / "venv").exists() else folder / "venv"
    run = subprocess.run(["make", "-s", "-f", str(ROOT / "Makefile"), f"VENV={venv}", *args],
                         cwd=folder, capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    return (folder / "jupyter.args").read_text().strip().splitlines()[-1]


def _without_display():
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def test_make_notebooks_starts_jupyterlab_as_root_and_without_a_display(tmp_path):
    """``make notebooks``: JupyterLab on notebooks/, ``--allow-root`` exactly when run as
    root (JupyterLab refuses root otherwise), ``--no-browser`` on Linux without a display,
    ``JUPYTER_ARGS`` passed on (the README's ``--ip=0.0.0.0``)."""
    args = _make(tmp_path, "notebooks", env=_without_display()).split()
    assert args[:2] == ["lab", "notebooks/"]
    assert ("--allow-root" in args) == (os.getuid() == 0)
    assert ("--no-browser" in args) == sys.platform.startswith("linux")
    args = _make(tmp_path, "notebooks", "JUPYTER_ARGS=--ip=0.0.0.0",
                 env={**os.environ, "DISPLAY": ":0"}).split()
    assert "--ip=0.0.0.0" in args and "--no-browser" not in args


def test_make_notebook_writes_the_executed_notebook_with_output(tmp_path):
    """``make notebook NB=…`` runs ``jupyter execute`` with ``--output`` (nbclient writes
    nothing without it) into notebooks/out/, and the installed nbclient has the option."""
    for c in COMMANDS:
        m = re.fullmatch(r"make notebook(?: NB=(\w+))?", c.text)
        if m is None:
            continue
        name = m.group(1) or "01_paper_reproduction"
        assert (ROOT / "notebooks" / f"{name}.ipynb").is_file(), c
        line = _make(tmp_path, "notebook", *([f"NB={name}"] if m.group(1) else []))
        assert line == f"execute notebooks/{name}.ipynb --output=out/{name}"
        assert (tmp_path / "notebooks" / "out").is_dir()
    jupyter = Path(sys.executable).with_name("jupyter")
    if not jupyter.is_file():
        pytest.skip("jupyter is not installed (the notebooks extra)")
    helped = subprocess.run([str(jupyter), "execute", "--help"], capture_output=True,
                            text=True, timeout=120)
    assert "--output=" in helped.stdout


# --- the long set ------------------------------------------------------------------------

@pytest.mark.long
@pytest.mark.parametrize("command", sorted(QUICK))
def test_printed_command_runs_as_printed(command, scratch, monkeypatch, capsys):
    """The QUICK lines as printed (a 200-run campaign, a 41 × 41 gain map)."""
    _run(_argv(command), scratch, monkeypatch, capsys)


@pytest.mark.long
def test_make_notebook_runs_the_notebook(tmp_path):
    """``make notebook``'s recipe for real (JupyterLab's kernel, full mode): the executed
    notebook lands in notebooks/out/ and the stored one is unchanged."""
    jupyter = Path(sys.executable).with_name("jupyter")
    if not jupyter.is_file():
        pytest.skip("jupyter is not installed (the notebooks extra)")
    name = "01_paper_reproduction"
    stored = (ROOT / "notebooks" / f"{name}.ipynb").read_bytes()
    (ROOT / "notebooks" / "out").mkdir(exist_ok=True)
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
    env.pop("DRAKE_MON_NOTEBOOK_TEST", None)
    run = subprocess.run([str(jupyter), "execute", f"notebooks/{name}.ipynb",
                          f"--output=out/{name}"], cwd=ROOT, capture_output=True, text=True,
                         env=env, timeout=3600)
    assert run.returncode == 0, run.stderr[-2000:]
    written = ROOT / "notebooks" / "out" / f"{name}.ipynb"
    cells = json.loads(written.read_text())["cells"]
    assert sum(bool(c.get("outputs")) for c in cells if c["cell_type"] == "code") >= 5
    assert (ROOT / "notebooks" / f"{name}.ipynb").read_bytes() == stored
