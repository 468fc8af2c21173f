"""A plan made without the optimizer: for testing and benchmarking the online systems alone.

Each vehicle follows the target's nominal path at a lateral offset (a least-squares fit of
piecewise Bézier segments, C⁰ at the joints), so the systems can be tested without IPOPT.
"""

import numpy as np

from drake_mon import bernstein
from drake_mon.path import TargetModel
from drake_mon.planning.plan import Plan


def offset_path_plan(scenario, offsets=None, degree=7, segments=6):
    model = TargetModel(scenario.target)
    n = scenario.n
    offsets = np.arange(n) * 3.0 if offsets is None else np.asarray(offsets, float)
    breaks = np.linspace(0.0, scenario.t_f, segments + 1)
    tau = np.linspace(0.0, 1.0, 60)
    B = bernstein.basis_matrix(degree, tuple(tau))
    cps = np.zeros((n, segments, degree + 1, 2))
    for k in range(segments):
        t = breaks[k] + tau * (breaks[k + 1] - breaks[k])
        s = model.nominal_abscissa(t)
        pos = model.path.position(s)
        th = model.path.heading(s)
        normal = np.stack([-np.sin(th), np.cos(th)], axis=-1)
        for i in range(n):
            pts = pos + offsets[i] * normal
            cps[i, k] = np.linalg.lstsq(B, pts, rcond=None)[0]
    # Glue the joints (C⁰) so the curve is continuous.
    for k in range(1, segments):
        mid = 0.5 * (cps[:, k - 1, -1] + cps[:, k, 0])
        cps[:, k - 1, -1] = mid
        cps[:, k, 0] = mid
    times = np.array(scenario.intercept_times())
    return Plan(control_points=cps, segment_breaks=breaks, t_f=scenario.t_f,
                intercept_times=times, intercept_headings=np.array(scenario.intercept_headings()),
                target_at_intercepts=model.nominal_position(times),
                v_min=scenario.limits.v_min, v_max=scenario.limits.v_max,
                omega_max=scenario.limits.omega_max, d_safe=scenario.d_safe,
                epsilon=scenario.planner.epsilon)
