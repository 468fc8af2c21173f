"""The documentation against the real thing.

* ``docs/outputs.md`` lists every field of every output file: the command line writes each
  file here (a plan, the paper mission, a short monitoring run, ``verify``, ``gain-map``, a
  two-run campaign) and every field written must be documented, every field documented
  written (unless marked optional), and every documented list of values must hold the
  values written and match the code's own list where the code has one.
* The API reference builds from the docstrings without a warning (``make docs``).
* Every ``docs/*.md`` page the README links exists, and every page links back.
"""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_mon import cli

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
OUTPUTS = DOCS / "outputs.md"


# --- the documented fields ------------------------------------------------------------------

def documented_fields(text: str) -> dict:
    """{file kind: [(pattern, meaning, present)]} from the tables after each
    ``<!-- fields: KIND -->`` line."""
    tables = {}
    lines = text.splitlines()
    for k, line in enumerate(lines):
        m = re.match(r"<!-- fields: (.+?) -->", line.strip())
        if not m:
            continue
        rows = []
        for row in lines[k + 1:]:
            if not row.startswith("|"):
                if rows:
                    break
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", row.strip())[1:-1]]
            field = re.fullmatch(r"`([^`]+)`", cells[0])
            if field:
                rows.append((field.group(1), cells[1], cells[2] if len(cells) > 2 else ""))
            else:
                rows.append(None)  # the header and the separator
        tables[m.group(1)] = [r for r in rows if r is not None]
    return tables


def documented_values(meaning: str) -> list | None:
    """The backticked items after ``values:`` in a cell (up to a dash or the end)."""
    m = re.search(r"values: ((?:`[^`]+`(?:, )?)+)", meaning)
    return re.findall(r"`([^`]+)`", m.group(1)) if m else None


def _regex(pattern: str) -> str:
    """``*`` any characters but a dot; ``**`` any characters (a final ``.**``: nothing or a
    dot and anything)."""
    out, k = [], 0
    while k < len(pattern):
        if pattern.startswith(".**", k) and k + 3 == len(pattern):
            out.append(r"(\..*)?")
            k += 3
        elif pattern.startswith("**", k):
            out.append(".+")
            k += 2
        elif pattern[k] == "*":
            out.append("[^.]*")
            k += 1
        else:
            out.append(re.escape(pattern[k]))
            k += 1
    return "".join(out)


def matches(pattern: str, path: str) -> bool:
    """Whether the documented ``pattern`` covers the field ``path`` (see docs/outputs.md)."""
    return re.fullmatch(_regex(pattern), path) is not None


def _holds_records(value) -> bool:
    return isinstance(value, dict) or (isinstance(value, list)
                                       and any(_holds_records(v) for v in value))


def json_paths(value, prefix: str = "", out=None) -> dict:
    """{dotted path: [values]}: dict keys joined with ".", the items of a list of records as
    "[]" (a list of numbers or names is one field)."""
    out = {} if out is None else out
    if isinstance(value, dict):
        for key, v in value.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            out.setdefault(path, []).append(v)
            json_paths(v, path, out)
    elif isinstance(value, list) and _holds_records(value):
        for v in value:
            if _holds_records(v):
                json_paths(v, prefix + "[]", out)
    return out


# --- the real files ---------------------------------------------------------------------------

