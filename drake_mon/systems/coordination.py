"""The time-coordination block: the fleet's time-coordination law (Eq. 13, matrix form 14).

Leaders (i ≤ n_l in the paper's numbering):

    γ̈_i = −b (γ̇_i − γ̇_d) − a Σ_{j∈N_i(t)} (γ_i − γ_j)

Followers, with the integral state χ_I,i that stands in for the pace γ̇_d they do not know:

    γ̈_i = −b (γ̇_i − χ_I,i) − a Σ_{j∈N_i(t)} (γ_i − γ_j),     χ̇_I,i = −k Σ_{j∈N_i(t)} (γ_i − γ_j)

with γ_i(0) given by the scenario (0 in the paper), γ̇_i(0) = 1, χ_I,i(0) = 1. In matrix form
(Eq. 14) Σ_{j∈N_i}(γ_i − γ_j) is row i of L(t)γ; one system holds the whole fleet, as the
paper writes it: per evaluation it costs a few operations per vehicle, where n agent systems
would each cost Drake's per-system overhead, which grows with the Diagram
(benchmarks/RESULTS.md, "Simulation").

What the vehicles hear enters as the input ``messages`` = [S (n), R (n), d (n), t_k]: at
each network update t_k vehicle i receives from its working links the sum of its neighbours'
virtual times S_i = Σ_{j∈N_i} γ_j(t_k), of their paces R_i = Σ_j γ̇_j(t_k), and their number
d_i = |N_i(t_k)|; between updates it dead-reckons each neighbour at the pace it sent,
γ̂_j(t) = γ_j(t_k) + γ̇_j(t_k)(t − t_k), so

    Σ_{j∈N_i} (γ_i − γ_j)  ≈  d_i γ_i(t) − S_i − (t − t_k) R_i                    (sampled)

exact at t = t_k and off by at most d_i max|γ̈| (t − t_k)²/2 in between. With continuous
delivery (``network.delivery: continuous``) the network hands over the neighbours' current
virtual times, S_i = Σ_j a_ij(t) γ_j(t), with R = 0: the term is then exactly row i of
L(t)γ, Eq. 13/14 with L(t) piecewise constant between network updates. The leaders take
``gamma_dot_d`` (n_l, in leader order) from their PacePI. Outputs ``gamma``, ``gamma_dot``
(n) and ``chi_I`` (the followers', in follower order) — state only, so the block has no
direct feedthrough and the network loop has no algebraic loop.

A **hand-over** of the leader's role (:func:`drake_mon.scenario.faults.handover_plan`: every leader's sensor lost, a follower with a sensor takes over) is a role
input r ∈ {0, 1} per hand-over (ℓ, a, b), replayed: leader a flies pace (1 − r) γ̇_d,ℓ + r χ_a
and follower b r γ̇_d,ℓ + (1 − r) χ_b, with χ̇_b = −(1 − r) k Σ_j(γ_b − γ_j) and a's own
integral state χ̇_a = (1 − r) b (γ̇_d,ℓ − χ_a) − r k Σ_j(γ_a − γ_j): while a leads, χ_a follows
its pace (at rate b, chosen), so that a demoted leader starts as a follower at the pace it
flew. A chain — b later hands the role of ℓ on to b' — demotes b the same way (its pace
blends from the one it flew into its own integral state). Input ``role`` (one per
hand-over); each hand-over's χ_a is appended to the state (not output).

The law is symbolic, so the same block gives the verification code its dynamics
(``block.dynamics`` over ``block.state_variables`` and ``block.input_variables``;
:func:`continuous_coupling` gives the substitution for a fixed graph).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Variable

from drake_mon.systems.block import SymbolicBlock, variables


def neighbour_disagreement(gamma, gamma_sum, gamma_dot_sum, count, t_k, t):
    """Σ_{j∈N_i}(γ_i − γ_j) as vehicle i forms it from its last messages (module docstring).

    Args:
        gamma: γ_i(t) [s].
        gamma_sum: S_i, the sum of the neighbours' γ_j(t_k) [s].
        gamma_dot_sum: R_i, the sum of their γ̇_j(t_k) [–].
        count: d_i, the number of neighbours.
        t_k: the time of the last network update [s].
        t: the time [s].

    Returns:
        The disagreement [s] (any scalar or array type).
    """
    return count * gamma - gamma_sum - gamma_dot_sum * (t - t_k)


def coordination_law(gamma, gamma_dot, pace, disagreement, gains, follower=True):
    """(γ̈_i, χ̇_I,i) of Eq. 13 for any scalar type (symbolic, float, numpy arrays).

    Args:
        gamma: γ_i [s].
        gamma_dot: γ̇_i [–].
        pace: γ̇_d for a leader, χ_I,i for a follower [–].
        disagreement: Σ_{j∈N_i}(γ_i − γ_j) [s].
        gains: the coordination gains, a :class:`~drake_mon.scenario.CoordinationConfig`
            (a [1/s²], b [1/s], k [1/s²]); the law reads its fields by name.
        follower: False for a leader (no integral state).

    Returns:
        tuple: (γ̈_i [1/s], χ̇_I,i [1/s] or None for a leader).
    """
    gamma_ddot = -gains.b * (gamma_dot - pace) - gains.a * disagreement
    chi_dot = -gains.k * disagreement if follower else None
    return gamma_ddot, chi_dot


def message_layout(n: int) -> dict:
    """Where S, R, d and t_k lie in the ``messages`` vector of an n-vehicle fleet.

    Args:
        n: the number of vehicles.

    Returns:
        dict: name -> slice.
    """
    return {"gamma_sum": slice(0, n), "gamma_dot_sum": slice(n, 2 * n),
            "count": slice(2 * n, 3 * n), "t_k": slice(3 * n, 3 * n + 1)}


class TimeCoordination(SymbolicBlock):
    """Eq. 13/14 for a fleet of ``n`` vehicles with 0-based ``leaders``.

    State [γ (n), γ̇ (n), χ_I (followers)]. Inputs ``messages`` (3n + 1), ``gamma_dot_d``
    (n_l) and, with ``pace_law: feedforward`` (and followers), ``rate_offset`` (1: the
    fleet's estimated rate of the target − 1, added to each follower's pace χ_I,i).

    Args:
        name: the system's name.
        n: the number of vehicles.
        leaders: 0-based indices of the leaders.
        config: the coordination gains (``scenario.coordination``, a
            :class:`~drake_mon.scenario.CoordinationConfig`), read by :func:`coordination_law`.
    """

    def __init__(self, name: str, n: int, leaders, config, handovers=()):
        self.config = config
        self.handovers = [(int(c), int(a), int(b)) for c, a, b in handovers]
        self.n = int(n)
        self.leaders = sorted(int(i) for i in leaders)
        self.followers = [i for i in range(self.n) if i not in self.leaders]
        t = Variable(name + "/t")
        gamma = variables(name + "/gamma", self.n)
        gamma_dot = variables(name + "/gamma_dot", self.n)
        chi = variables(name + "/chi_I", len(self.followers))
        messages = variables(name + "/messages", 3 * self.n + 1)
        pace_in = variables(name + "/gamma_dot_d", len(self.leaders))
        lay = message_layout(self.n)
        S, R = messages[lay["gamma_sum"]], messages[lay["gamma_dot_sum"]]
        d, t_k = messages[lay["count"]], messages[lay["t_k"]][0]
        self.feedforward = (config.pace_law == "feedforward"
                            and bool(self.followers) and bool(self.leaders))
        offset = variables(name + "/rate_offset", 1) if self.feedforward else None
        pace = {i: pace_in[j] for j, i in enumerate(self.leaders)}
        pace.update({i: chi[j] + offset[0] if self.feedforward else chi[j]
                     for j, i in enumerate(self.followers)})
        role = variables(name + "/role", len(self.handovers))
        demoted = variables(name + "/chi_I_demoted", len(self.handovers))
        handed = {}
        for h, (c, a, b) in enumerate(self.handovers):
            r, d_c = role[h], pace_in[c]
            handed[b] = (r, chi[self.followers.index(b)])
            demoted_pace = demoted[h] + offset[0] if self.feedforward else demoted[h]
            pace[a] = (1.0 - r) * (d_c if a in self.leaders else pace[a]) + r * demoted_pace
            pace[b] = r * d_c + (1.0 - r) * pace[b]
        gamma_ddot, chi_dot, extra = [], [], []
        for i in range(self.n):
            e = neighbour_disagreement(gamma[i], S[i], R[i], d[i], t_k, t)
            follower = i not in self.leaders
            g2, c1 = coordination_law(gamma[i], gamma_dot[i], pace[i], e, config, follower)
            gamma_ddot.append(g2)
            if follower:
                chi_dot.append(c1 if i not in handed else (1.0 - handed[i][0]) * c1)
        for h, (c, a, b) in enumerate(self.handovers):
            e = neighbour_disagreement(gamma[a], S[a], R[a], d[a], t_k, t)
            extra.append((1.0 - role[h]) * config.b * (pace_in[c] - demoted[h])
                         - role[h] * config.k * e)
        outputs = {"gamma": gamma, "gamma_dot": gamma_dot}
        if self.followers:
            outputs["chi_I"] = chi
        inputs = {"messages": messages}
        if self.leaders:
            inputs["gamma_dot_d"] = pace_in
        if self.feedforward:
            inputs["rate_offset"] = offset
        if self.handovers:
            inputs["role"] = role
        super().__init__(name, inputs=inputs, outputs=outputs,
                         state=np.concatenate([gamma, gamma_dot, chi, demoted]),
                         dynamics=list(gamma_dot) + gamma_ddot + chi_dot + extra, time=t)
        self.gamma, self.gamma_dot, self.chi = gamma, gamma_dot, chi

    def initial_state(self, gamma0):
        """The initial state of Eq. 13: γ_i(0) = gamma0[i], γ̇_i(0) = 1, χ_I,i(0) = 1.

        Args:
            gamma0: (n,) initial virtual times [s].

        Returns:
            np.ndarray: the state [γ, γ̇, χ_I].
        """
        handed = len(getattr(self, "handovers", ()))  # (the vectorized block has none)
        return np.concatenate([np.asarray(gamma0, float), np.ones(self.n),
                               np.ones(len(self.followers) + handed)])


def continuous_coupling(block: TimeCoordination, adjacency) -> dict:
    """The substitution {messages ↦ what continuous delivery over a fixed graph delivers}:
    S = Aγ, R = 0, d = A1, t_k = t, which turns the block's dynamics into Eq. 13/14 with the
    neighbours' current γ_j.

    Args:
        block: the TimeCoordination.
        adjacency: (n, n) the graph's adjacency.

    Returns:
        dict: Variable -> Expression.
    """
    A = np.asarray(adjacency, float)
    m = block.input_variables["messages"]
    lay = message_layout(block.n)
    subs = {}
    for i in range(block.n):
        subs[m[lay["gamma_sum"]][i]] = sum((A[i, j] * block.gamma[j] for j in range(block.n)
                                            if A[i, j] != 0.0), 0.0 * block.gamma[i])
        subs[m[lay["gamma_dot_sum"]][i]] = 0.0 * block.gamma[i]
        subs[m[lay["count"]][i]] = float(A[i].sum()) + 0.0 * block.gamma[i]
    subs[m[lay["t_k"]][0]] = block.time_variable + 0.0
    return subs


class NominalTiming(SymbolicBlock):
    """γ_i(t) = γ_i(0) + t for n vehicles: each flies its plan's nominal timing (the ablation
    of Fig. 6). Outputs ``gamma`` (n) and ``gamma_dot`` = 1 (n), like TimeCoordination."""

    def __init__(self, name: str, n: int):
        self.n = int(n)
        self.leaders, self.followers = list(range(self.n)), []
        x = variables(name + "/gamma", self.n)
        super().__init__(name, inputs={},
                         outputs={"gamma": x, "gamma_dot": [1.0] * self.n},
                         state=x, dynamics=[1.0] * self.n)

    def initial_state(self, gamma0):
        return np.asarray(gamma0, float)
