"""The time-coordination error dynamics, read from the mission's own coordination blocks.

Nothing here re-types Eq. 13/14 or 30. :class:`CoordinationModel` instantiates the
:class:`~drake_mon.systems.coordination.TimeCoordination` block the mission simulates and
takes its symbolic dynamics (``block.dynamics`` over ``block.state_variables`` and
``block.input_variables``). For a graph G it substitutes the block's own
:func:`~drake_mon.systems.coordination.continuous_coupling` (what continuous delivery over a
fixed graph puts on the ``messages`` input: Eq. 13/14 exactly, the fast-network limit of the
sampled, dead-reckoned messages) and the leaders' ``gamma_dot_d`` input by one variable γ̇_d,
then differentiates with ``Jacobian``. The law is linear in the state for fixed links, so

    ẋ = A(G) x + B γ̇_d,      x = the block's state [γ (n), γ̇ (n), χ_I (followers)],

is exact (the Jacobians are checked to be constant). It then changes coordinates to the
time-coordination error of Eq. 10–12, extended by the followers' integral states as in
Appendix A/B (S acts on this three-block vector):

    e = [ξ; z; ζ'] = [Qγ;  γ̇ − γ̇_d 1_n;  χ_I − γ̇_d 1_{n−n_l}]   ∈ R^{3n − n_l − 1},

so that  ė = A_e(G) e + E γ̈_d  with E = −[0; 1_n; 1_{n−n_l}]. e is the x_TC of the bound
(21)/(35) (its first two blocks are Eq. 10); :func:`drake_mon.metrics.x_tc_norm` computes ‖e‖
from a mission log, the one definition used by the metrics and the analysis. The change of
coordinates is checked, not assumed: the coordinated motion (γ_i equal, γ̇_i = χ_I,i = γ̇_d)
must be invariant for every graph (residual in :attr:`ErrorDynamics.invariance_residual`), and
the direction γ = 1 must be in the kernel of A(G).

:func:`paper_coordinates` gives the paper's x̄_TC = S x_TC of Appendix B (χ = bξ + Qz,
z, ζ = χ_I − γ̇_d 1 − (k/a)CᵀQᵀχ).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from pydrake.symbolic import Evaluate, Jacobian, Variable

from drake_mon.analysis.graphs import helmert_q
from drake_mon.systems.coordination import TimeCoordination, continuous_coupling


@dataclasses.dataclass
class ErrorDynamics:
    """ė = A e + E γ̈_d for one graph; e = [ξ (n−1); z (n); ζ' (n−n_l)]."""

    A: np.ndarray
    E: np.ndarray
    adjacency: np.ndarray
    invariance_residual: float
    """max |A(G)·(coordinated motion) + B| over the check; ~1e-15 when the coordinates fit."""


class CoordinationModel:
    """The linear coordination dynamics of a scenario's fleet, from its TimeCoordination block.

    Args:
        n: the number of vehicles.
        leaders: 0-based leader indices.
        config: the coordination gains (``scenario.coordination``), handed to the block.
    """

    def __init__(self, n: int, leaders, config):
        self.n = int(n)
        self.leaders = sorted(int(i) for i in leaders)
        self.followers = [i for i in range(self.n) if i not in self.leaders]
        self.config = config
        self.block = TimeCoordination("coordination", self.n, self.leaders, config)
        self.state = self.block.state_variables
        self.pace = Variable("gamma_dot_d")
        self.time = self.block.time_variable
        self.nx = len(self.state)
        self.gamma_index = np.arange(self.n)
        self.gamma_dot_index = self.n + np.arange(self.n)
        self.chi_index = 2 * self.n + np.arange(len(self.followers))

    def linearize(self, adjacency):
        """ẋ = A x + B γ̇_d for a fixed graph, from the Jacobians of the block's dynamics.

        Args:
            adjacency: (n, n) the graph's adjacency.

        Returns:
            tuple: (A (nx, nx) [1/s], B (nx,)).
        """
        subs = continuous_coupling(self.block, adjacency)
        for v in self.block.input_variables.get("gamma_dot_d", []):
            subs[v] = self.pace + 0.0
        f = np.array([e.Substitute(subs) for e in self.block.dynamics], dtype=object)
        JA = Jacobian(f, self.state)
        JB = Jacobian(f, [self.pace])
        A, B = Evaluate(JA), Evaluate(JB).reshape(-1)  # raises if not constant
        return np.asarray(A, float), np.asarray(B, float)

    @property
    def n_error(self) -> int:
        return 3 * self.n - len(self.leaders) - 1

    @functools.cached_property
    def transforms(self):
        """(T_e, T_e⁺, g, v): e = T_e x − g γ̇_d; T_e T_e⁺ = I; T_e v = 0 (v: γ = 1).

        T_e's rows are orthonormal (QQᵀ = I, then identities), so its pseudo-inverse is T_eᵀ
        (checked; a numerical pinv of the 148 × 199 matrix of 50 vehicles cost 0.6–1.6 s)."""
        n, m = self.n, len(self.followers)
        Q = helmert_q(n)
        Te = np.zeros((self.n_error, self.nx))
        Te[:n - 1, self.gamma_index] = Q
        Te[n - 1:2 * n - 1, self.gamma_dot_index] = np.eye(n)
        if m:
            Te[2 * n - 1:, self.chi_index] = np.eye(m)
        g = np.concatenate([np.zeros(n - 1), np.ones(n + m)])
        v = np.zeros(self.nx)
        v[self.gamma_index] = 1.0
        assert np.allclose(Te @ Te.T, np.eye(self.n_error), atol=1e-12)
        return Te, Te.T.copy(), g, v

    def error_dynamics(self, adjacency) -> ErrorDynamics:
        """ė = A_e e + E γ̈_d for one graph, from the block's linearization.

        Args:
            adjacency: (n, n) the graph's adjacency.

        Returns:
            ErrorDynamics: A_e, E and the invariance residual of the change of coordinates.
        """
        A, B = self.linearize(adjacency)
        Te, Tp, g, v = self.transforms
        Ae = Te @ A @ Tp
        # Coordinated motion at pace γ̇_d: x = Tp g γ̇_d (+ c v) must have ė = 0 at e = 0.
        residual = float(np.max(np.abs(Te @ A @ (Tp @ g) + Te @ B)))
        residual = max(residual, float(np.max(np.abs(A @ v))))
        return ErrorDynamics(Ae, -g.copy(), np.asarray(adjacency, float), residual)

    def initial_error(self, gamma0, gamma_dot0=None, chi0=None, gamma_dot_d0: float = 1.0):
        """e(0) = [Qγ; γ̇ − γ̇_d 1; χ_I − γ̇_d 1] for the initial state of Eq. 13 unless given.

        Args:
            gamma0: (n,) γ(0) [s].
            gamma_dot0: (n,) γ̇(0) (default 1).
            chi0: (followers,) χ_I(0) (default 1).
            gamma_dot_d0: γ̇_d(0).

        Returns:
            np.ndarray: e(0), of length 3n − n_l − 1.
        """
        n = self.n
        gamma0 = np.asarray(gamma0, float)
        gd0 = np.ones(n) if gamma_dot0 is None else np.asarray(gamma_dot0, float)
        c0 = np.ones(len(self.followers)) if chi0 is None else np.asarray(chi0, float)
        return np.concatenate([helmert_q(n) @ gamma0, gd0 - gamma_dot_d0, c0 - gamma_dot_d0])


def model_for(scenario, **gains) -> CoordinationModel:
    """The CoordinationModel of a scenario.

    Args:
        scenario: the Scenario.
        **gains: coordination fields to override (e.g. ``a=0.5, k=2.0``).

    Returns:
        CoordinationModel: the model of the scenario's fleet and gains.
    """
    config = dataclasses.replace(scenario.coordination, **gains)
    return CoordinationModel(scenario.n, scenario.leaders, config)


def paper_coordinates(n: int, leaders, a: float, b: float, k: float) -> np.ndarray:
    """S of Appendix B, x̄_TC = S x_TC, for the error ordering e = [ξ; z; ζ'] used here.

    S = [[b I, Q, 0], [0, I, 0], [−(k/a) CᵀQᵀ·b, −(k/a) CᵀQᵀQ, I]]: the paper writes the third
    row as [−(k/a)CᵀQᵀ, 0, I] acting on x_TC, but ζ = χ_I − γ̇_d1 − (k/a)CᵀQᵀχ with χ = bξ + Qz
    needs −(k/a)CᵀQᵀ(bξ + Qz); the paper's S is S written in the (χ, z, ζ') coordinates. Both
    are invertible; ‖S‖ and ‖S⁻¹‖ in (36)–(37) are taken of this S (the map from x_TC).
    """
    Q = helmert_q(n)
    followers = [i for i in range(n) if i not in set(leaders)]
    m = len(followers)
    C = np.eye(n)[:, followers]  # n × (n − n_l); the paper's C (Eq. 15) for its ordering
    S = np.zeros((3 * n - len(leaders) - 1,) * 2)
    S[:n - 1, :n - 1] = b * np.eye(n - 1)
    S[:n - 1, n - 1:2 * n - 1] = Q
    S[n - 1:2 * n - 1, n - 1:2 * n - 1] = np.eye(n)
    if m:
        K = -(k / a) * C.T @ Q.T
        S[2 * n - 1:, :n - 1] = K * b
        S[2 * n - 1:, n - 1:2 * n - 1] = K @ Q
        S[2 * n - 1:, 2 * n - 1:] = np.eye(m)
    return S
