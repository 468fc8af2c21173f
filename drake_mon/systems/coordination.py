"""The coordination agent block: one vehicle's time-coordination law (Eq. 13, matrix form 14).

Leaders (i ≤ n_l in the paper's numbering):

    γ̈_i = −b (γ̇_i − γ̇_d) − a Σ_{j∈N_i(t)} (γ_i − γ_j)

Followers, with the integral state χ_I,i that stands in for the pace γ̇_d they do not know:

    γ̈_i = −b (γ̇_i − χ_I,i) − a Σ_{j∈N_i(t)} (γ_i − γ_j),     χ̇_I,i = −k Σ_{j∈N_i(t)} (γ_i − γ_j)

with γ_i(0) given by the scenario (0 in the paper), γ̇_i(0) = 1, χ_I,i(0) = 1.

The neighbour set N_i(t) enters as the input ``links`` (n entries, 1 where vehicle i heard
vehicle j in the last network update, 0 elsewhere; the own entry is ignored) together with
``gamma_all`` (n entries, the fleet's virtual times; no delay, assumption 2 of the paper).
Leaders also take ``gamma_dot_d`` from their PacePI. Outputs: ``gamma``, ``gamma_dot`` and for
followers ``chi_I`` — state only, so the block has no direct feedthrough and the γ bus that
feeds every agent makes no algebraic loop (γ̈_i is the derivative of the ``gamma_dot`` state;
the metrics take it from the log). The law is symbolic, so the same block gives the verification code its dynamics
(``block.dynamics`` over ``block.state_variables`` and ``block.input_variables``).
"""

from __future__ import annotations

from drake_mon.systems.block import SymbolicBlock, variables


def coordination_law(gamma, gamma_dot, pace, links, gamma_all, own_index, a, b, k=None):
    """(γ̈_i, χ̇_I,i) of Eq. 13 for any scalar type.

    ``pace`` is γ̇_d for a leader, χ_I,i for a follower; ``k`` is None for a leader (no
    integral state) and the follower gain otherwise.
    """
    coupling = sum(links[j] * (gamma - gamma_all[j])
                   for j in range(len(gamma_all)) if j != own_index)
    gamma_ddot = -b * (gamma_dot - pace) - a * coupling
    chi_dot = None if k is None else -k * coupling
    return gamma_ddot, chi_dot


class CoordinationAgent(SymbolicBlock):
    """Eq. 13 for vehicle ``index`` of ``n``, a leader or a follower.

    State: leaders [γ_i, γ̇_i]; followers [γ_i, γ̇_i, χ_I,i]. Gains a [1/s²], b [1/s], k [1/s²].
    """

    def __init__(self, name: str, index: int, n: int, leader: bool, a: float, b: float,
                 k: float):
        self.index, self.n, self.leader = index, n, leader
        links = variables(name + "/links", n)
        gamma_all = variables(name + "/gamma_all", n)
        if leader:
            x = variables(name + "/x", 2)
            pace = variables(name + "/gamma_dot_d", 1)
            gamma_ddot, _ = coordination_law(x[0], x[1], pace[0], links, gamma_all, index,
                                             a, b)
            inputs = {"links": links, "gamma_all": gamma_all, "gamma_dot_d": pace}
            outputs = {"gamma": [x[0]], "gamma_dot": [x[1]]}
            dynamics = [x[1], gamma_ddot]
        else:
            x = variables(name + "/x", 3)
            gamma_ddot, chi_dot = coordination_law(x[0], x[1], x[2], links, gamma_all, index,
                                                   a, b, k)
            inputs = {"links": links, "gamma_all": gamma_all}
            outputs = {"gamma": [x[0]], "gamma_dot": [x[1]], "chi_I": [x[2]]}
            dynamics = [x[1], gamma_ddot, chi_dot]
        super().__init__(name, inputs=inputs, outputs=outputs, state=x, dynamics=dynamics)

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
