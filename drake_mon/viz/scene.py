"""What the pictures of a run read: :class:`MissionFiles` — the log ``DIR/mission.npz`` and,
when they are there, ``DIR/mission.json`` (the vehicle names, the target's known path) and
``DIR/plan.npz`` or the plan mission.json names (the nominal positions) — with the helpers the
GIF (:mod:`drake_mon.viz.animate`) and the 3-D replay (:mod:`drake_mon.viz.replay`) share: the log
sample of a time, the scene's bounds, the drawn footprint.

Sensor footprint: the paper gives no sensor model. The footprint is drawn as a disc of radius
``FOOTPRINT_RADIUS`` = 3 m under each UAV (see :mod:`drake_mon.viz.animate`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from drake_mon.util.errors import DrakeMonError, FileFormatError
from drake_mon.mission.log import MissionLog

FOOTPRINT_RADIUS = 3.0
"""Radius of the drawn sensor footprint [m] (chosen; see the module docstring)."""


@dataclasses.dataclass
class MissionFiles:
    """What the animation reads: the log, and what the sidecars beside it give.

    ``scenario`` and ``plan`` are None when ``mission.json`` / ``plan.npz`` are missing or
    unreadable; ``notes`` says what was left out and why.
    """

    log: MissionLog
    scenario: object = None
    plan: object = None
    names: list = dataclasses.field(default_factory=list)
    directory: Path | None = None
    notes: list = dataclasses.field(default_factory=list)
    replans: list | None = None
    """The replans of a monitoring run (mission.json's "replanning" records), or None."""

    @property
    def monitoring(self) -> bool:
        """A monitoring run: repeated intercepts, plans that switch (drake_mon.replanning)."""
        return (self.scenario is not None and self.scenario.monitoring is not None
                and self.log.target_time is not None)

    @property
    def n(self) -> int:
        return self.log.n

    def name(self, i: int) -> str:
        return self.names[i] if i < len(self.names) else f"uav{i + 1}"

    def is_leader(self, i: int) -> bool:
        return int(i) in {int(x) for x in np.atleast_1d(self.log.leaders)}

    def path_points(self, samples: int = 600):
        """(P, 2) points of the target's known path, or None without a scenario."""
        if self.scenario is None:
            return None
        from drake_mon.path import TargetModel
        model = TargetModel(self.scenario.target)
        reached = float(model.path.project(self.log.target_position[-1]))
        s_end = max(reached, float(model.nominal_abscissa(self.log.t[-1]))) + 10.0
        return np.asarray(model.path.position(np.linspace(0.0, s_end, samples)))

    def nominal_positions(self, t):
        """(n, len(t), 2) p_i(t) of the plan at clock times t, or None without a plan."""
        if self.monitoring and self.log.reference is not None:
            # the reference of the plan in force at each frame
            k = sample_indices(self.log, np.atleast_1d(t))
            ref = self.log.reference.reshape(len(self.log.t), self.n, 6)[k, :, :2]
            return np.transpose(ref, (1, 0, 2))
        if self.plan is None:
            return None
        return self.plan.evaluate(np.atleast_1d(t), 0)

    def adjacency_at(self, t):
        """(len(t), n, n) the adjacency of the working links in force at each time t."""
        t = np.atleast_1d(t)
        from drake_mon.mission.log import adjacency_of_links
        idx = np.searchsorted(self.log.graph_times, t, side="right") - 1
        idx = np.clip(idx, 0, len(self.log.graph_times) - 1)
        return adjacency_of_links(self.log.graph_links[idx], self.log.graph_pairs, self.n)

    def intercepts(self):
        """The intercept records of :func:`drake_mon.metrics.intercepts` (outcome, instant,
        miss distance), or None without the plan or the scenario."""
        if self.monitoring:
            from drake_mon.metrics.monitoring import intercepts as monitored
            return monitored(self.log, self.scenario)
        if self.plan is None or self.scenario is None:
            return None
        from drake_mon.metrics import intercepts
        return intercepts(self.log, self.plan, self.scenario)



def load_mission(log_path) -> MissionFiles:
    """Reads ``DIR/mission.npz`` (or ``DIR``) and, when present, mission.json and plan.npz."""
    path = Path(log_path)
    if path.is_dir():
        path = path / "mission.npz"
    log = MissionLog.load(path)
    data = MissionFiles(log=log, directory=path.parent)
    sidecar = path.parent / "mission.json"
    meta = {}
    if sidecar.is_file():
        from drake_mon.mission.files import read_mission_record
        from drake_mon.scenario import scenario_from_dict
        meta = read_mission_record(path.parent)  # a malformed record is an error
        if "scenario" in meta:
            try:  # a scenario of another version is a note: the log alone still animates
                data.scenario = scenario_from_dict(meta["scenario"])
            except DrakeMonError as e:
                data.notes.append(f"{sidecar}: scenario not read ({e}); no names or path")
        if data.scenario is not None and data.scenario.n != log.n:
            raise FileFormatError(f"{sidecar}: scenario", f"has {data.scenario.n} vehicles, "
                                  f"the log {path.name} has {log.n}")
        if data.scenario is not None:
            data.names = list(data.scenario.names)
        if isinstance(meta.get("replanning"), dict):
            data.replans = list(meta["replanning"].get("records", []))
    else:
        data.notes.append(f"no {sidecar.name} beside the log: no vehicle names or path")
    plan_path = path.parent / "plan.npz"
    named = meta.get("plan") if isinstance(meta, dict) else None
    if not plan_path.is_file() and isinstance(named, str) and named:
        # `drake-mon run --plan P` names the plan it flew in mission.json.
        for candidate in (path.parent / named, Path(named)):
            if candidate.is_file():
                plan_path = candidate
                break
    if plan_path.is_file():
        try:
            from drake_mon.planning import load_plan
            data.plan = load_plan(plan_path)
        except (DrakeMonError, KeyError, TypeError, ValueError) as e:
            data.notes.append(f"{plan_path}: plan not read ({e}); no nominal positions")
    else:
        data.notes.append(f"no {plan_path.name} beside the log: nominal positions not drawn")
    if data.plan is not None and data.plan.n != log.n:
        data.notes.append(f"{plan_path}: the plan has {data.plan.n} vehicles, the log "
                          f"{log.n}; nominal positions not drawn")
        data.plan = None
    if len(data.names) != log.n:
        data.names = [f"uav{i + 1}" for i in range(log.n)]
    return data


def as_mission(mission, scenario=None, plan=None) -> MissionFiles:
    """A :class:`MissionFiles` from a path, a MissionFiles, or a MissionLog (+ scenario, plan)."""
    if isinstance(mission, MissionFiles):
        return mission
    if isinstance(mission, MissionLog):
        names = list(scenario.names) if scenario is not None else []
        if len(names) != mission.n:
            names = [f"uav{i + 1}" for i in range(mission.n)]
        return MissionFiles(log=mission, scenario=scenario, plan=plan, names=names,
                            replans=mission.replans)
    return load_mission(mission)


def sample_indices(log: MissionLog, times) -> np.ndarray:
    """Index of the log sample nearest to each time."""
    idx = np.searchsorted(log.t, times)
    idx = np.clip(idx, 1, len(log.t) - 1)
    left = log.t[idx - 1]
    right = log.t[idx]
    return np.where(np.abs(times - left) <= np.abs(right - times), idx - 1, idx)


def scene_bounds(data: MissionFiles, margin: float = 0.06):
    """(xmin, xmax, ymin, ymax) [m] holding the flown paths, the target, and the path and the
    plan over the logged time."""
    pts = [data.log.uav_state[:, :, :2].reshape(-1, 2), data.log.target_position]
    path = data.path_points(200)
    if path is not None:
        pts.append(path)
    if data.plan is not None:  # the part of the plan that the log covers
        t_end = min(float(data.log.t[-1]), data.plan.t_f)
        pts.append(data.plan.evaluate(np.linspace(0, t_end, 200)).reshape(-1, 2))
    p = np.concatenate(pts)
    p = p[np.all(np.isfinite(p), axis=1)]
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = margin * max(hi - lo) + FOOTPRINT_RADIUS
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad
