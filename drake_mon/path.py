"""The target's known path, its nominal and true speed profiles, and η_t.

The path is a chain of constant-curvature pieces (lines and circular arcs) joined with
continuous heading, so arc length is exact: ``position(s)`` is the point at arc length ``s``
[m]. Beyond its ends the path continues straight along the end tangents, so a target that runs
faster than planned never leaves it.

The planner knows only the *nominal* profile, constant speed ``v_nom``: s_nom(t) = v_nom t. The
virtual time of the target (Section III) is γ_t = η_t(ℓ'_t), with ℓ'_t = s/L the normalized
curvilinear abscissa and η_t(ℓ') = L ℓ'/v_nom the inverse of the normalized nominal profile,
strictly increasing. The *true* profile (unknown to the UAVs) follows the scenario's speed
changes: smoothstep (C¹) ramps between constant speeds, so the true speed is C¹ and the target's
acceleration bounded.

Every function of ``s`` or ``t`` here is written once over an array "backend" so that the same
law serves numpy (vectorized, for the planner and metrics) and ``pydrake.symbolic`` (for the
Target system, evaluated in C++ by Drake).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake import symbolic

if TYPE_CHECKING:  # the annotation only: the path is below the scenario
    from drake_mon.scenario import TargetConfig


@dataclass(frozen=True)
class _Backend:
    sin: object
    cos: object
    where: object  # (condition, a, b) -> a where condition else b


NUMPY = _Backend(np.sin, np.cos, np.where)
SYMBOLIC = _Backend(symbolic.sin, symbolic.cos, symbolic.if_then_else)
MATH = _Backend(math.sin, math.cos, lambda condition, a, b: a if condition else b)
"""Plain floats (the fastest for one point at a time)."""


def arc_pose(x0: float, y0: float, heading0: float, kappa: float, ds, ops=NUMPY):
    """(x, y, heading) at arc length ``ds`` [m] (float, array or symbolic, per ``ops``) along
    the constant-curvature piece of curvature ``kappa`` [1/m] leaving (x0, y0) [m] with
    ``heading0`` [rad]: ψ = ψ₀ + κ ds, x = x₀ + (sin ψ − sin ψ₀)/κ, y = y₀ − (cos ψ − cos ψ₀)/κ
    (a straight line for |κ| < 1e-12). The arc geometry of the package: the target's path
    here and the planner's Dubins chains (:class:`drake_mon.planning.dubins.PieceChain`)."""
    if abs(kappa) < 1e-12:
        return x0 + ds * math.cos(heading0), y0 + ds * math.sin(heading0), heading0 + 0.0 * ds
    heading = heading0 + kappa * ds
    return (x0 + (ops.sin(heading) - math.sin(heading0)) / kappa,
            y0 - (ops.cos(heading) - math.cos(heading0)) / kappa, heading)


