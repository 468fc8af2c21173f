"""Mutation testing of the laws, the planner and the monitor with mutmut (``make mutation``).

For each group below — source files to mutate, and the fast tests that exercise them — this
copies the package, the tests and the scenario files into ``out/mutation/<group>/`` with a
``[tool.mutmut]`` section naming the group's files and tests, and runs ``mutmut run`` there.
mutmut records, in one traced run of the group's tests, which tests call each function, and
runs only those tests for each mutant of that function (forked from a warm process, with a CPU
time limit of 15× the tests' own time): module → tests here, function → tests inside mutmut.
The checkout itself is never touched.

It writes ``out/mutation/results.json`` (every mutant's status, per group) and prints a table:
killed / survived / no tests / timeout, the score killed ÷ (total − skipped), and the wall and
CPU time of each group. The survivors are listed for ``benchmarks/MUTATION.md``.

    python benchmarks/mutation.py                      # every group
    python benchmarks/mutation.py planning_rows check  # some groups
    python benchmarks/mutation.py --list               # the groups and their tests
    python benchmarks/mutation.py --only NAMES_FILE    # re-run only the mutants named there
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(os.environ.get("MUTATION_OUT", ROOT / "out" / "mutation")).resolve()
"""The scratch folders and results (``MUTATION_OUT`` to run two sets of groups side by side)."""

GROUPS = {
    # The program rows of Problem 1: the quadratic forms, the row program, the linear rows and
    # the problem's numbers.
    "planning_rows": {
        "mutate": ["drake_mon/planning/forms.py", "drake_mon/planning/nlp.py",
                   "drake_mon/planning/linear.py", "drake_mon/planning/problem.py"],
        "tests": ["tests/test_plan_rows.py", "tests/test_planner.py",
                  "tests/test_planner_solvers.py::test_nullspace_basis_is_sparse_and_exact",
                  "tests/test_plan_binding.py"],
    },
    # The after-solve check.
    "check": {
        "mutate": ["drake_mon/planning/check.py"],
        "tests": ["tests/test_plan_check.py", "tests/test_planner.py",
                  "tests/test_plan_binding.py"],
    },
    # The paper's blocks (Drake systems).
    "systems": {
        "mutate": ["drake_mon/systems/*.py"],
        "tests": ["tests/test_systems.py", "tests/test_delivery.py",
                  "tests/test_initial_states.py", "tests/test_pace_and_sensor.py",
                  "tests/test_saturation.py"],
    },
    # The monitor's metrics.
    "metrics": {
        "mutate": ["drake_mon/metrics/signals.py", "drake_mon/metrics/requirements.py",
                   "drake_mon/metrics/theorem1.py", "drake_mon/metrics/verdict.py"],
        "tests": ["tests/test_metrics.py", "tests/test_metrics_by_hand.py",
                  "tests/test_saturation.py"],
    },
    # Theorem 1's constants and conditions.
    "theorem1": {
        "mutate": ["drake_mon/analysis/theorem1.py"],
        "tests": ["tests/test_analysis.py::test_theorem1_constants_at_the_certifying_delta",
                  "tests/test_analysis.py::"
                  "test_lmi32_with_the_proofs_gains_holds_for_large_b_only_when_c3_beta_are_searched",
                  "tests/test_analysis.py::test_gamma_bar_as_printed_exceeds_true_rate",
                  "tests/test_metrics.py", "tests/test_theorem1.py"],
    },
}

COPY = ["drake_mon", "tests", "diagrams"]

DISABLED = ["string.lower", "string.upper", "string.method.swap"]
"""Mutation types left out: the case of a message or label and str method swaps
(lower/upper) — text, not laws. Kept: ``string.wrap`` ("XX…XX"), which breaks port names,
group names and dictionary keys as well as messages."""


def _toml_list(items):
    return "[" + ", ".join(json.dumps(str(i)) for i in items) + "]"


def _existing_tests(tests, root=ROOT):
    return [t for t in tests if (root / t.split("::")[0]).is_file()]


def prepare(name: str, group: dict, tests_from: str | None = None) -> Path:
    """The group's scratch folder: a copy of the package, tests and scenarios, and a
    pyproject.toml whose [tool.mutmut] names the group's files and tests. ``tests_from``: a
    git revision whose tests/ to use instead of the checkout's (the score before new tests)."""
    work = OUT / name
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    for item in COPY:
        if item == "tests" and tests_from:
            archive = subprocess.run(["git", "archive", tests_from, "tests"], cwd=ROOT,
                                     check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(work)], input=archive, check=True)
            continue
        shutil.copytree(ROOT / item, work / item,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    text = (ROOT / "pyproject.toml").read_text()
    text += ("\n[tool.mutmut]\n"
             f"source_paths = [\"drake_mon\"]\n"
             f"only_mutate = {_toml_list(group['mutate'])}\n"
             f"also_copy = [\"diagrams\"]\n"
             f"pytest_add_cli_args = [\"-p\", \"no:cacheprovider\", \"-q\"]\n"
             f"pytest_add_cli_args_test_selection = "
             f"{_toml_list(_existing_tests(group['tests'], work))}\n"
             f"disable_mutation_types = {_toml_list(group.get('disabled', DISABLED))}\n"
             "timeout_multiplier = 15.0\n"
             "timeout_constant = 5.0\n")
    (work / "pyproject.toml").write_text(text)
    return work


def read_statuses(work: Path) -> dict:
    """{mutant name: status} from mutmut's .meta files."""
    from mutmut.stats import status_by_exit_code

    out = {}
    for meta in sorted((work / "mutants").rglob("*.py.meta")):
        data = json.loads(meta.read_text())
        for key, code in data.get("exit_code_by_key", {}).items():
            out[key] = status_by_exit_code[code]
    return out


def run_group(name: str, group: dict, only=None, children: int = 1, tests_from=None) -> dict:
    work = prepare(name, group, tests_from)
    env = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    env.pop("DRAKE_MON_CI", None)
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(children)]
    if only:
        command += sorted(only)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    log = OUT / f"{name}.log"
    with open(log, "w") as f:
        done = subprocess.run(command, cwd=work, env=env, stdout=f, stderr=subprocess.STDOUT)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    statuses = read_statuses(work)
    if only:
        statuses = {k: v for k, v in statuses.items() if k in only}
    counts = {}
    for s in statuses.values():
        counts[s] = counts.get(s, 0) + 1
    return {"group": name, "mutate": group["mutate"],
            "tests": _existing_tests(group["tests"], work), "tests_from": tests_from,
            "returncode": done.returncode, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
            "counts": counts, "statuses": statuses, "log": str(log)}