def _run(*args):
    assert cli.main([str(a) for a in args]) == 0, args


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """{file kind: [{path: [values]}]} of the files the command line writes."""
    tmp = tmp_path_factory.mktemp("docs")
    paper = ROOT / "diagrams" / "paper_3uav.yaml"
    _run("run", paper, "-o", tmp / "paper", "--no-figures")
    watch = tmp / "watch.yaml"  # the long watch's first 105 s: two replans, a switch
    watch.write_text((ROOT / "diagrams" / "long_watch.yaml").read_text() + "\nt_final: 105.0\n")
    _run("run", watch, "-o", tmp / "watch", "--no-figures")
    _run("verify", paper, "-o", tmp / "verify", "--plan", tmp / "paper" / "plan.npz")
    _run("gain-map", paper, "-o", tmp / "gain", "--grid", "2")
    (tmp / "campaign.yaml").write_text(
        f"name: docs\nbase: {paper}\nplan: {tmp / 'paper' / 'plan.npz'}\n"
        "fixed: {t_final: 12.0}\nparameters:\n  - field: network.dropout_probability\n"
        "    values: [0.0, 0.5]\nruns: 1\nmaster_seed: 3\n")
    _run("sweep", tmp / "campaign.yaml", "-o", tmp / "sweep", "--workers", "0")
    _run("export", tmp / "paper" / "plan.npz", "--format", "waypoints", "-o", tmp / "export",
         "--spacing", "10", "--origin", "47.4", "8.5", "30")

    def js(p):
        return json_paths(json.loads(p.read_text()))

    def npz(p):
        with np.load(p) as f:
            return {k: [f[k]] for k in f.files}

    def columns(p):
        with open(p, newline="") as f:
            return {c: [] for c in next(csv.reader(f))}

    return {
        "plan.npz": [npz(tmp / "paper" / "plan.npz")],
        "plan.json": [js(tmp / "paper" / "plan.json")],
        "mission.npz": [npz(tmp / d / "mission.npz") for d in ("paper", "watch")],
        "mission.json": [js(tmp / d / "mission.json") for d in ("paper", "watch")],
        "verify.json": [js(tmp / "verify" / "verify.json")],
        "gain_map.json": [js(tmp / "gain" / "gain_map.json")],
        "runs/run_NNNNNN.json": [js(p) for p in
                                 sorted((tmp / "sweep" / "runs").glob("run_*.json"))],
        "summary.csv": [columns(tmp / "sweep" / "summary.csv")],
        "waypoints.csv": [columns(tmp / "export" / "waypoints.csv")],
        "vehicle.plan": [js(p) for p in sorted((tmp / "export").glob("*.plan"))],
    }


@pytest.fixture(scope="module")
def tables():
    return documented_fields(OUTPUTS.read_text())


def test_every_output_file_has_a_table(tables, outputs):
    assert set(tables) == set(outputs)


def test_every_field_written_is_documented(tables, outputs):
    missing = {}
    for kind, samples in outputs.items():
        patterns = [p for p, _, _ in tables[kind]]
        for sample in samples:
            for path in sample:
                if not any(matches(p, path) for p in patterns):
                    missing.setdefault(kind, set()).add(path)
    assert not missing, ("fields written but not documented — add a row to the table of "
                         f"their file in docs/outputs.md: {missing}")


def test_every_field_documented_is_written(tables, outputs):
    absent = {}
    for kind, rows in tables.items():
        written = [path for sample in outputs[kind] for path in sample]
        for pattern, _, present in rows:
            if "optional" in present:
                continue
            if not any(matches(pattern, path) for path in written):
                absent.setdefault(kind, []).append(pattern)
    assert not absent, ("fields documented in docs/outputs.md that no file wrote (mark a "
                        f"field that only some runs write 'optional: when'): {absent}")


def test_documented_values_hold_the_values_written(tables, outputs):
    wrong = []
    for kind, rows in tables.items():
        for pattern, meaning, _ in rows:
            values = documented_values(meaning)
            if values is None:
                continue
            for sample in outputs[kind]:
                for path, seen in sample.items():
                    if matches(pattern, path):
                        wrong += [(kind, path, v) for v in seen if str(v) not in values]
    assert not wrong, f"values written that docs/outputs.md does not list: {wrong}"


def test_documented_values_are_the_codes_lists(tables):
    from drake_mon.mission import horizon
    from drake_mon import metrics
    from drake_mon.reports.verify import VERDICTS
    from drake_mon.planning.planner import SOLVER_LABELS

    def values(kind, pattern):
        row = next(r for r in tables[kind] if r[0] == pattern)
        return set(documented_values(row[1]))

    assert values("mission.json", "metrics.horizon.ended_by") == set(horizon.ENDINGS)
    assert values("mission.json", "metrics.intercepts[].outcome") == set(metrics.OUTCOMES)
    assert values("verify.json", "verdict") == set(VERDICTS)
    assert values("plan.json", "solver") == set(SOLVER_LABELS)
    from drake_mon.systems.replanner import FIRED_TRIGGERS
    assert values("mission.json", "replanning.records[].trigger") == set(FIRED_TRIGGERS)


