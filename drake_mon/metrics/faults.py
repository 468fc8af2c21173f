"""A run with faults judged (:mod:`drake_mon.scenario.faults`): what is lost is not a miss.

* an instant whose vehicle was lost before it (its owner in the rotation flown, lost before
  the instant came: the Replanner had not given it away yet, or nobody could take it) has the
  outcome "lost" — it is not judged on the lost vehicle's trajectory, which nobody watches
  — and is out of the monitoring requirement (:func:`mark_lost`);
* a lost vehicle is out of the separation check and of the coordination error from the
  time it is lost (:func:`present`);
* the ``faults`` section: per fault, when it happened and when the Replanner learned of it,
  the network of the vehicles left judged by (9) and the certificates
  (:func:`drake_mon.analysis.faults.fault_analysis`), and, when every sensor was lost,
  from when the target was unobserved; its phrases end the verdict.
"""

from __future__ import annotations

import math

import numpy as np


def lost_times(scenario) -> dict:
    """Vehicle index -> the clock time it is lost [s] (``lost`` faults only)."""
    from drake_mon.scenario.faults import lost_at
    return lost_at(scenario)


def present(log, scenario) -> np.ndarray:
    """(K, n) bool: whether each vehicle is still in the mission at each log sample (not lost
    at or before it)."""
    out = np.ones((len(log.t), log.n), bool)
    for i, at in lost_times(scenario).items():
        out[log.t >= at, i] = False
    return out


def mark_lost(records, scenario) -> list:
    """The intercept records with the outcome "lost" for each instant flown by (assigned
    to) a vehicle lost before it was reached (or never reached); the others as they are."""
    lost = {scenario.names[i]: at for i, at in lost_times(scenario).items()}
    for r in records:
        at = lost.get(r.get("assigned", r["vehicle"]))
        if at is None or (r["time"] is not None and r["time"] < at):
            continue
        r.update(outcome="lost", lost_at=at, miss_distance=None, heading_error=None,
                 time=None, closest_approach=None)
    return records


def unobserved(scenario) -> list:
    """[(from, until, by)] [s]: when no sensor measured the target — the sensor of every
    vehicle holding a leader's role lost, or that vehicle lost — from ``from`` on, until a
    follower with a sensor took over (``until``, ``by`` its name: one span per hand-over of
    :func:`drake_mon.scenario.faults.handover_plan`) or for good (None, None) after the
    last; [] when some sensor always did."""
    from drake_mon.scenario.faults import blind, handover_plan
    plan = handover_plan(scenario)
    out = [(h["blind_since"], h["at"], scenario.names[h["to"]]) for h in plan]
    holders = list(scenario.leaders)
    for h in plan:
        holders[h["channel"]] = h["to"]
    since = plan[-1]["at"] if plan else -math.inf
    spans = [blind(scenario, i) for i in holders]
    for t in sorted({a for s in spans for a, _ in s}):
        if t >= since - 1e-9 and all(any(a <= t + 1e-9 < b for a, b in s) for s in spans):
            end = max(min(b for a, b in s if a <= t + 1e-9 < b) for s in spans)
            return out + [(float(t), None if math.isinf(end) else float(end), None)]
    return out


def fault_section(log, scenario) -> list | None:
    """The ``faults`` section of the metrics (module docstring); None without faults."""
    if not scenario.faults:
        return None
    from drake_mon.analysis.faults import fault_analysis
    entries = fault_analysis(scenario)
    learned = {f["fault"]: f for f in (getattr(log, "faults", None) or [])
               if f["fault"] is not None}
    order = sorted(range(len(scenario.faults)), key=lambda j: scenario.faults[j].at)
    for entry, j in zip(entries, order):
        f = learned.get(j, {})
        entry["learned"] = f.get("learned")
        entry.pop("messages", None)
        for k, v in list(entry.items()):
            if isinstance(v, float) and not math.isfinite(v):
                entry[k] = None
    for start, end, by in unobserved(scenario):
        if by is not None and end - start < 1e-9:
            phrase = (f"every leader's sensor was lost at {start:g} s and {by} (sensor: true) "
                      "took the leader's role at once")
        elif by is not None:
            phrase = (f"the target was unobserved from {start:g} s until {end:g} s, when {by} "
                      "(sensor: true) took the leader's role")
        else:
            span = f"until {end:g} s" if end is not None else "to the end"
            phrase = (f"the target was unobserved from {start:g} s {span} (no sensor left: "
                      "the fleet flew on the estimators' prediction)")
        entries.append({"kind": "unobserved", "at": start, "until": end, "handover_to": by,
                        "phrase": phrase})
    return entries


def fault_phrase(section) -> str | None:
    """The phrases of the ``faults`` section, for the verdict."""
    if not section:
        return None
    return "; ".join(e["phrase"] for e in section)
