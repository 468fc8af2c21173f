"""The output of the planner: each vehicle's nominal trajectory p_i(t) on [0, t_f] (Problem 1).

A :class:`Plan` stores piecewise Bézier control points, exactly the arrays of ``plan.npz``,
and hands each trajectory to Drake as a ``CompositeTrajectory`` of ``BezierCurve``s in clock
time. Flat outputs (Dubins car): v = ‖ṗ‖, ψ = atan2(ẏ, ẋ), ω = (ẋÿ − ẏẍ)/v².
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.trajectories import BezierCurve, CompositeTrajectory

from drake_mon import bernstein
from drake_mon.planning import regions


@dataclasses.dataclass
class PlanReport:
    """The after-solve check of a plan by dense sampling.

    ``margins[group]`` is the smallest slack of that constraint group over all samples and
    vehicles (≥ −tolerance means satisfied), in the group's own unit: "speed_min",
    "speed_max" [m/s], "turn_rate" [rad/s], "separation" [m], "intercept_position" [m],
    "intercept_heading" [rad], "initial_position", "final_position" [m], "initial_heading",
    "final_heading" [rad], "continuity" [m, m/s, m/s² mismatch at the segment joints].
    """

    margins: dict = dataclasses.field(default_factory=dict)
    samples_per_vehicle: int = 0
    tolerance: float = 1e-6
    min_separation: float = float("inf")
    """Smallest sampled pairwise distance [m]."""
    worst: dict = dataclasses.field(default_factory=dict)
    """Group -> the vehicle or pair ("uav1-uav3") where its smallest slack occurs."""
    timings: dict = dataclasses.field(default_factory=dict)
    """Wall time of each planning stage [s]: "guess", "build", "solve", "check", "total"."""
    iterations: int = -1
    """Solver iterations, summed over the cluster solves (0 when the solver does not report
    them)."""
    clusters: list = dataclasses.field(default_factory=list)
    """One record per cluster solve, in order: {"vehicles": [names], "pair_segments",
    "iterations", "status", "seconds"} (see ``drake_mon.planning.clusters``)."""

    @property
    def feasible(self) -> bool:
        return all(m >= -self.tolerance for m in self.margins.values())

    def violated(self) -> list:
        return [g for g, m in self.margins.items() if m < -self.tolerance]

    def to_dict(self) -> dict:
        return {"margins": {k: float(v) for k, v in self.margins.items()},
                "samples_per_vehicle": int(self.samples_per_vehicle),
                "tolerance": float(self.tolerance),
                "min_separation": float(self.min_separation),
                "worst": {k: str(v) for k, v in self.worst.items()},
                "timings": {k: float(v) for k, v in self.timings.items()},
                "iterations": int(self.iterations),
                "clusters": list(self.clusters),
                "feasible": bool(self.feasible)}

    @staticmethod
    def from_dict(d: dict) -> "PlanReport":
        return PlanReport(margins=dict(d.get("margins", {})),
                          samples_per_vehicle=int(d.get("samples_per_vehicle", 0)),
                          tolerance=float(d.get("tolerance", 1e-6)),
                          min_separation=float(d.get("min_separation", float("inf"))),
                          worst=dict(d.get("worst", {})),
                          timings={k: float(v) for k, v in d.get("timings", {}).items()},
                          iterations=int(d.get("iterations", -1)),
                          clusters=list(d.get("clusters", [])))


@dataclasses.dataclass
class Plan:
    """Nominal trajectories of the fleet; the fields are the arrays of ``plan.npz``.

    ``v_min``, ``v_max``, ``omega_max`` are the limits the plan was constrained to (the
    vehicle limits shrunk by the pace margin when the scenario asks for it).
    """

    control_points: np.ndarray  # (n, S, N+1, 2) [m]
    segment_breaks: np.ndarray  # (S+1,) [s], 0 … t_f
    t_f: float
    intercept_times: np.ndarray  # (n,) [s]
    intercept_headings: np.ndarray  # (n,) [rad]
    target_at_intercepts: np.ndarray  # (n, 2) [m]
    v_min: float
    v_max: float
    omega_max: float
    d_safe: float
    epsilon: float
    solve_seconds: float = 0.0
    solver: str = ""
    solver_status: str = ""
    report: PlanReport = dataclasses.field(default_factory=PlanReport)

    ARRAYS = ("control_points", "segment_breaks", "t_f", "intercept_times",
              "intercept_headings", "target_at_intercepts", "v_min", "v_max", "omega_max",
              "d_safe", "epsilon", "solve_seconds")

    @property
    def n(self) -> int:
        return self.control_points.shape[0]

    @property
    def segments(self) -> int:
        return self.control_points.shape[1]

    @property
    def degree(self) -> int:
        return self.control_points.shape[2] - 1

    # ----- Drake trajectories -----
    def trajectory(self, i: int) -> CompositeTrajectory:
        """p_i(t) in clock time as a CompositeTrajectory of BezierCurves (2 × 1 values)."""
        curves = [BezierCurve(self.segment_breaks[k], self.segment_breaks[k + 1],
                              self.control_points[i, k].T)
                  for k in range(self.segments)]
        return CompositeTrajectory(curves)

    # ----- vectorized evaluation -----
    def _locate(self, t):
        t = np.clip(np.asarray(t, float), self.segment_breaks[0], self.segment_breaks[-1])
        k = np.clip(np.searchsorted(self.segment_breaks, t, side="right") - 1,
                    0, self.segments - 1)
        h = self.segment_breaks[k + 1] - self.segment_breaks[k]
        tau = (t - self.segment_breaks[k]) / h
        return k, tau, h

    def evaluate(self, t, derivative: int = 0, vehicles=None):
        """d^r p_i/dt^r at times t for each vehicle: array (n_sel, len(t), 2).

        Times outside [0, t_f] are clamped (the plan holds its end values).
        """
        vehicles = range(self.n) if vehicles is None else vehicles
        t = np.atleast_1d(np.asarray(t, float))
        k, tau, h = self._locate(t)
        N = self.degree
        out = np.empty((len(vehicles), len(t), 2))
        for seg in np.unique(k):
            mask = k == seg
            c = self.control_points[list(vehicles), seg]  # (m, N+1, 2)
            c = np.moveaxis(c, 1, 0)  # (N+1, m, 2)
            scale = 1.0
            deg = N
            for _ in range(derivative):
                if deg == 0:
                    c = np.zeros((1,) + c.shape[1:])
                    break
                c = np.einsum("ij,j...->i...", bernstein.derivative_matrix(deg), c)
                deg -= 1
                scale /= h[mask][0]
            vals = bernstein.evaluate(c, tau[mask]) * scale  # (len, m, 2)
            out[:, mask] = np.moveaxis(vals, 1, 0)
        return out

    def flat_outputs(self, t):
        """Speed v [m/s], heading ψ [rad] and turn rate ω [rad/s], each (n, len(t))."""
        d1 = self.evaluate(t, 1)
        d2 = self.evaluate(t, 2)
        v = np.linalg.norm(d1, axis=-1)
        psi = np.arctan2(d1[..., 1], d1[..., 0])
        omega = (d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.maximum(v, 1e-12) ** 2
        return v, psi, omega

    def virtual_target(self, i: int, gamma, ops=None):
        """p_i(γ), p_i'(γ), p_i''(γ) of vehicle i at virtual time γ [s], over a backend.

        The virtual target of Problem 2. Inside [0, t_f] it is the plan; outside, the plan is
        continued along its end tangent at its end velocity (p'' = 0), so a mission that runs
        ahead of or behind the plan still has a target to track. Each segment is evaluated in
        the power basis of its local time τ by Horner's rule, the region chosen by the tree of
        :func:`drake_mon.planning.regions.region_tree` on the breaks in γ. Returns three pairs
        (x, y).
        ``ops`` is ``drake_mon.path.NUMPY`` (arrays) or ``drake_mon.path.SYMBOLIC``.
        """
        if ops is None:
            from drake_mon.path import NUMPY as ops
        breaks = self.segment_breaks

        def piece(k):
            h = breaks[k + 1] - breaks[k]
            tau = (gamma - breaks[k]) / h
            return [[regions.horner(c, tau) for c in regions.segment_power(self, i, k, d)]
                    for d in range(2)]

        def extension(at_end):
            t_edge, p, v = regions.edge_motion(self, at_end, vehicles=[i])
            p, v = p[0], v[0]
            return [(p[d] + v[d] * (gamma - t_edge), v[d] + 0.0 * gamma, 0.0 * gamma)
                    for d in range(2)]

        # bounds: region r + 1 (segment r, then after t_f) starts at break r, in γ.
        result = regions.region_tree(
            [extension(False)] + [piece(k) for k in range(self.segments)] + [extension(True)],
            list(breaks), gamma, ops.where)
        (x, dx, ddx), (y, dy, ddy) = result
        return (x, y), (dx, dy), (ddx, ddy)

    def arrays(self) -> dict:
        """The arrays of plan.npz."""
        return {name: np.asarray(getattr(self, name), float) for name in self.ARRAYS}

    @staticmethod
    def from_arrays(arrays, solver="", solver_status="", report=None) -> "Plan":
        a = {k: np.asarray(arrays[k]) for k in Plan.ARRAYS}
        scalars = {k: float(a[k]) for k in ("t_f", "v_min", "v_max", "omega_max", "d_safe",
                                             "epsilon", "solve_seconds")}
        return Plan(control_points=a["control_points"].astype(float),
                    segment_breaks=a["segment_breaks"].astype(float),
                    intercept_times=a["intercept_times"].astype(float),
                    intercept_headings=a["intercept_headings"].astype(float),
                    target_at_intercepts=a["target_at_intercepts"].astype(float),
                    solver=solver, solver_status=solver_status,
                    report=report or PlanReport(), **scalars)
