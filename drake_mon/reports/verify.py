"""``drake-mon verify``: the paper's guarantees for a scenario, as one report.

:func:`verify` runs, in order:

1. the PE condition (9) for the scenario's graph process (:mod:`drake_mon.analysis.graphs`):
   for a fixed schedule μ(T) exactly; for a random process or dropouts, μ of the expected
   Laplacian and the worst case over ``samples`` seeded sample paths of the mission's Network
   on [0, t_f]; the smallest T with μ > 0, and the T that maximizes Theorem 1's γ̄_λ;
2. Theorem 1 (:mod:`drake_mon.analysis.theorem1`) with the scenario's gains and with the
   proof's own gains;
3. the certificates (:mod:`drake_mon.analysis.certificates`, :mod:`drake_mon.analysis.sos`)
   on the error dynamics read from the mission's coordination blocks
   (:mod:`drake_mon.analysis.error_dynamics`): a common quadratic Lyapunov function (all
   graphs connected), a periodic P(t) (a periodic schedule with disconnected graphs), or
   mean-square stability (an i.i.d. process with few enough links to enumerate its graphs);
   the exact Floquet or mean-square rate as a cross-check; the tracker's SOS decrease and the
   ISS-type SOS inequality;
4. a simulated run (``drake_mon.mission.simulate``) with the bound (21) drawn over ‖x_TC(t)‖;
5. the delay margin of the schedule's graphs (:mod:`drake_mon.analysis.delay`);
6. per fault of the scenario (:mod:`drake_mon.analysis.faults`: a vehicle lost, a radio
   lost), the network of the vehicles left judged by (9) and the certificates.

The verdict ``stable`` is True only when something *proves* exponential stability: the exact
Floquet rate of a periodic schedule (ρ(Φ) < 1), a re-checked certificate, or the exact
mean-square rate of an i.i.d. process. When (9) holds but the closed loop is not stable, the
messages say so plainly and no rate is reported as if it were one.

The report stage: verify runs the analysis and a simulation and judges the run's log with
:mod:`drake_mon.metrics`; the report's fields are :mod:`drake_mon.reports.verify_report`'s,
its steps :mod:`drake_mon.reports.verify_steps`'s, its figures
:mod:`drake_mon.viz.verify_figures`'s.
"""

from __future__ import annotations

import time

import numpy as np

from drake_mon.analysis.delay import start_delay_analysis
from drake_mon.analysis.error_dynamics import model_for
from drake_mon.analysis.theorem1 import DISCREPANCIES
from drake_mon.reports.verify_report import VERDICTS, BoundCheck, VerifyReport
from drake_mon.reports.verify_steps import (_check_delay, _check_faults, _check_pe,
                                            _check_simulation, _check_sos, _check_stability,
                                            _check_theorem1, theorem1_messages)
from drake_mon.util import progress
from drake_mon.util.threads import one_blas_thread
from drake_mon.viz.verify_figures import (certified_decay, no_bound_text, write_delay_figure,
                                          write_figure)

__all__ = ["verify", "VerifyReport", "BoundCheck", "VERDICTS", "theorem1_messages",
           "write_figure", "write_delay_figure", "certified_decay", "no_bound_text"]


def verify(scenario, plan=None, *, samples: int = 10, solver: str = "auto",
           simulate: bool = True, log=None) -> VerifyReport:
    """The verification report of a scenario: steps 1–4 of the module docstring.

    Args:
        scenario: the Scenario.
        plan: the plan of the simulated run (default: the optimizer-free offset-path plan —
            the coordination loop does not depend on the trajectories).
        samples: seeded sample paths of a random graph process for (9).
        solver: the SDP solver of the certificates ("auto", "clarabel", "scs", "csdp").
        simulate: False skips step 4.
        log: an existing MissionLog to compare the bound with instead of simulating.

    Returns:
        VerifyReport: the findings, the verdict and the messages.
    """
    with one_blas_thread():  # small matrices: a threaded BLAS only oversubscribes
        return _verify(scenario, plan, samples, solver, simulate, log)


def _verify(scenario, plan, samples, solver, simulate, log) -> VerifyReport:
    start = time.perf_counter()
    report = VerifyReport(scenario=scenario.name, n=scenario.n,
                          n_leaders=len(scenario.leaders), paper_discrepancies=DISCREPANCIES)
    timing = report.timing_seconds

    # Quiet unless drake_mon.util.progress is configured (the command line on a terminal): the
    # step now running and how many are done (no total: a step count that others extend).
    bar = progress.Bar(None, "verify", unit="step", leave=False)

    def timed(name, step, *args):
        bar.describe(f"verify: {name}")
        t0 = time.perf_counter()
        out = step(*args)
        timing[name] = time.perf_counter() - t0
        bar.update(1)
        return out

    model = model_for(scenario)
    margins = start_delay_analysis(scenario, model.n_error, solver)  # beside the rest
    try:
        _steps(scenario, plan, samples, solver, simulate, log, model, report, timed, margins)
    finally:
        margins.cancel()
    bar.close()
    timing["total"] = time.perf_counter() - start
    return report


def _steps(scenario, plan, samples, solver, simulate, log, model, report, timed, margins):
    """The steps of :func:`verify` in order; ``margins``: the delay analysis begun."""
    pe = timed("pe", _check_pe, scenario, samples, report)
    x0_norm = float(np.linalg.norm(model.initial_error(
        [v.initial_gamma for v in scenario.vehicles])))
    th = _check_theorem1(scenario, pe, x0_norm, report)
    cr = timed("certificates", _check_stability, scenario, model, pe, th, solver, report)
    timed("sos", _check_sos, scenario, plan, model, cr, solver, report)
    timed("simulation", _check_simulation, scenario, plan, log, simulate, model, th, cr,
          x0_norm, pe, report)
    timed("delay_margin", _check_delay, margins, report)
    timed("faults", _check_faults, scenario, samples, solver, report)