def documented_shape(meaning: str) -> list | None:
    """The dimensions of the shape a cell starts with, ``(K, n, 3)`` → ["K", "n", "3"]."""
    m = re.match(r"\(([^)]*)\)", meaning)
    return None if m is None else [d.strip() for d in m.group(1).split(",") if d.strip()]


def _dimension(text: str, bound: dict) -> set:
    """The sizes a documented dimension allows: ``3``, ``K``, ``N+1``, ``6n``, ``n_l or
    2n_l`` (its symbols from ``bound``)."""
    sizes = set()
    for alt in text.split(" or "):
        m = re.fullmatch(r"(\d*)([A-Za-z_]*)([+-]\d+)?", alt.strip())
        assert m, f"unreadable dimension {text!r}"
        coef, sym, off = m.groups()
        if not sym:
            sizes.add(int(coef))
            continue
        assert sym in bound, f"dimension {sym!r} of {text!r} is bound by no array"
        sizes.add(int(coef or 1) * bound[sym] + int(off or 0))
    return sizes


def shape_problems(rows, arrays: dict) -> list:
    """Where the arrays of one file (name → array) do not have the shapes documented in
    ``rows``: a symbol (K, n, S, …) takes one size throughout the file."""
    shapes = {field: documented_shape(meaning) for field, meaning, _ in rows
              if field in arrays and documented_shape(meaning) is not None}
    bound, wrong = {}, []
    for field, dims in shapes.items():
        for dim, size in zip(dims, np.shape(arrays[field])):
            m = re.fullmatch(r"(\d*)([A-Za-z_]+)([+-]\d+)?", dim)  # K, N+1, 6n
            if m:
                value = (size - int(m.group(3) or 0)) / int(m.group(1) or 1)
                if bound.setdefault(m.group(2), value) != value:
                    wrong.append(f"{field}: {m.group(2)} = {value:g} by {dim} = {size}, "
                                 f"elsewhere {bound[m.group(2)]:g}")
    for field, dims in shapes.items():
        shape = np.shape(arrays[field])
        if len(dims) != len(shape):
            wrong.append(f"{field}: documented ({', '.join(dims)}), written {shape}")
            continue
        wrong += [f"{field}: dimension {dim!r} is {size}" for dim, size in zip(dims, shape)
                  if size not in _dimension(dim, bound)]
    return wrong


def test_documented_shapes_and_units_are_the_files(tables, outputs):
    """Every array of plan.npz and mission.npz has the documented shape (one size per
    symbol in a file) and its row gives a unit ([m], [s], [s/s], …) or says what it counts."""
    wrong = []
    for kind in ("plan.npz", "mission.npz"):
        rows = tables[kind]
        for sample in outputs[kind]:
            wrong += [f"{kind} {w}" for w in
                      shape_problems(rows, {k: v[0] for k, v in sample.items()})]
        for field, meaning, _ in rows:
            if "*" in field:
                continue
            if documented_shape(meaning) is None:
                wrong.append(f"{kind} {field}: no shape documented")
            if not re.search(r"\[[^\]]+\]|int64|JSON|0/1", meaning):
                wrong.append(f"{kind} {field}: no unit documented")
    assert not wrong, wrong


def test_the_monitoring_arrays_hold_what_outputs_md_says(outputs):
    """The columns of `reference` and `warp` as docs/outputs.md documents them: vehicle i's
    p_i in columns 6i, 6i+1 is where it flies once tracking has converged, p_i' in 6i+2,
    6i+3 times γ̇_i its velocity; τ_i = T_0 + (γ_i − γ_0)/column 3 of `warp`."""
    log = {k: v[0] for k, v in outputs["mission.npz"][1].items()}
    t, n = log["t"], log["gamma"].shape[1]
    late = t > 30.0
    ref = log["reference"].reshape(len(t), n, 6)
    pos = log["uav_state"][:, :, :2]
    assert np.max(np.abs(ref[late, :, :2] - pos[late])) < 0.05
    speed = np.hypot(*np.moveaxis(ref[late, :, 2:4], -1, 0)) * log["gamma_dot"][late]
    flown = log["uav_command"][late, :, 0]
    assert np.median(np.abs(speed - flown) / flown) < 0.02
    warp = log["warp"]
    tau = warp[:, None, 1] + (log["gamma"] - warp[:, None, 0]) / warp[:, None, 2]
    assert np.allclose(tau, log["target_time"], atol=1e-6)
    assert not np.allclose(warp[:, 2], 1.0)  # the watch replans at another rate