class TargetPath:
    """The known planar path of the target (constant-curvature pieces, arc-length parametrized)."""

    def __init__(self, config):
        self._start = np.asarray(config.start, float)
        self._heading0 = float(config.heading)
        lengths, curvatures = [], []
        for seg in config.segments:
            lengths.append(float(seg.length))
            curvatures.append(float(seg.curvature))
        self.lengths = np.array(lengths)
        self.curvatures = np.array(curvatures)
        self.breaks = np.concatenate([[0.0], np.cumsum(self.lengths)])
        # Start point and heading of each piece, and the end point/heading of the path.
        points, headings = [self._start], [self._heading0]
        for ell, kappa in zip(self.lengths, self.curvatures):
            p, th = points[-1], headings[-1]
            points.append(self._advance(p, th, kappa, ell))
            headings.append(th + kappa * ell)
        self.piece_points = np.array(points)  # (P+1, 2)
        self.piece_headings = np.array(headings)  # (P+1,)
        self._breaks_list = self.breaks.tolist()
        # (x0, y0, heading0, curvature, length, s0) of the straight continuation before the
        # start, of each piece, and of the straight continuation beyond the end.
        P = len(self.lengths)
        pts, hds = self.piece_points.tolist(), self.piece_headings.tolist()
        self._pieces = ([(pts[0][0], pts[0][1], hds[0], 0.0, math.inf, 0.0)]
                        + [(pts[j][0], pts[j][1], hds[j], float(self.curvatures[j]),
                            float(self.lengths[j]), self._breaks_list[j]) for j in range(P)]
                        + [(pts[P][0], pts[P][1], hds[P], 0.0, math.inf, self._breaks_list[P])])

    @staticmethod
    def _advance(p, th, kappa, ds):
        return np.array(arc_pose(float(p[0]), float(p[1]), th, kappa, ds, MATH)[:2])

    @property
    def length(self) -> float:
        """Total length L of the path [m]."""
        return float(self.breaks[-1])

    # ----- geometry, written over a backend -----
    def _piece_pose(self, j, ds, ops):
        """Position (x, y) and heading at distance ds into piece j (j = -1: before the start,
        j = P: beyond the end, both straight)."""
        P = len(self.lengths)
        if j < 0:
            p0, th0, kappa = self.piece_points[0], self.piece_headings[0], 0.0
        elif j >= P:
            p0, th0, kappa = self.piece_points[P], self.piece_headings[P], 0.0
        else:
            p0, th0, kappa = self.piece_points[j], self.piece_headings[j], self.curvatures[j]
        return arc_pose(p0[0], p0[1], th0, kappa, ds, ops)

    def pose(self, s, ops=NUMPY):
        """(x, y, heading) at arc length s [m] (array or symbolic)."""
        P = len(self.lengths)
        # Evaluate from the last region backwards, nesting the conditions.
        x, y, th = self._piece_pose(P, s - self.breaks[P], ops)
        for j in range(P - 1, -1, -1):
            xj, yj, thj = self._piece_pose(j, s - self.breaks[j], ops)
            x = ops.where(s < self.breaks[j + 1], xj, x)
            y = ops.where(s < self.breaks[j + 1], yj, y)
            th = ops.where(s < self.breaks[j + 1], thj, th)
        xb, yb, thb = self._piece_pose(-1, s, ops)
        x = ops.where(s < 0, xb, x)
        y = ops.where(s < 0, yb, y)
        th = ops.where(s < 0, thb, th)
        return x, y, th

    def position(self, s):
        """Points at arc lengths s [m]: array of shape s.shape + (2,)."""
        s = np.asarray(s, float)
        x, y, _ = self.pose(s)
        return np.stack([x, y], axis=-1)

    def heading(self, s):
        """Tangent heading at arc lengths s [rad]."""
        return self.pose(np.asarray(s, float))[2]

    def project(self, point, s_guess: float | None = None) -> float:
        """Arc length of the point of the path nearest to ``point`` [m].

        With ``s_guess`` only the piece holding it and its neighbours are searched (what a
        tracking sensor does between two measurements); otherwise every piece. Scalar Python
        arithmetic: it runs in the leaders' sensor at every measurement.
        """
        px, py = float(point[0]), float(point[1])
        P = len(self.lengths)
        if s_guess is None:
            candidates = range(-1, P + 1)
        else:
            j0 = bisect.bisect_right(self._breaks_list, s_guess) - 1
            candidates = range(max(j0 - 1, -1), min(j0 + 2, P + 1))
        best_s, best_d = 0.0, math.inf
        for j in candidates:
            s, d = self._project_piece(j, px, py)
            if d < best_d:
                best_s, best_d = s, d
        return best_s

    def project_many(self, points, s_guess=None) -> np.ndarray:
        """Arc lengths (m,) of the points of the path nearest to ``points`` (m, 2) [m]: the
        projection of :meth:`project` for many points in one vectorized pass. With
        ``s_guess`` (m,) each point searches the piece holding its guess and the neighbours,
        otherwise every piece; ties go to the earlier piece, as in :meth:`project`."""
        points = np.asarray(points, float).reshape(-1, 2)
        s, d = self.piece_projections(points)
        return self._nearest(s, d, None if s_guess is None else np.asarray(s_guess, float))

    def project_track(self, points, s_start) -> np.ndarray:
        """Arc lengths (K, m) of a tracking projection: point k of track i (``points`` (K, m,
        2) [m]) searched near the abscissa found for point k − 1 (for k = 0, near
        ``s_start`` (m,) [m]), what :meth:`project` with ``s_guess`` does sample after sample.

        Vectorized over the whole track: every point is projected on every piece once, then
        the guesses are found as the fixed point of "each point's guess is its predecessor's
        result", starting from the unrestricted projection (the sequential answer is the
        map's only fixed point; a track that never jumps between distant pieces needs one or
        two passes)."""
        points = np.asarray(points, float)
        K, m = points.shape[:2]
        s_all, d_all = self.piece_projections(points.reshape(-1, 2))
        found = self._nearest(s_all, d_all, None).reshape(K, m)
        start = np.asarray(s_start, float).reshape(1, m)
        for _ in range(K + 1):
            guess = np.concatenate([start, found[:-1]])
            again = self._nearest(s_all, d_all, guess.reshape(-1)).reshape(K, m)
            if np.array_equal(again, found):
                return found
            found = again
        raise AssertionError("unreachable: the guesses settle within K passes")

    def piece_projections(self, points):
        """(s, distance), each (m, P + 2): the nearest point of every piece (the straight
        continuation before the start, the P pieces, the one beyond the end) to each of
        ``points`` (m, 2) [m]."""
        P = len(self.lengths)
        return self._project_pieces(np.arange(-1, P + 1)[None, :], points[:, :1],
                                    points[:, 1:])

    def _nearest(self, s, d, s_guess):
        """The abscissa of the nearest candidate per row of :meth:`piece_projections`; with
        ``s_guess`` the candidates are the piece of the guess and its two neighbours."""
        rows = np.arange(len(s))
        if s_guess is not None:
            P = len(self.lengths)
            j0 = np.searchsorted(self.breaks, s_guess, side="right") - 1
            window = j0[:, None] + np.arange(-1, 2)  # pieces −1 … P are columns 0 … P + 1
            valid = (window >= -1) & (window <= P)
            columns = np.clip(window, -1, P) + 1
            best = np.argmin(np.where(valid, d[rows[:, None], columns], np.inf), axis=1)
            return s[rows, columns[rows, best]]
        return s[rows, np.argmin(d, axis=1)]

    def _project_pieces(self, j, px, py):
        """(s, distance) of the points of pieces j (array, −1 … P) nearest to (px, py), the
        arithmetic of :meth:`_project_piece` on arrays (broadcast together)."""
        table = np.array(self._pieces)[j + 1]  # (..., 6): x0, y0, θ0, κ, length, s0
        x0, y0, th0, kappa, ell, s0 = np.moveaxis(table, -1, 0)
        straight = np.abs(kappa) < 1e-12
        c, sn = np.cos(th0), np.sin(th0)
        u = (px - x0) * c + (py - y0) * sn
        u = np.where(j < 0, np.minimum(u, 0.0),
                     np.where(ell == np.inf, np.maximum(u, 0.0),
                              np.minimum(np.maximum(u, 0.0), ell)))
        s_line, d_line = s0 + u, np.hypot(px - x0 - u * c, py - y0 - u * sn)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(straight, np.inf, 1.0 / np.where(straight, 1.0, kappa))
            cx, cy = x0 - r * sn, y0 + r * c
            a0 = np.arctan2(y0 - cy, x0 - cx)
            a = np.arctan2(py - cy, px - cx)
            sweep = (a - a0) * np.copysign(1.0, kappa)
            sweep = (sweep + math.pi) % (2 * math.pi) - math.pi
            sweep = np.where((sweep < 0) & (np.abs(kappa) * ell > math.pi),
                             sweep + 2 * math.pi, sweep)
            u_arc = np.minimum(np.maximum(sweep * np.abs(r), 0.0), ell)
            heading = th0 + kappa * u_arc
            qx = x0 + (np.sin(heading) - sn) / kappa
            qy = y0 - (np.cos(heading) - c) / kappa
            s_arc, d_arc = s0 + u_arc, np.hypot(px - qx, py - qy)
        return np.where(straight, s_line, s_arc), np.where(straight, d_line, d_arc)

    def _project_piece(self, j, px, py):
        """(s, distance) of the point of piece j nearest to (px, py); plain float math."""
        x0, y0, th0, kappa, ell, s0 = self._pieces[j + 1]
        if abs(kappa) < 1e-12:
            c, sn = math.cos(th0), math.sin(th0)
            u = (px - x0) * c + (py - y0) * sn
            if j < 0:
                u = min(u, 0.0)  # the straight continuation before the start
            elif ell == math.inf:
                u = max(u, 0.0)  # ... and beyond the end
            else:
                u = min(max(u, 0.0), ell)
            return s0 + u, math.hypot(px - x0 - u * c, py - y0 - u * sn)
        r = 1.0 / kappa
        cx, cy = x0 - r * math.sin(th0), y0 + r * math.cos(th0)
        # Angle swept from the start of the arc to the point, in the arc's direction.
        a0 = math.atan2(y0 - cy, x0 - cx)
        a = math.atan2(py - cy, px - cx)
        sweep = (a - a0) * math.copysign(1.0, kappa)
        sweep = (sweep + math.pi) % (2 * math.pi) - math.pi
        if sweep < 0 and abs(kappa) * ell > math.pi:
            sweep += 2 * math.pi  # a long arc: prefer the forward reading
        u = min(max(sweep * abs(r), 0.0), ell)
        qx, qy, _ = arc_pose(x0, y0, th0, kappa, u, MATH)
        return s0 + u, math.hypot(px - qx, py - qy)


