"""The warp block: the target's virtual time seen through the warp of the plan in force, in C++
(a :class:`~drake_mon.systems.block.SymbolicBlock` evaluating :mod:`drake_mon.replanning.warp`)."""

from __future__ import annotations

from pydrake.symbolic import Variable, max as sym_max

from drake_mon.replanning.warp import blend_fade, warp_fleet_time, warp_target_time
from drake_mon.systems.block import SymbolicBlock, variables


def warp_law_block(name: str, n: int, n_l: int, blend: float = 0.0) -> SymbolicBlock:
    """The warp in C++ (a SymbolicBlock). In ``gamma_t_sample`` (3 n_l: the leaders'
    [γ̂_k, r̂_k, t_k]), ``warp`` ([γ_0, T_0, 1/r]), ``gamma`` (n) and, with ``blend`` > 0,
    ``pace_offset`` ([δ_1 … δ_nl, t_s]); out ``gamma_t_sample`` (3 n_l: the samples in the
    fleet's virtual time, [γ_0 + (γ̂_k − T_0)/r + δ_ℓ b(t), r̂_k/r, t_k], for the pace law) and
    ``target_time`` (n: τ_i = T_0 + r(γ_i − γ_0)).

    b(t) = max(0, 1 − (t − t_s)/blend) fades out, over ``blend`` seconds after the switch at
    t_s, the jump δ_ℓ that the new warp makes in what leader ℓ's pace law sees (the Replanner
    sets δ_ℓ = old view − new view at the switch): the pace law's error is continuous across a
    switch and γ̇_d ramps instead of stepping. The plan and τ_i switch at once."""
    t = Variable(name + "/t")
    sample = variables(name + "/gamma_t_sample", 3 * n_l)
    warp = variables(name + "/warp", 3)
    gamma = variables(name + "/gamma", n)
    g0, T0, inv_r = warp
    inputs = {"gamma_t_sample": sample, "warp": warp, "gamma": gamma}
    if blend > 0:
        offset = variables(name + "/pace_offset", n_l + 1)
        fade = blend_fade(t, offset[n_l], blend, sym_max)
        inputs["pace_offset"] = offset
    mapped = []
    for j in range(n_l):
        g, r, t_k = sample[3 * j:3 * j + 3]
        seen = warp_fleet_time(g, g0, T0, inv_r)
        if blend > 0:
            seen = seen + offset[j] * fade
        mapped += [seen, r * inv_r, t_k + 0.0 * g]
    tau = [warp_target_time(g, g0, T0, inv_r) for g in gamma]
    return SymbolicBlock(name, inputs=inputs,
                         outputs={"gamma_t_sample": mapped, "target_time": tau},
                         time=t if blend > 0 else None)