def test_the_pattern_matcher():
    assert matches("metrics.bound_*.holds", "metrics.bound_5_after_transient.holds")
    assert matches("params.**", "params.network.dropout_probability")
    assert matches("**.*", "network.dropout_probability") and not matches("**.*", "run")
    assert not matches("metrics.bound_*", "metrics.bound_5.holds")
    assert matches("a.[].b", "a.[].b") and not matches("a.[].b", "a.x.b")
    assert matches("metrics.intercepts[].outcome", "metrics.intercepts[].outcome")
    assert matches("scenario.**", "scenario") and matches("scenario.**", "scenario.a.b[].c")
    assert matches("theorem1*.lmi", "theorem1_appendix_b_gains.lmi")
    assert documented_values("values: `a`, `b c` — more `x`") == ["a", "b c"]


# --- the pages and the API reference -------------------------------------------------------

def test_every_command_line_option_is_in_docs_cli():
    """docs/cli.md names every subcommand and every long option of each (a new option is a
    few words in its row of the table)."""
    import argparse

    text = (DOCS / "cli.md").read_text()
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    missing = []
    for name, parser in sub.choices.items():
        if f"drake-mon {name}" not in text:
            missing.append(name)
        for action in parser._actions:
            missing += [f"{name} {o}" for o in action.option_strings
                        if o.startswith("--") and o != "--help" and o not in text]
    assert not missing, f"docs/cli.md does not mention: {missing}"



def test_readme_links_every_docs_page_and_each_links_back():
    readme = (ROOT / "README.md").read_text()
    pages = sorted(p.name for p in DOCS.glob("*.md"))
    assert pages, "no docs/ pages"
    for name in pages:
        assert f"docs/{name}" in readme, f"README does not link docs/{name}"
        assert "../README.md" in (DOCS / name).read_text(), f"docs/{name} has no way back"
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):
        assert (ROOT / link).exists(), f"README links the missing {link}"


def test_api_reference_builds_without_warnings(tmp_path):
    """``make docs``: pdoc over the package, any warning an error (a broken docstring
    reference, a module that does not import)."""
    run = subprocess.run([sys.executable, str(DOCS / "build_api.py"), str(tmp_path)],
                         capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (tmp_path / "drake_mon.html").is_file()
    assert (tmp_path / "drake_mon" / "mission.html").is_file()
    page = (tmp_path / "drake_mon" / "mission.html").read_text()
    # The lazy re-exports are documented as what they are, not as the module's __getattr__.
    for name in ("simulate", "build_mission_diagram", "Mission"):
        assert f'id="{name}"' in page, name
    assert "__getattr__" not in page
    # It lands on the package's "Start here", which links the five calls of a mission.
    index = (tmp_path / "index.html").read_text()
    assert "drake_mon.html" in index
    start = (tmp_path / "drake_mon.html").read_text()
    assert 'id="start-here"' in start
    for link in ("scenario.html#load_scenario", "planning.html#plan",
                 "mission.html#build_mission_diagram", "mission.html#simulate",
                 "metrics.html#evaluate_mission", "viz/figures.html#save_all"):
        assert f'href="drake_mon/{link}"' in start, link
    # No embedded source: the reference stays a few megabytes (it was 17 MB).
    size = sum(p.stat().st_size for p in tmp_path.rglob("*") if p.is_file())
    assert size < 10e6, size
    metrics_page = (tmp_path / "drake_mon" / "metrics.html").read_text()
    assert 'class="view-source-toggle-state"' not in metrics_page  # pdoc's source toggle