class SpeedProfile:
    """The target's true speed profile: nominal speed, then smoothstep ramps to new speeds.

    ``speed(t)`` [m/s] and ``distance(t)`` = ∫₀ᵗ speed [m] in closed form, over a backend.
    """

    def __init__(self, nominal_speed: float, changes=()):
        self.nominal_speed = float(nominal_speed)
        self.changes = [(float(c.time), float(c.ramp), float(c.speed)) for c in changes]

    @staticmethod
    def _smoothstep(u):
        return u * u * (3.0 - 2.0 * u)

    @staticmethod
    def _smoothstep_integral(u):
        return u ** 3 - 0.5 * u ** 4

    def speed(self, t, ops=NUMPY):
        v = self.nominal_speed + 0.0 * t
        before = self.nominal_speed
        for t0, ramp, after in self.changes:
            u = (t - t0) / ramp
            ramping = before + (after - before) * self._smoothstep(u)
            v = ops.where(t < t0, v, ops.where(t < t0 + ramp, ramping, after + 0.0 * t))
            before = after
        return v

    def distance(self, t, ops=NUMPY):
        """Arc length travelled since t = 0 [m]."""
        d = self.nominal_speed * t
        before, d_start = self.nominal_speed, 0.0
        # d_start: distance at the start of each change, on the profile so far.
        t_prev = 0.0
        for t0, ramp, after in self.changes:
            d_start += before * (t0 - t_prev)
            u = (t - t0) / ramp
            d_ramp = d_start + ramp * (before * u + (after - before) * self._smoothstep_integral(u))
            d_end = d_start + ramp * (before + 0.5 * (after - before))
            d = ops.where(t < t0, d, ops.where(t < t0 + ramp, d_ramp, d_end + after * (t - t0 - ramp)))
            before, d_start, t_prev = after, d_end, t0 + ramp
        return d


