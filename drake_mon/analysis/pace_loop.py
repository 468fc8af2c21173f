"""The leaders' pace loop linearized: Eq. 13 for the fleet with Eq. 23 at the leaders, on the
network's mean graph, its poles, damping and margins.

Inside the bounds (no saturation, the rate limit (18) inactive) the mission's timing is
linear. With Ā the time-averaged expected adjacency of the network
(:func:`drake_mon.analysis.graphs.expected_signal`: link probability × (1 − dropout)), vehicle i
obeys Eq. 13,

    γ̈_i = −b (γ̇_i − p_i) − a Σ_j Ā_ij (γ_i − γ_j),

with p_i = χ_i for a follower (χ̇_i = −k Σ_j Ā_ij (γ_i − γ_j)) and, for a leader, the pace
law (:func:`drake_mon.systems.pace.pace_law` without its saturation):

    u = f + k_p e + k_i I,  İ = e,  e = γ_t − γ_i,
    p_i = u ("paper")  or  ṗ_i = ω (u − p_i) ("rate_limited", "feedforward"),

f = 1 for the paper's and the rate-limited law and f = r̂ (the estimated rate of the target)
for ``feedforward``, whose followers fly χ_i + o, ȯ = ω (f − 1 − o)
(:func:`~drake_mon.systems.pace.offset_rate`). The target enters through γ_t and r̂ only,
which do not depend on the fleet: the feedforward is outside the loop, so **the loop's poles
and margins are the same with and without it**; what it changes is the error a change of the target's rate leaves
(:func:`rate_step_error`).

:func:`loop_matrices` gives the linear system x' = A x + B [γ_t, f] + c (state [γ, γ̇, χ of the
followers, I and p of the leaders, and for feedforward o]), :func:`analyse` its poles, the
least damping ratio of its oscillatory modes and the common-mode gain and phase margins of
the loop broken at the leaders' pace correction c = k_p e + k_i I (every leader's, one
signal: exact for leaders placed symmetrically in Ā, an approximation otherwise).

What Theorem 1 covers. Theorem 1 bounds the coordination error for any pace γ̇_d that meets
(17) and (18); it says nothing of how well γ̇_d follows the target. The feedforward law is
covered exactly as the rate-limited one is: its output is the rate-limited filter's state,
inside (17) and with |γ̈_d| ≤ γ̈_d,max by construction, and (5)/(18) are judged from the law
on the run (drake_mon.metrics.assumptions). Whether the pace loop itself settles (the leaders'
error e → 0 after a change of the target's rate) is outside Theorem 1; it is this module's
linear analysis.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_mon.analysis.graphs import expected_signal


def mean_adjacency(scenario) -> np.ndarray:
    """Ā (n, n): the time average over its period of the network's expected adjacency."""
    s = expected_signal(scenario.network, scenario.names)
    w = s.durations / max(s.period, 1e-12)
    return np.einsum("k,kij->ij", w, s.adjacency)