def score(counts: dict) -> float:
    tested = sum(counts.values()) - counts.get("skipped", 0)
    killed = counts.get("killed", 0) + counts.get("timeout", 0)
    return 100.0 * killed / tested if tested else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("groups", nargs="*", help=f"groups to run (default: all of {list(GROUPS)})")
    ap.add_argument("--list", action="store_true", help="print the groups and exit")
    ap.add_argument("--only", type=Path, help="a file of mutant names: run only those")
    ap.add_argument("--children", type=int, default=1, help="mutmut worker processes")
    ap.add_argument("--results", type=Path, default=None,
                    help="results file (default: OUT/results.json)")
    ap.add_argument("--all-types", action="store_true",
                    help="mutate strings' case too (no mutation type left out)")
    ap.add_argument("--tests-from", metavar="REV",
                    help="use the tests/ of this git revision (e.g. the score before new tests)")
    args = ap.parse_args(argv)
    if args.list:
        for name, g in GROUPS.items():
            print(f"{name}: {' '.join(g['mutate'])}\n    tests: {' '.join(g['tests'])}")
        return 0
    names = args.groups or list(GROUPS)
    unknown = [n for n in names if n not in GROUPS]
    if unknown:
        print(f"error: unknown group(s) {unknown}; known: {list(GROUPS)}", file=sys.stderr)
        return 2
    only = set(args.only.read_text().split()) if args.only else None
    if args.all_types:
        for g in GROUPS.values():
            g["disabled"] = []
    args.results = args.results or OUT / "results.json"
    OUT.mkdir(parents=True, exist_ok=True)
    results = json.loads(args.results.read_text()) if args.results.is_file() else {}
    for name in names:
        group_only = None
        if only is not None:
            group_only = {m for m in only if _belongs(m, GROUPS[name])}
            if not group_only:
                continue
        r = run_group(name, GROUPS[name], group_only, args.children, args.tests_from)
        results[name] = r
        args.results.write_text(json.dumps(results, indent=1, sort_keys=True))
        print(f"{name:14s} {_fmt(r['counts'])}  score {score(r['counts']):5.1f} %  "
              f"wall {r['wall_s']:.0f} s  cpu {r['cpu_s']:.0f} s", flush=True)
    total = {}
    for r in results.values():
        for k, v in r["counts"].items():
            total[k] = total.get(k, 0) + v
    print(f"{'all':14s} {_fmt(total)}  score {score(total):5.1f} %")
    for name in names:
        survivors = [k for k, s in results.get(name, {}).get("statuses", {}).items()
                     if s not in ("killed", "timeout")]
        if survivors:
            print(f"\n{name}: {len(survivors)} not killed")
            for k in survivors:
                print(f"  {k}: {results[name]['statuses'][k]}")
    return 0


def _module_of(path: str) -> str:
    return path.replace("/", ".").removesuffix(".py")


def _belongs(mutant: str, group: dict) -> bool:
    import fnmatch
    module = mutant.split(".x_")[0].split(".xǁ")[0]
    return any(fnmatch.fnmatch(module, _module_of(p)) for p in group["mutate"])


def _fmt(counts: dict) -> str:
    order = ["killed", "timeout", "survived", "no tests", "suspicious", "segfault", "skipped"]
    return " ".join(f"{k.replace(' ', '_')}={counts[k]}" for k in order if counts.get(k)) + \
        "".join(f" {k}={v}" for k, v in counts.items() if k not in order)


if __name__ == "__main__":
    sys.exit(main())
