"""Issue 24: how long a campaign's grid settings take to check, per setting, in place by the
rules that read the changed fields (:class:`drake_mon.scenario.validation.ChangeValidator`, what
``validate_campaign`` does) against the former way (a deep copy of the base scenario per
setting, validated whole), in the same process, alternating, medians of ``--repeats``.

    .venv/bin/python benchmarks/bench_campaign_check.py [--points 2000] [--repeats 5]
"""

import argparse
import copy
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drake_mon.campaign.fields import expand_field, field_tokens, get_field, set_field  # noqa: E402
from drake_mon.scenario import load_scenario, scenario_to_dict  # noqa: E402
from drake_mon.scenario.validation import ChangeValidator, validate  # noqa: E402

FIELDS = {"network.dropout_probability": (0.0, 0.9), "coordination.a": (0.1, 10.0),
          "t_final": (20.0, 4.0e4), "vehicles[*].initial_gamma": (0.0, 10.0)}


def whole(base, paths, values):
    t = time.perf_counter()
    for v in values:
        s = copy.deepcopy(base)
        for p in paths:
            set_field(s, p, v)
        validate(s)
    return (time.perf_counter() - t) / len(values)


def in_place(base, paths, values):
    work = copy.deepcopy(base)
    checker = ChangeValidator(work)
    t = time.perf_counter()
    for v in values:
        old = [get_field(work, p) for p in paths]

        def apply(v=v):
            for p in paths:
                set_field(work, p, v)
        try:
            checker.check(paths, apply)
        finally:
            for p, o in zip(paths, old):
                set_field(work, p, o, exact=True)
    return (time.perf_counter() - t) / len(values)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    base = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    data = scenario_to_dict(base)
    print(f"load average {os.getloadavg()[0]:.2f}; {args.points} settings, medians of "
          f"{args.repeats}")
    for field, (lo, hi) in FIELDS.items():
        paths = [field_tokens(p) for p in expand_field(data, field, field)]
        values = list(np.linspace(lo, hi, args.points))
        a, b = [], []
        for _ in range(args.repeats):
            a.append(whole(base, paths, values))
            b.append(in_place(base, paths, values))
        ma, mb = statistics.median(a), statistics.median(b)
        print(f"{field:32s} whole {ma * 1e6:8.1f} µs  in place {mb * 1e6:7.1f} µs  "
              f"ratio {ma / mb:5.1f}×  (10⁵ settings: {mb * 1e5:.1f} s)")


if __name__ == "__main__":
    main()