def loop_matrices(gains, adjacency, leaders, law: str = "rate_limited"):
    """(A, B, c, names) of the linearized fleet (module docstring): x' = A x + B [γ_t, f] + c
    (c ≠ 0 only for feedforward: the followers' offset o follows f − 1, which holds the
    constant −1).

    Args:
        gains: a CoordinationConfig (a, b, k, k_p, k_i, ``pace_bandwidth``).
        adjacency: Ā (n, n).
        leaders: the leaders' indices.
        law: "paper", "rate_limited" or "feedforward" (the last two have the same A).
    """
    Abar = np.asarray(adjacency, float)
    n = Abar.shape[0]
    leaders = [int(i) for i in leaders]
    followers = [i for i in range(n) if i not in leaders]
    filtered = law != "paper"
    nf, nl = len(followers), len(leaders)
    offset = law == "feedforward" and nl > 0  # the followers' offset o (offset_rate)
    size = 2 * n + nf + nl * (2 if filtered else 1) + int(offset)
    A, B, c = np.zeros((size, size)), np.zeros((size, 2)), np.zeros(size)
    g, v = np.arange(n), n + np.arange(n)
    chi = 2 * n + np.arange(nf)
    integ = 2 * n + nf + np.arange(nl)
    pace = 2 * n + nf + nl + np.arange(nl) if filtered else None
    lap = np.diag(Abar.sum(axis=1)) - Abar
    if offset:  # ȯ = ω (f − 1 − o), the rate limit inactive
        w = gains.pace_bandwidth
        A[size - 1, size - 1], B[size - 1, 1], c[size - 1] = -w, w, -w
    A[g, v] = 1.0
    A[np.ix_(v, g)] = -gains.a * lap
    A[v, v] = -gains.b
    for j, i in enumerate(followers):
        A[v[i], chi[j]] = gains.b
        A[chi[j], g] = -gains.k * lap[i]
        if offset:  # pace χ_i + o
            A[v[i], size - 1] = gains.b
    for j, i in enumerate(leaders):
        A[integ[j], g[i]] = -1.0  # İ = γ_t − γ_i
        B[integ[j], 0] = 1.0
        # u = f + k_p (γ_t − γ_i) + k_i I
        u_row = np.zeros(size)
        u_row[g[i]] = -gains.kp
        u_row[integ[j]] = gains.ki
        u_in = np.array([gains.kp, 1.0])
        if filtered:
            w = gains.pace_bandwidth
            A[pace[j]] = w * u_row
            A[pace[j], pace[j]] -= w
            B[pace[j]] = w * u_in
            A[v[i], pace[j]] += gains.b
        else:
            A[v[i]] += gains.b * u_row
            B[v[i]] += gains.b * u_in
    names = ([f"gamma[{i}]" for i in range(n)] + [f"gamma_dot[{i}]" for i in range(n)]
             + [f"chi[{i}]" for i in followers] + [f"I[{i}]" for i in leaders]
             + ([f"pace[{i}]" for i in leaders] if filtered else [])
             + (["offset"] if offset else []))
    return A, B, c, names


@dataclasses.dataclass(frozen=True)
class LoopAnalysis:
    """The linearized pace loop of a fleet (module docstring)."""

    poles: np.ndarray
    """The closed loop's eigenvalues [1/s] (the zero of the fleet's common clock excluded)."""
    stable: bool
    """Every pole in the open left half-plane."""
    damping: float
    """The least damping ratio ζ = −Re λ/|λ| of the oscillatory poles (1 without any)."""
    slowest: complex
    """The pole of the largest real part [1/s]."""
    gain_margin: float
    """Factor on (k_p, k_i) at which the loop loses stability (inf: none up to 1e3) [–]."""
    phase_margin: float
    """180° + ∠L(jω_c) at the gain crossover of the loop broken at the pace correction [deg]
    (nan: no crossover)."""
    crossover: float
    """ω_c [rad/s]."""


def _poles(A) -> np.ndarray:
    ev = np.linalg.eigvals(A)
    # Eq. 13 has no absolute clock: with k_i = 0 the leaders' integrals are uncoupled (a
    # pole at 0 that nothing excites); drop exact zeros only.
    return ev[np.abs(ev) > 1e-10]


def _scaled(gains, factor):
    return dataclasses.replace(gains, kp=gains.kp * factor, ki=gains.ki * factor)


def _open_loop(gains, adjacency, leaders, law, omega):
    """L(jω) of the loop broken at the common pace correction c (module docstring)."""
    zero = _scaled(gains, 0.0)
    A, B, _, _ = loop_matrices(zero, adjacency, leaders,
                               "paper" if law == "paper" else "rate_limited")
    n = A.shape[0]
    # c enters where f does (the pace law adds f and c alike): B[:, 1].
    b = B[:, 1]
    mean_gamma = np.zeros(n)
    mean_gamma[list(leaders)] = 1.0 / len(leaders)
    out = []
    for w in np.atleast_1d(omega):
        G = mean_gamma @ np.linalg.solve(1j * w * np.eye(n) - A, b)  # c → mean leader γ
        C = gains.kp + gains.ki / (1j * w)  # e → c
        out.append(C * G)  # e = γ_t − γ: L = C G (negative feedback)
    return np.array(out)


