"""Shortest Dubins paths (Dubins 1957; formulas of Shkel & Lumelsky 2001) as chains of
constant-curvature pieces, and loops that lengthen a chain.

The initial guess of the planner flies these: a Dubins path is the shortest curve of bounded
curvature between two poses, and full loops inserted into it waste the distance a vehicle has
to cover when v_min forces it to fly farther than the shortest path. The constant-speed flight
of :func:`constant_speed_witness` (a Dubins path with loiter circles) is what reachability
(:mod:`drake_mon.planning.reach`) constructs to show that an arrival time is flyable.
"""

from __future__ import annotations

import math

import numpy as np

from drake_mon.path import MATH, arc_pose

TWO_PI = 2.0 * math.pi


def _mod2pi(a: float) -> float:
    return a - TWO_PI * math.floor(a / TWO_PI)


def _words(d, a, b):
    """Normalized (t, p, q) of the six Dubins words; None where a word does not exist."""
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out = {}
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        out["LSL"] = (_mod2pi(-a + tmp), math.sqrt(p2), _mod2pi(b - tmp))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        out["RSR"] = (_mod2pi(a - tmp), math.sqrt(p2), _mod2pi(-b + tmp))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out["LSR"] = (_mod2pi(-a + tmp), p, _mod2pi(-_mod2pi(b) + tmp))
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out["RSL"] = (_mod2pi(a - tmp), p, _mod2pi(b - tmp))
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1:
        p = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        out["RLR"] = (t, p, _mod2pi(a - b - t + p))
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (-sa + sb)) / 8.0
    if abs(tmp) <= 1:
        p = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        out["LRL"] = (t, p, _mod2pi(_mod2pi(b) - a - t + p))
    return out


def _free_heading_words(start, start_heading, end, radius):
    """The chains of the free-final-heading problem's candidate words: CS (turn towards the
    end point, then straight; one per turn direction) and CC (a turn, then the opposite turn
    through the end point; up to two per first turn direction). Its shortest paths are of
    these types (Bui, Boissonnat, Souères & Laumond 1994, "Shortest path synthesis for Dubins
    non-holonomic robot"); CC is the short one when the end point is within about two turning
    radii of the start, where CS turns nearly a full circle or (end point inside the turning
    circle) does not exist.

    CC, for a first turn of direction s (+1 left, −1 right): the first circle's centre is
    c₁ = p₀ + s r n(h₀), n(h) = (−sin h, cos h). After turning t the heading is h₁ = h₀ + s t,
    and the second circle (direction −s) is tangent to the first there, centre
    c₂ = c₁ − 2 s r n(h₁), on the circle of radius 2r about c₁. The end point on the second
    circle means ‖p − c₂‖ = r: c₂ is an intersection of the circles (c₁, 2r) and (p, r)
    (r ≤ ‖p − c₁‖ ≤ 3r), which gives h₁ (hence t), and the second turn u is the angle the
    second circle sweeps, in its direction, from the tangent point to p.
    """
    x0, y0 = float(start[0]), float(start[1])
    px, py = float(end[0]), float(end[1])
    sh, ch = math.sin(start_heading), math.cos(start_heading)
    out = []
    for s in (1.0, -1.0):
        cx, cy = x0 - s * radius * sh, y0 + s * radius * ch
        dx, dy = px - cx, py - cy
        dist = math.hypot(dx, dy)
        phi0 = math.atan2(y0 - cy, x0 - cx)  # polar angle of the start on the first circle
        # CS: the tangent from the first circle to the end point.
        if dist >= radius:
            phi_t = math.atan2(dy, dx) - s * math.acos(radius / dist)
            turn = _mod2pi(s * (phi_t - phi0))
            straight = math.sqrt(max(dist * dist - radius * radius, 0.0))
            out.append([(s / radius, turn * radius), (0.0, straight)])
        # CC: c₂ at distance 2r from c₁ and r from the end point.
        if radius <= dist <= 3.0 * radius and dist > 0:
            # Law of cosines in the triangle (c₁, p, c₂): the angle at c₁ between c₁→p and c₁→c₂.
            cos_a = (4.0 * radius * radius + dist * dist - radius * radius) / (4.0 * radius * dist)
            alpha = math.acos(min(1.0, max(-1.0, cos_a)))
            base = math.atan2(dy, dx)
            for sign in (1.0, -1.0):
                psi = base + sign * alpha  # polar angle of c₂ about c₁
                c2x, c2y = cx + 2.0 * radius * math.cos(psi), cy + 2.0 * radius * math.sin(psi)
                # The tangent point is the midpoint of c₁c₂, at polar angle psi on circle 1.
                t = _mod2pi(s * (psi - phi0))
                # On circle 2 (direction −s) the tangent point is at polar angle psi + π.
                u = _mod2pi(-s * (math.atan2(py - c2y, px - c2x) - (psi + math.pi)))
                out.append([(s / radius, t * radius), (-s / radius, u * radius)])
    return out


