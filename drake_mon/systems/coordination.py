"""The coordination agent block: one vehicle's time-coordination law (Eq. 13, matrix form 14).

Leaders (i ≤ n_l in the paper's numbering):

    γ̈_i = −b (γ̇_i − γ̇_d) − a Σ_{j∈N_i(t)} (γ_i − γ_j)

Followers, with the integral state χ_I,i that stands in for the pace γ̇_d they do not know:

    γ̈_i = −b (γ̇_i − χ_I,i) − a Σ_{j∈N_i(t)} (γ_i − γ_j),     χ̇_I,i = −k Σ_{j∈N_i(t)} (γ_i − γ_j)

with γ_i(0) given by the scenario (0 in the paper), γ̇_i(0) = 1, χ_I,i(0) = 1.

What vehicle i hears enters as the input ``messages`` = [d_i, Σ_{j∈N_i} γ_j(t_k),
Σ_{j∈N_i} γ̇_j(t_k), t_k]: at each network update t_k the Network delivers, without delay
(assumption 2), the virtual times and paces its neighbours sent, summed, and their number
d_i = |N_i(t_k)|. Between updates the agent dead-reckons each neighbour at the pace it sent,
γ̂_j(t) = γ_j(t_k) + γ̇_j(t_k)(t − t_k), so

    Σ_{j∈N_i} (γ_i − γ_j)  ≈  d_i γ_i(t) − Σ_j γ_j(t_k) − (t − t_k) Σ_j γ̇_j(t_k),

exact at t = t_k and off by at most d_i γ̈_max (t − t_k)²/2 in between (5·10⁻⁴ s per
neighbour at 10 Hz with γ̈_max = 0.1): Eq. 13 is the limit of a fast network. Four inputs per
agent, whatever the fleet size, keep the law O(1) per vehicle (an agent reading all n virtual
times costs O(n) per evaluation, O(n²) for the fleet). Leaders also take ``gamma_dot_d`` from
their PacePI. Outputs: ``gamma``, ``gamma_dot`` and for followers ``chi_I`` — state only, so
the block has no direct feedthrough and the network loop has no algebraic loop (γ̈_i is the
derivative of the ``gamma_dot`` state; the metrics take it from the log). The law is symbolic,
so the same block gives the verification code its dynamics (``block.dynamics`` over
``block.state_variables`` and ``block.input_variables``; :func:`continuous_coupling` gives the
substitution that turns ``messages`` into the continuous-time Eq. 13 for a fixed graph).
"""

from __future__ import annotations

from pydrake.symbolic import Variable

from drake_mon.systems.block import SymbolicBlock, variables


def neighbour_disagreement(gamma, messages, t):
    """Σ_{j∈N_i}(γ_i − γ_j) as vehicle i forms it from its last messages (see above)."""
    count, gamma_sum, gamma_dot_sum, t_k = messages
    return count * gamma - gamma_sum - gamma_dot_sum * (t - t_k)


def coordination_law(gamma, gamma_dot, pace, disagreement, a, b, k=None):
    """(γ̈_i, χ̇_I,i) of Eq. 13 for any scalar type.

    ``pace`` is γ̇_d for a leader, χ_I,i for a follower; ``disagreement`` is
    Σ_{j∈N_i}(γ_i − γ_j); ``k`` is None for a leader (no integral state), the gain otherwise.
    """
    gamma_ddot = -b * (gamma_dot - pace) - a * disagreement
    chi_dot = None if k is None else -k * disagreement
    return gamma_ddot, chi_dot


def continuous_coupling(agent, adjacency_row, gamma_all, gamma_dot_all, t):
    """The substitution {messages ↦ what a fixed graph delivers at t_k = t} for ``agent``.

    Returns a dict Variable → Expression that turns the agent's dynamics into Eq. 13 with
    continuous γ_j (d_i = Σ_j a_ij, Σ_j a_ij γ_j, Σ_j a_ij γ̇_j, t_k = t).
    """
    m = agent.input_variables["messages"]
    row = [float(a) for a in adjacency_row]
    values = [sum(row), sum(r * g for r, g in zip(row, gamma_all)),
              sum(r * g for r, g in zip(row, gamma_dot_all)), t]
    return {m[j]: values[j] for j in range(4)}


class CoordinationAgent(SymbolicBlock):
    """Eq. 13 for vehicle ``index``, a leader or a follower.

    State: leaders [γ_i, γ̇_i]; followers [γ_i, γ̇_i, χ_I,i]. Gains a [1/s²], b [1/s], k [1/s²].
    Inputs ``messages`` (4), leaders also ``gamma_dot_d`` (1).
    """

    def __init__(self, name: str, index: int, leader: bool, a: float, b: float, k: float):
        self.index, self.leader = index, leader
        t = Variable(name + "/t")
        messages = variables(name + "/messages", 4)
        if leader:
            x = variables(name + "/x", 2)
            pace = variables(name + "/gamma_dot_d", 1)
            e = neighbour_disagreement(x[0], messages, t)
            gamma_ddot, _ = coordination_law(x[0], x[1], pace[0], e, a, b)
            inputs = {"messages": messages, "gamma_dot_d": pace}
            outputs = {"gamma": [x[0]], "gamma_dot": [x[1]]}
            dynamics = [x[1], gamma_ddot]
        else:
            x = variables(name + "/x", 3)
            e = neighbour_disagreement(x[0], messages, t)
            gamma_ddot, chi_dot = coordination_law(x[0], x[1], x[2], e, a, b, k)
            inputs = {"messages": messages}
            outputs = {"gamma": [x[0]], "gamma_dot": [x[1]], "chi_I": [x[2]]}
            dynamics = [x[1], gamma_ddot, chi_dot]
        super().__init__(name, inputs=inputs, outputs=outputs, state=x, dynamics=dynamics,
                         time=t)

    def initial_state(self, gamma0: float = 0.0):
        """γ_i(0) = gamma0, γ̇_i(0) = 1, χ_I,i(0) = 1 (Eq. 13)."""
        return [gamma0, 1.0] if self.leader else [gamma0, 1.0, 1.0]


class NominalTiming(SymbolicBlock):
    """γ_i(t) = t: the vehicle flies its plan's nominal timing (the ablation of Fig. 6).

    Same outputs as a leader's CoordinationAgent: ``gamma`` = t, ``gamma_dot`` = 1.
    """

    def __init__(self, name: str):
        self.leader = True
        x = variables(name + "/x", 1)
        super().__init__(name, inputs={}, outputs={"gamma": [x[0]], "gamma_dot": [1.0]},
                         state=x, dynamics=[1.0])

    def initial_state(self, gamma0: float = 0.0):
        return [gamma0]
