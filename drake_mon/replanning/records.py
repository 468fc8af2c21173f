"""A monitoring run's replan records in numbers and as mission.json's "replanning" section
(written by :mod:`drake_mon.mission.files`, read by the verdict and the benchmarks)."""

from __future__ import annotations

import numpy as np


JSON_FIELDS = ("time", "trigger", "outcome", "message", "skipped", "relaxed", "refined",
               "reassigned", "lost", "fallback",
               "switch_time", "latency",
               "late", "late_cpu",
               "solve_seconds", "solve_cpu_seconds", "window", "target_window", "rate",
               "segments", "intercepts", "plan", "timings")
"""The fields of a replan in mission.json (in this order)."""


def replans_json(records) -> dict:
    """mission.json's "replanning": the summary and every replan (time [s] of the trigger,
    trigger, outcome "switched" / "failed" (with the planner's message) / "planned" (the
    run ended before the switch), switch time and latency [s], ``late`` (the solve took
    longer than the latency it was granted: the switch came before the plan could have
    existed), solve seconds (wall and CPU), window [γ_a, γ_a + H] in the fleet's virtual time and in the target's, the target
    rate planned for, segments and the intercepts planned)."""
    out = []
    for r in records:
        out.append({k: r.get(k) for k in JSON_FIELDS})
    return {**summary(records), "records": out}


def summary(records) -> dict:
    """The replans of a run in numbers (for mission.json and the benchmark)."""
    solved = [r for r in records if r["outcome"] == "switched"]
    seconds = [r["solve_seconds"] for r in solved if r.get("solve_seconds") is not None]
    triggers = {}
    for r in records:
        triggers[r["trigger"]] = triggers.get(r["trigger"], 0) + 1
    return {"replans": len(records), "switched": len(solved),
            "relaxed": sum(bool(r.get("relaxed")) for r in solved),
            "reassigned": sum(m["from"] != m["to"] for r in solved
                              for m in r.get("reassigned") or ()),
            "fallback": sum(bool(r.get("fallback")) for r in solved),
            "failed": sum(r["outcome"] == "failed" for r in records),
            "late": sum(bool(r.get("late")) for r in records),
            "late_cpu": sum(bool(r.get("late_cpu")) for r in records),
            "triggers": triggers,
            "solve_seconds_median": float(np.median(seconds)) if seconds else None,
            "solve_seconds_max": float(np.max(seconds)) if seconds else None,
            "solve_seconds_total": float(sum(r["solve_seconds"] for r in records
                                             if r.get("solve_seconds") is not None))}
