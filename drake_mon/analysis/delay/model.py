"""The delay system of one graph, read from the simulated TimeCoordination block:
ẋ = A₀x + A₁x(t − τ) in the block's state and ė = A_e e + F∫_{t−τ}^t e in the error
coordinates (:mod:`drake_mon.analysis.delay`), with a delay per link (:func:`pair_couplings`),
and the offset e_∞ a constant delay settles at. Times in s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.symbolic import Evaluate, Jacobian

from drake_mon.analysis.error_dynamics import CoordinationModel
from drake_mon.systems.block import variables
from drake_mon.systems.coordination import continuous_coupling, message_layout


@dataclasses.dataclass
class DelaySystem:
    """ẋ = A0 x + A1 x(t − τ) (full state) and ė = Ae e + F ∫_{t−τ}^t e (error coordinates)
    for one graph; ``bias`` b of the constant term −τγ̇_d b."""

    A0: np.ndarray
    A1: np.ndarray
    Ae: np.ndarray
    F: np.ndarray
    bias: np.ndarray
    adjacency: np.ndarray


def delay_system(model: CoordinationModel, adjacency) -> DelaySystem:
    """The delay system of ``model``'s TimeCoordination block over the fixed graph
    ``adjacency`` (package docstring).

    Args:
        model: the CoordinationModel (its ``block`` is the simulated law).
        adjacency: (n, n) the graph.

    Returns:
        DelaySystem.
    """
    n = model.n
    A = np.asarray(adjacency, float)
    delayed = variables("gamma_delayed", n)
    f = _delayed_dynamics(model, A, {(i, j): delayed[j] for i in range(n) for j in range(n)
                                     if A[i, j] != 0.0})
    A0 = np.asarray(Evaluate(Jacobian(f, model.state)), float)  # raises if not constant
    A1 = np.zeros_like(A0)
    A1[:, model.gamma_index] = np.asarray(Evaluate(Jacobian(f, delayed)), float)
    Te, Tp, _, v = model.transforms
    D = _gamma_map(model)
    Ae = Te @ (A0 + A1) @ Tp
    F = -Te @ A1 @ D @ Tp
    return DelaySystem(A0, A1, Ae, F, Te @ A1 @ v, A)


def pair_couplings(model: CoordinationModel, adjacency, pairs=None) -> list:
    """The reduced form with a delay of its own on every link (package docstring, "A delay
    per message"): ė = A_e e + Σ_p F_p ∫_{t−τ_p(t)}^t e, F_p for each ordered pair
    p = (i, j), receiver i hearing γ_j(t − τ_p). Read from the block as :func:`delay_system`,
    with one delayed variable per pair; Σ_p F_p is :func:`delay_system`'s F.

    Args:
        model: the CoordinationModel.
        adjacency: (n, n) the graph.
        pairs: the ordered pairs to return F_p for (default: the graph's links); a pair
            the graph does not link has F_p = 0.

    Returns:
        list of (pair, F_p).
    """
    n = model.n
    A = np.asarray(adjacency, float)
    linked = [(i, j) for i in range(n) for j in range(n) if i != j and A[i, j] != 0.0]
    pairs = linked if pairs is None else [tuple(p) for p in pairs]
    delayed = variables("gamma_pair_delayed", max(len(linked), 1))
    f = _delayed_dynamics(model, A, {pair: delayed[p] for p, pair in enumerate(linked)})
    J = np.asarray(Evaluate(Jacobian(f, delayed[:len(linked)])), float) if linked else None
    Te, Tp, _, _ = model.transforms
    D = _gamma_map(model)
    out = []
    for pair in pairs:
        A1 = np.zeros_like(D)
        if pair in linked:
            A1[:, model.gamma_index[pair[1]]] = J[:, linked.index(pair)]
        out.append((pair, -Te @ A1 @ D @ Tp))
    return out


def _delayed_dynamics(model: CoordinationModel, A: np.ndarray, heard: dict) -> np.ndarray:
    """The block's dynamics (object array) with its ``messages`` input replaced by what
    continuous delivery with a delay puts there over the graph ``A``: the delivery's
    undelayed coupling (R = 0, d = A1, t_k = t), S_i = Σ_j A_ij γ_j^τ with γ_j^τ =
    ``heard[(i, j)]`` (a fresh variable standing for γ_j(t − τ) as received by i; the pairs
    not in ``heard`` add nothing), and the leaders' γ̇_d held at the model's pace."""
    block, n = model.block, model.n
    subs = continuous_coupling(block, A)
    S = block.input_variables["messages"][message_layout(n)["gamma_sum"]]
    for i in range(n):
        subs[S[i]] = sum((A[i, j] * heard[(i, j)] for j in range(n) if (i, j) in heard),
                         0.0 * block.gamma[i])
    for v in block.input_variables.get("gamma_dot_d", []):
        subs[v] = model.pace + 0.0
    return np.array([e.Substitute(subs) for e in block.dynamics], dtype=object)


def _gamma_map(model: CoordinationModel) -> np.ndarray:
    """D: the map of the state that puts γ̇ into the γ slots (γ(t − τ) = γ − ∫γ̇)."""
    D = np.zeros((len(model.state), len(model.state)))
    D[model.gamma_index, model.gamma_dot_index] = 1.0
    return D


def characteristic_residual(ds: DelaySystem, s: complex, tau: float) -> float:
    """σ_min(sI − A0 − A1 e^{−sτ}) / (1 + ‖A0‖ + ‖A1‖): ~0 at a characteristic root."""
    M = s * np.eye(len(ds.A0)) - ds.A0 - ds.A1 * np.exp(-s * tau)
    scale = 1.0 + np.linalg.norm(ds.A0, 2) + np.linalg.norm(ds.A1, 2)
    return float(np.linalg.svd(M, compute_uv=False)[-1] / scale)


def settled_error(ds: DelaySystem, tau: float, pace: float = 1.0) -> np.ndarray:
    """e_∞ = τγ̇_d (A_e + τF)⁻¹ b: where the error coordinates of a fixed graph settle under
    a constant delay τ and pace γ̇_d (continuous delivery; package docstring)."""
    return tau * pace * np.linalg.solve(ds.Ae + tau * ds.F, ds.bias)
