"""The plans beyond t_f judged on a run's log: could the vehicles fly the plans' straight
continuation as far as the run took them (speed against the vehicle limits, separation
against d_safe)."""

from __future__ import annotations

import numpy as np


def beyond_t_f(log, plan, scenario) -> dict:
    """Whether the vehicles could fly the plans' continuation beyond t_f as far as the run
    took them, γ ∈ [t_f, max_i γ_i(t_end)].

    The continuation of vehicle i is p_i(γ) = p_i(t_f) + p_i'(t_f)(γ − t_f): straight (ω = 0),
    at the reference speed v_r = γ̇_i ‖p_i'(t_f)‖ at the pace γ̇_i flown. ``speed``: v_r over
    the log samples with γ_i > t_f against [v_min, v_max] (the tracker saturates its command
    there, so a v_r outside cannot be followed; in a steady wind w, the airspeed
    ‖γ̇_i p_i'(t_f) − w‖); ``separation``: the least distance
    ‖p_i(γ) − p_j(γ)‖ between the continuations over the interval against d_safe (in closed
    form: each difference is linear in γ). ``flown`` is False when no virtual time passed
    t_f; then nothing is checked and ``holds`` is True.
    """
    t_f = float(plan.t_f)
    gamma_max = float(np.max(log.gamma[-1]))
    out = {"flown": gamma_max > t_f, "gamma_max": gamma_max, "t_f": t_f, "holds": True,
           "speed": None, "separation": None}
    if not out["flown"]:
        return out
    names = scenario.names
    p = plan.evaluate([t_f], 0)[:, 0]
    v = plan.evaluate([t_f], 1)[:, 0]
    lim = scenario.limits
    beyond = log.gamma > t_f
    wind = getattr(scenario, "wind", None)
    if wind is None or wind.steady() == (0.0, 0.0):
        v_r = np.where(beyond, log.gamma_dot * np.linalg.norm(v, axis=1), np.nan)
    else:  # in a steady wind w the limits bound the airspeed ‖γ̇ p' − w‖
        air = log.gamma_dot[..., None] * v[None] - np.asarray(wind.steady(), float)
        v_r = np.where(beyond, np.linalg.norm(air, axis=-1), np.nan)
    k_lo, i_lo = np.unravel_index(np.nanargmin(v_r), v_r.shape)
    k_hi, i_hi = np.unravel_index(np.nanargmax(v_r), v_r.shape)
    low, high = float(v_r[k_lo, i_lo]), float(v_r[k_hi, i_hi])
    speed = {"holds": bool(low >= lim.v_min and high <= lim.v_max),
             "min": low, "min_vehicle": names[i_lo], "min_time": float(log.t[k_lo]),
             "max": high, "max_vehicle": names[i_hi], "max_time": float(log.t[k_hi]),
             "v_min": float(lim.v_min), "v_max": float(lim.v_max)}
    span = gamma_max - t_f
    worst = (np.inf, None, t_f)
    for i in range(plan.n):
        for j in range(i + 1, plan.n):
            d0, dv = p[i] - p[j], v[i] - v[j]
            s = float(np.clip(-(d0 @ dv) / max(dv @ dv, 1e-300), 0.0, span))
            d = float(np.linalg.norm(d0 + s * dv))
            if d < worst[0]:
                worst = (d, [names[i], names[j]], t_f + s)
    separation = {"holds": bool(worst[0] >= scenario.d_safe), "worst": worst[0],
                  "pair": worst[1], "gamma": worst[2], "limit": float(scenario.d_safe)}
    out.update(holds=speed["holds"] and separation["holds"], speed=speed,
               separation=separation)
    return out


def beyond_t_f_phrase(check: dict) -> str:
    """What the verdict says when :func:`beyond_t_f` fails ("" when it holds or was not
    checked)."""
    if check["holds"] is not False:
        return ""
    parts = []
    s = check["speed"]
    if s["min"] < s["v_min"]:
        parts.append(f"{s['min_vehicle']} would fly at {s['min']:.3g} m/s < v_min = "
                     f"{s['v_min']:g} m/s at t = {s['min_time']:.1f} s")
    if s["max"] > s["v_max"]:
        parts.append(f"{s['max_vehicle']} would fly at {s['max']:.3g} m/s > v_max = "
                     f"{s['v_max']:g} m/s at t = {s['max_time']:.1f} s")
    sep = check["separation"]
    if not sep["holds"]:
        parts.append(f"{sep['pair'][0]}–{sep['pair'][1]} planned {sep['worst']:.3f} m apart "
                     f"< d_safe = {sep['limit']:g} m at γ = {sep['gamma']:.1f} s")
    return (f"beyond t_f = {check['t_f']:g} s (to γ = {check['gamma_max']:.1f} s) the plans "
            "cannot be flown: " + ", ".join(parts))