def analyse(gains, adjacency, leaders, law: str = "rate_limited") -> LoopAnalysis:
    """Poles, damping and margins of the linearized loop (module docstring; the feedforward
    law's follower-offset filter, a pole at −ω outside the loop, is left out)."""
    law = "rate_limited" if law == "feedforward" else law
    A = loop_matrices(gains, adjacency, leaders, law)[0]
    poles = _poles(A)
    stable = bool(np.all(poles.real < -1e-12))
    osc = poles[np.abs(poles.imag) > 1e-9]
    damping = float(np.min(-osc.real / np.abs(osc))) if len(osc) else 1.0
    slowest = complex(poles[np.argmax(poles.real)])
    # Gain margin: the least factor > 1 (bisection on a grid, then refined) that destabilizes.
    def unstable(f):
        return bool(np.any(_poles(loop_matrices(_scaled(gains, f), adjacency, leaders,
                                                law)[0]).real > 0))
    margin = np.inf
    grid = np.geomspace(1.0, 1e3, 61)
    for lo, hi in zip(grid[:-1], grid[1:]):
        if unstable(hi) and not unstable(lo):
            for _ in range(40):
                mid = np.sqrt(lo * hi)
                lo, hi = (mid, hi) if not unstable(mid) else (lo, mid)
            margin = float(hi)
            break
    if unstable(1.0):
        margin = 1.0
    omega = np.geomspace(1e-3, 1e2, 4000)
    L = _open_loop(gains, adjacency, leaders, law, omega)
    mag = np.abs(L)
    cross = np.flatnonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))
    if len(cross):
        k = int(cross[-1])
        wc = float(omega[k])
        phase = float(np.degrees(np.angle(L[k])))
        pm = 180.0 + phase if phase <= 0 else phase - 180.0
    else:
        wc, pm = float("nan"), float("nan")
    return LoopAnalysis(poles=poles, stable=stable, damping=damping, slowest=slowest,
                        gain_margin=margin, phase_margin=pm, crossover=wc)


def rate_step_error(gains, adjacency, leaders, law: str, step: float = 0.2,
                    t_end: float = 120.0, dt: float = 0.01, rate_lag: float = 0.0):
    """(t, e_max(t)): the largest |γ_t − γ_i| over the fleet after the target's rate steps
    from 1 to 1 + ``step`` at t = 0, in the linear model (exact discretization at ``dt``).
    With ``feedforward`` the fed-forward rate is the estimate, modelled as the true rate
    through a first-order lag of ``rate_lag`` seconds (0: seen at once)."""
    from scipy.linalg import expm

    leaders = [int(i) for i in leaders]
    A, B, c, names = loop_matrices(gains, adjacency, leaders, law)
    n, nv = A.shape[0], int(np.asarray(adjacency).shape[0])
    B = np.column_stack([B, c])  # the constant as a third input held at 1
    E = expm(np.block([[A, B], [np.zeros((3, n + 3))]]) * dt)
    Ad, Bd = E[:n, :n], E[:n, n:]
    x = np.zeros(n)
    x[nv:2 * nv] = 1.0  # γ̇ = 1
    x[2 * nv:3 * nv - len(leaders)] = 1.0  # the followers' χ = 1
    x[[k for k, name in enumerate(names) if name.startswith("pace[")]] = 1.0  # filtered pace
    steps = int(round(t_end / dt))
    t = np.arange(steps + 1) * dt
    out = np.empty(steps + 1)
    r_hat, gamma_t, rate = 1.0, 0.0, 1.0 + step
    for k in range(steps + 1):
        out[k] = np.max(np.abs(gamma_t - x[:nv]))
        f = r_hat if law == "feedforward" else 1.0
        x = Ad @ x + Bd @ np.array([gamma_t, f, 1.0])
        gamma_t += rate * dt
        r_hat += (rate - r_hat) * (1.0 if rate_lag <= 0 else min(1.0, dt / rate_lag))
    return t, out


def damped_integral_gain(gains, adjacency, leaders, law: str = "rate_limited",
                         zeta: float = 0.25, halvings: int = 8) -> float:
    """The largest k_i of k_i·2^−j (j = 0 … ``halvings``) whose linearized loop is stable with
    damping ≥ ``zeta`` (k_p as given); the last one tried when none is. A rule for a fleet
    whose gains nobody chose (a generated mission), from this analysis alone."""
    ki = float(gains.ki)
    for _ in range(halvings + 1):
        r = analyse(dataclasses.replace(gains, ki=ki), adjacency, leaders, law)
        if r.stable and r.damping >= zeta:
            return ki
        ki *= 0.5
    return ki
