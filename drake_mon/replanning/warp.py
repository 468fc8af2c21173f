"""The warp between the fleet's virtual time γ and the target's T: T(γ) = T_0 + r (γ − γ_0).

The identity (γ_0 = T_0 = 0, r = 1) for the first plan; a replan sets γ_0 to the fleet's
mean γ predicted for the switch, T_0 to the target's estimated virtual time then and r to
its measured rate clamped to [``min_rate``, ``max_rate``] (see :mod:`drake_mon.replanning`).
The functions are scalar-type generic so that the C++ warp block
(:func:`drake_mon.systems.warp_law.warp_law_block`) evaluates the same map.
"""

from __future__ import annotations

import dataclasses

import numpy as np

def warp_target_time(gamma, gamma0, T0, inv_r):
    """T(γ) = T_0 + r (γ − γ_0) with r = 1/inv_r [s]. Scalar-type generic (floats, arrays,
    symbolic Expressions): :class:`Warp` and :func:`~drake_mon.systems.warp_law.warp_law_block` evaluate this one map."""
    return T0 + (gamma - gamma0) / inv_r


def warp_fleet_time(T, gamma0, T0, inv_r):
    """γ(T) = γ_0 + (T − T_0)/r, the inverse of :func:`warp_target_time` [s] (generic)."""
    return gamma0 + (T - T0) * inv_r


def blend_fade(t, t_s, blend, maximum=max):
    """b(t) = max(0, 1 − (t − t_s)/blend): the weight of a switch's pace offset δ at t
    (``maximum``: ``max`` for floats, ``pydrake.symbolic.max`` for Expressions)."""
    return maximum(0.0, 1.0 - (t - t_s) / float(blend))


@dataclasses.dataclass(frozen=True)
class Warp:
    """T(γ) = T_0 + r (γ − γ_0): the target's virtual time at the fleet's virtual time γ."""

    gamma0: float = 0.0
    T0: float = 0.0
    rate: float = 1.0

    def target_time(self, gamma):
        return warp_target_time(np.asarray(gamma, float), self.gamma0, self.T0, 1.0 / self.rate)

    def fleet_time(self, T):
        return warp_fleet_time(np.asarray(T, float), self.gamma0, self.T0, 1.0 / self.rate)

    def vector(self) -> np.ndarray:
        """The Replanner's ``warp`` output: [γ_0, T_0, 1/r]."""
        return np.array([self.gamma0, self.T0, 1.0 / self.rate])

    @staticmethod
    def from_vector(v) -> "Warp":
        return Warp(float(v[0]), float(v[1]), 1.0 / float(v[2]))