class TargetModel:
    """Path, nominal and true profiles of a scenario's target, and η_t."""

    def __init__(self, config: TargetConfig):
        self.config = config
        self.path = TargetPath(config.path)
        self.nominal = SpeedProfile(config.nominal_speed)
        self.true = SpeedProfile(config.nominal_speed, config.speed_changes)

    def nominal_abscissa(self, t):
        """s_nom(t) [m]: where the target is planned to be at time t."""
        return self.nominal.distance(t)

    def nominal_position(self, t):
        """p_t(t) on the nominal profile [m], shape t.shape + (2,)."""
        return self.path.position(self.nominal_abscissa(np.asarray(t, float)))

    def true_position(self, t):
        return self.path.position(self.true.distance(np.asarray(t, float)))

    def normalized_abscissa(self, s):
        """ℓ' = s/L."""
        return np.asarray(s) / self.path.length

    def eta_t(self, ell_normalized):
        """η_t(ℓ'): the nominal time at which the target is at normalized abscissa ℓ' [s]."""
        return np.asarray(ell_normalized) * self.path.length / self.nominal.nominal_speed

    def gamma_t_of_position(self, point, s_guess=None):
        """γ_t = η_t(ℓ'_t) from a measured target position; also returns the abscissa s."""
        s = self.path.project(point, s_guess)
        return s / self.nominal.nominal_speed, s

    def gamma_t_of_positions(self, points, s_guess=None):
        """(γ_t (m,), s (m,)) of :meth:`gamma_t_of_position` for m measured positions (m, 2)
        at once (:meth:`TargetPath.project_many`)."""
        s = self.path.project_many(points, s_guess)
        return s / self.nominal.nominal_speed, s
