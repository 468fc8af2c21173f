"""The figures of ``drake-mon verify``, drawn from its report
(:class:`~drake_mon.reports.verify_report.VerifyReport`, read by its fields): the bound(s)
against the simulated ‖x_TC(t)‖, and the decay rate against the communication delay.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_mon.util.files import writing


def write_delay_figure(report, path) -> Path | None:
    """The decay rate against the delay: exact (rightmost root of the slowest graph) and
    certified (the common LK functional), with τ_cert, τ*, τ_cert,jump and the delay flown
    marked.

    Returns:
        Path | None: ``path``, or None without a delay margin.
    """
    dm = report.delay_margin
    if not dm or not dm.get("curve") or not dm["curve"]["tau"]:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = dm["curve"]
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(c["tau"], c["exact_rate"], "o-", label="exact (rightmost root, slowest graph)")
    ax.plot(c["tau"], c["certified_rate"], "s--", label="certified (LK functional, Wirtinger)")
    ax.axvline(dm["tau_cert"], color="tab:green", ls=":", label=f"τ_cert = {dm['tau_cert']:.3g} s")
    ax.axvline(dm["tau_star"], color="tab:red", ls=":", label=f"τ* = {dm['tau_star']:.3g} s")
    if dm.get("tau_cert_jumping"):
        ax.axvline(dm["tau_cert_jumping"], color="tab:purple", ls="-.",
                   label=f"τ_cert,jump = {dm['tau_cert_jumping']:.3g} s (a delay per link "
                   "that jumps)")
    if dm.get("delay_flown"):
        ax.axvline(dm["delay_flown"], color="0.4", ls="--",
                   label=(f"τ_max = {dm['delay_flown']:.3g} s flown (random)"
                          if dm.get("delay_distribution") else
                          f"τ = {dm['delay_flown']:.3g} s flown"))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("delay τ [s]")
    ax.set_ylabel("decay rate of ‖x_TC‖ [1/s]")
    ax.set_title(f"{report.scenario}: decay rate against communication delay")
    ax.set_xlim(left=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
              frameon=False)  # below the axes: never over a line
    fig.tight_layout()
    with writing(path):
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def certified_decay(report):
    """(κ₁, λ [1/s], kind) of the best certificate when it gives a decay rate and κ₁ but no
    κ₂ (a mean-square certificate: E‖x_TC(t)‖² ≤ κ₁²‖x_TC(0)‖²e^{−2λt} without input), the
    envelope :func:`write_figure` draws; None when the certificate's bound (21) is drawn or
    there is none."""
    sim = report.simulation
    if sim is None or sim.bound_certified is not None or report.certified_rate is None:
        return None
    best = next((c for c in report.certificates if c.get("kind") == report.certified_rate_kind
                 and c.get("rate") == report.certified_rate), None)
    if best is None or best.get("kappa1") is None:
        return None
    kind = {"mean_square": "mean square"}.get(best["kind"], best["kind"].replace("_", " "))
    return float(best["kappa1"]), float(best["rate"]), kind


def no_bound_text(report) -> str:
    """What the figure says about the bound (21) it cannot draw ("" when it draws it)."""
    sim = report.simulation
    if sim is None or sim.bound_theorem1 is not None:
        return ""
    if report.theorem1 is None:
        why = "no bound (21): Theorem 1 does not apply (μ = 0)"
    elif not report.lmi_32_feasible:
        why = "no bound: (32) infeasible for these gains"
    else:
        why = "no bound (21) drawn"
    if sim.bound_certified is not None:
        return why + "\n(the certificate's bound is drawn instead)"
    if certified_decay(report) is not None:
        return why + "\n(the certified decay rate is drawn instead)"
    return why


def write_figure(report, path) -> Path | None:
    """The bound(s) against the simulated ‖x_TC(t)‖ (log scale).

    Args:
        report: a :func:`~drake_mon.reports.verify.verify` report.
        path: the PNG to write.

    Returns:
        Path | None: ``path``, or None when the report has no simulation.
    """
    sim = report.simulation
    if sim is None:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.semilogy(sim.t, np.maximum(sim.x_tc_norm, 1e-12), label="simulated ‖x_TC(t)‖")
    if sim.bound_theorem1 is not None:
        ax.semilogy(sim.t, sim.bound_theorem1, "--",
                    label="bound (21), Theorem 1's κ₁, κ₂, λ_TC (from (32))")
    if sim.bound_certified is not None:
        ax.semilogy(sim.t, sim.bound_certified, ":",
                    label="bound with the certificate's κ₁, κ₂, λ")
    decay = certified_decay(report)
    if decay is not None:
        kappa1, rate, kind = decay
        ax.semilogy(sim.t, kappa1 * sim.x_tc0_norm_run * np.exp(-rate * sim.t), "-.",
                    color="tab:green",
                    label=(f"certified {kind} decay, λ = {rate:.3g} 1/s, κ₁ = {kappa1:.3g}:\n"
                           r"$\kappa_1\|x_{TC}(0)\|e^{-\lambda t}$ (the error without input; "
                           r"the run is driven by $\ddot\gamma_d$)"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("‖x_TC‖ [s] (35)")
    note = no_bound_text(report)
    if note:
        ax.text(0.98, 0.97, note, transform=ax.transAxes, ha="right", va="top",
                fontsize=8, bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85})
    drawn = (sim.bound_theorem1 is not None or sim.bound_certified is not None
             or decay is not None)
    ax.set_title(f"{report.scenario}: what is certified against the simulation"
                 + ("" if drawn else " (nothing certified to draw)"), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    floor = float(np.min(np.maximum(sim.x_tc_norm, 1e-12)))
    ax.set_ylim(bottom=floor / 5)  # the envelope decays out of sight, not the data
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1,
              frameon=False)
    fig.tight_layout()
    with writing(path):
        fig.savefig(path, dpi=110, metadata={"Description": note or "bound (21) drawn"})
    plt.close(fig)
    return Path(path)