class PieceChain:
    """A planar curve made of constant-curvature pieces [(curvature 1/m, length m)] from a
    start pose; evaluated exactly at arc lengths (:func:`drake_mon.path.arc_pose`)."""

    def __init__(self, start, heading: float, pieces):
        self.start = np.asarray(start, float)
        self.heading = float(heading)
        self.pieces = [(float(k), float(l)) for k, l in pieces if l > 1e-12]
        # Piece ends in plain float math (chains are made by the thousand in the guess).
        x, y, th = float(self.start[0]), float(self.start[1]), self.heading
        pts, ths, breaks = [(x, y)], [th], [0.0]
        for kappa, ell in self.pieces:
            x, y, th = arc_pose(x, y, th, kappa, ell, MATH)
            pts.append((x, y))
            ths.append(th)
            breaks.append(breaks[-1] + ell)
        self._points = np.array(pts)
        self._headings = np.array(ths)
        self.breaks = np.array(breaks)

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    @staticmethod
    def _advance(p, th, kappa, ds):
        x, y, th1 = arc_pose(p[0], p[1], th, kappa, np.asarray(ds, float))
        return np.stack([x, y], axis=-1), th1

    def end_pose(self):
        return self._points[-1], self._headings[-1]

    def sample(self, s):
        """Positions (len(s), 2) and headings (len(s),) at arc lengths s ∈ [0, length]."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        j = np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0,
                    max(len(self.pieces) - 1, 0))
        pos = np.empty((len(s), 2))
        th = np.empty(len(s))
        if not self.pieces:
            pos[:] = self.start
            th[:] = self.heading
            return pos, th
        for k in np.unique(j):
            m = j == k
            pos[m], th[m] = self._advance(self._points[k], self._headings[k],
                                          self.pieces[k][0], s[m] - self.breaks[k])
        return pos, th

    def with_loops(self, count: int, radius: float, left: bool = True) -> "PieceChain":
        """The same curve with ``count`` full circles of ``radius`` inserted at evenly spaced
        arc lengths (each returns to the pose it left, so the ends are unchanged)."""
        if count <= 0:
            return self
        kappa = (1.0 if left else -1.0) / radius
        cuts = sorted(self.length * (q + 0.5) / count for q in range(count))
        pieces, s0, c = [], 0.0, 0
        for kap, ell in self.pieces:
            start = s0
            while c < len(cuts) and cuts[c] <= s0 + ell + 1e-12:
                pieces.append((kap, cuts[c] - start))
                pieces.append((kappa, TWO_PI * radius))
                start = cuts[c]
                c += 1
            pieces.append((kap, s0 + ell - start))
            s0 += ell
        while c < len(cuts):
            pieces.append((kappa, TWO_PI * radius))
            c += 1
        return PieceChain(self.start, self.heading, pieces)


def dubins_path(start, start_heading, end, end_heading, radius) -> PieceChain:
    """The shortest curve of curvature ≤ 1/radius from (start, start_heading) to
    (end, end_heading); ``end_heading`` None means free (the shortest CS or CC path, see
    :func:`_free_heading_words`)."""
    start = np.asarray(start, float)
    end = np.asarray(end, float)
    delta = end - start
    D = float(np.hypot(*delta))
    if end_heading is None:
        # Free final heading: the shortest CS or CC word that reaches the end point.
        for pieces in sorted(_free_heading_words(start, start_heading, end, radius),
                             key=lambda w: w[0][1] + w[1][1]):
            chain = PieceChain(start, start_heading, pieces)
            pe = chain.end_pose()[0]
            if math.hypot(pe[0] - end[0], pe[1] - end[1]) < 1e-6 * max(1.0, D) + 1e-6:
                return chain
        return PieceChain(start, start_heading, [(0.0, D)])  # numerically degenerate
    d = D / radius
    theta = math.atan2(delta[1], delta[0]) if D > 0 else 0.0
    a = _mod2pi(start_heading - theta)
    b = _mod2pi(end_heading - theta)
    kinds = {"L": 1.0 / radius, "S": 0.0, "R": -1.0 / radius}
    best = None
    # The words in order of length (t + p + q)·radius, shortest first: the first whose end
    # pose checks out is the shortest path, and the longer words' chains are never built
    # (the guess calls this by the thousand).
    words = sorted(_words(d, a, b).items(), key=lambda w: sum(w[1]))
    for word, (t, p, q) in words:
        chain = PieceChain(start, start_heading,
                           [(kinds[c], x * radius) for c, x in zip(word, (t, p, q))])
        pe, he = chain.end_pose()
        ok = (math.hypot(pe[0] - end[0], pe[1] - end[1]) < 1e-6 * max(1.0, D) + 1e-6
              and abs(math.remainder(he - end_heading, TWO_PI)) < 1e-6)
        if ok:
            best = chain
            break
    if best is None:  # numerically degenerate: a straight line (the guess is only a guess)
        best = PieceChain(start, start_heading, [(0.0, D)])
    return best


RADII = 24
"""Turn radii tried by :func:`constant_speed_witness` (geometric, r_min … 8 r_max)."""

LOOPS = 6
"""Loiter circles tried by :func:`constant_speed_witness` (0 … LOOPS − 1)."""


def constant_speed_witness(p0, h0, p1, h1, T, v_min, v_max, omega_max):
    """A flight of constant speed v arriving at T: the Dubins path of turn radius ρ with k
    loiter circles of radius ρ inserted (length ℓ = L(ρ) + 2πkρ), flown at v = ℓ/T, with
    v ∈ [v_min, v_max] and ρ ≥ v/ω_max (the turn rate holds). Returns (v, ρ, k) or None
    when no radius on the grid and no k < LOOPS gives one (sufficient, not necessary)."""
    r_min, r_max = v_min / omega_max, v_max / omega_max
    for rho in np.geomspace(r_min, 8.0 * r_max, RADII):
        L = dubins_path(p0, h0, p1, h1, float(rho)).length
        for k in range(LOOPS):
            v = (L + 2.0 * math.pi * k * rho) / T
            if v > v_max:
                break
            if v >= v_min and rho * omega_max >= v * (1.0 - 1e-9):
                return float(v), float(rho), k
    return None
