"""A campaign's summary: one row per run (``summary.csv``, ``summary.parquet``) and a figure.

Columns, in order: ``run``, ``setting``, ``seed``, one column per varied field (concrete
paths, e.g. ``vehicles[0].initial_gamma``), ``status`` ("ok" or "error"), ``verdict``,
``success``, ``worst_miss_distance`` [m] (over the intercepts that were reached),
``intercepted``, ``missed``, ``not_reached`` (how many of the run's intercepts had each
outcome: a missed intercept was reached and judged, a not-reached one never got its instant),
``t_end`` [s] (when the run ended; see :mod:`drake_mon.mission.horizon`), ``min_separation`` [m],
``x_tc_max_after_transient``, ``bound_4_violated``, ``bound_5_violated``,
``bound_5_after_transient_violated``, ``all_over_flown``, ``separation_ok``,
``coordination_error_final`` [s], ``mu_setting`` (μ(T) of condition (9) for the expected graph
process of the run's network, T = ``plot.mu_window``), ``mu_run`` (μ(T) of the graphs the run
actually had), ``plan_key``, ``error``. Rows are sorted by run; nothing in them depends on the
workers or on timing, so the same campaign gives byte-identical files.

The figure ``summary.png``: success rate, the share of runs with an intercept missed and with
one not reached, and the worst intercept miss (median, 90 % and max over the runs, reached
intercepts only) against the x parameter (``plot.x``), with μ of each setting on a second
axis.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from drake_mon.analysis.graphs import expected_signal, mu
from drake_mon.campaign.fields import expand_field, field_unit, set_field
from drake_mon.campaign.runs import grid_parameters
from drake_mon.campaign.schema import Campaign
from drake_mon.util.errors import DrakeMonError
from drake_mon.scenario import scenario_from_dict
from drake_mon.util.files import atomic_file, read_json

METRIC_COLUMNS = ("status", "verdict", "success", "worst_miss_distance", "intercepted",
                  "missed", "not_reached", "t_end", "min_separation",
                  "x_tc_max_after_transient", "bound_4_violated", "bound_5_violated",
                  "bound_5_after_transient_violated", "all_over_flown", "separation_ok",
                  "coordination_error_final", "mu_setting", "mu_run", "plan_key", "error")


def _setting_mu(scenario: dict, T: float, cache: dict):
    """μ(T) of the expected graph process of a scenario's network (verification module)."""
    key = json.dumps([scenario["network"], [v["name"] for v in scenario["vehicles"]]],
                     sort_keys=True)
    if key not in cache:
        try:
            s = scenario_from_dict(scenario)
        except DrakeMonError:  # a run whose drawn scenario is invalid (recorded as its error)
            cache[key] = None
        else:
            value = float(mu(expected_signal(s.network, s.names), T))
            cache[key] = None if math.isnan(value) else value
    return cache[key]


def param_columns(campaign: Campaign, base: dict) -> list:
    cols = []
    for p in campaign.parameters:
        cols.extend(expand_field(base, p.field, p.field, text=bool(p.choices)))
    return cols


def summary_rows(campaign: Campaign, records: list, base: dict) -> list:
    """The rows of the summary from the run records (sorted by run)."""

    params = param_columns(campaign, base)
    cache = {}
    rows = []
    for rec in sorted(records, key=lambda r: r["run"]):
        row = {"run": rec["run"], "setting": rec["setting"], "seed": rec["seed"]}
        for col in params:
            row[col] = rec["params"].get(col)
        scenario = json.loads(json.dumps(base))
        for field, value in rec["params"].items():
            set_field(scenario, field, value)
        m = rec.get("metrics") or {}
        ok = rec["status"] == "ok"
        counts = m.get("intercept_counts") or {}
        row.update({
            "status": rec["status"],
            "verdict": m.get("verdict") if ok else "error",
            "success": bool(m.get("success")) if ok else False,
            "worst_miss_distance": m.get("worst_miss_distance"),
            "intercepted": counts.get("intercepted"),
            "missed": counts.get("missed"),
            "not_reached": counts.get("not reached"),
            "t_end": (m.get("horizon") or {}).get("t_end"),
            "min_separation": m.get("min_separation"),
            "x_tc_max_after_transient": m.get("x_tc_max_after_transient"),
            "bound_4_violated": (m.get("bound_4") or {}).get("violated") if ok else None,
            "bound_5_violated": (m.get("bound_5") or {}).get("violated") if ok else None,
            "bound_5_after_transient_violated":
                (m.get("bound_5_after_transient") or {}).get("violated") if ok else None,
            "all_over_flown": m.get("all_over_flown"),
            "separation_ok": m.get("separation_ok"),
            "coordination_error_final": m.get("coordination_error_final"),
            "mu_setting": (_setting_mu(scenario, campaign.plot.mu_window, cache)
                           if campaign.coordination else None),
            "mu_run": rec.get("mu_run"),
            "plan_key": rec.get("plan_key"),
            "error": rec.get("error", ""),
        })
        rows.append(row)
    return rows


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # shortest round-trip form: the CSV is exact
    return value


def write_summary(campaign: Campaign, rows: list, out_dir) -> Path:
    """Writes DIR/summary.csv, DIR/summary.parquet (when pyarrow is installed) and
    DIR/summary.png; returns the path of the CSV. All written atomically
    (:func:`drake_mon.util.files.atomic_file`)."""
    out_dir = Path(out_dir)
    columns = list(rows[0].keys()) if rows else ["run", "setting", "seed",
                                                 *METRIC_COLUMNS]
    path = out_dir / "summary.csv"
    with atomic_file(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row[c]) for c in columns])
    _write_parquet(rows, columns, out_dir / "summary.parquet")
    if rows:
        plot_summary(campaign, rows, out_dir / "summary.png")
    return path


def _write_parquet(rows, columns, path: Path):
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    data = {c: [row[c] for row in rows] for c in columns}
    with atomic_file(path) as tmp:
        pq.write_table(pa.table(data), tmp)
    return path


def read_summary(path) -> list:
    """The rows of a summary.csv as dicts of strings (for tests and quick looks)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ----------------------------------------------------------------------------------------
# The figure
# ----------------------------------------------------------------------------------------
def x_parameter(campaign: Campaign):
    """The ParameterSpec on the figure's x axis (None when nothing is varied)."""
    if campaign.plot.x:
        return next(p for p in campaign.parameters if p.field == campaign.plot.x)
    grids = grid_parameters(campaign)
    if grids:
        return grids[0]
    return campaign.parameters[0] if campaign.parameters else None


def _x_values(spec, rows):
    """The x value of each row: the field's value (the first vehicle's for ``[*]``)."""
    cols = [c for c in rows[0] if c == spec.field or _matches(spec.field, c)]
    return np.array([row[cols[0]] if cols and row[cols[0]] is not None else np.nan
                     for row in rows], float)


def _matches(field: str, column: str) -> bool:
    import re
    pattern = re.escape(field).replace(r"\[\*\]", r"\[\d+\]")
    pattern = re.sub(r"\\\[([A-Za-z_][\w-]*)\\\]", r"\\[\\d+\\]", pattern)
    return re.fullmatch(pattern, column) is not None


def group_rows(campaign: Campaign, rows: list):
    """(x label, [(x, rows of the group)]): by grid value, or in quantile bins of a random x."""
    spec = x_parameter(campaign)
    if spec is None:
        return "all runs [–]", [(0.0, rows)]
    x = _x_values(spec, rows)
    if spec.distribution == "grid" or spec.distribution == "choice":
        groups = []
        for value in sorted(set(x[~np.isnan(x)].tolist())):
            groups.append((value, [r for r, xv in zip(rows, x) if xv == value]))
        return f"{spec.field} [{field_unit(spec.field)}]", groups
    edges = np.unique(np.nanquantile(x, np.linspace(0, 1, campaign.plot.bins + 1)))
    if len(edges) < 2:
        return f"{spec.field} [{field_unit(spec.field)}]", [(float(np.nanmean(x)), rows)]
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    groups = []
    for b in range(len(edges) - 1):
        members = [r for r, w in zip(rows, which) if w == b]
        if members:
            groups.append((0.5 * (edges[b] + edges[b + 1]), members))
    return f"{spec.field} [{field_unit(spec.field)}] (binned)", groups


def plot_summary(campaign: Campaign, rows: list, path) -> Path:
    """Draws the campaign's summary figure to ``path`` (PNG, atomically); returns the path.

    Over the swept parameter (:func:`group_rows`): the share of runs that succeeded, missed
    an intercept or left one not reached [%], with the PE level μ(T) of condition (9) on a
    second axis; below, the worst miss of the reached intercepts [m] (median, 90 %, max)
    against ε; for a campaign over the communication delay, a third panel and the delay
    margins τ_cert and τ* marked on each.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    label, groups = group_rows(campaign, rows)
    xs = np.array([g[0] for g in groups])
    v = _group_figures(groups)
    delay = _delay_margins(campaign) if campaign.plot.x in DELAY_FIELDS or (
        x_parameter(campaign) is not None and x_parameter(campaign).field in DELAY_FIELDS) \
        else None
    if delay is None:
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 7.0), sharex=True)
    else:  # a campaign over the communication delay: also ‖x_TC‖, and τ_cert, τ* marked
        fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(7.5, 9.5), sharex=True)
    n = len(rows)
    fig.suptitle(f"{campaign.name}: {n} runs, {len(groups)} settings")
    _plot_shares(ax1, campaign, xs, v)
    _plot_misses(ax2, campaign, xs, v, label)
    if delay is not None:
        _plot_delay(ax3, xs, groups, delay, label)
        for ax in (ax1, ax2):
            _mark_margins(ax, delay)
        ax2.set_xlabel("")
    fig.tight_layout()
    path = Path(path)
    try:
        with atomic_file(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


def _group_figures(groups) -> dict:
    """Per setting (one entry per group, arrays): the share of runs that succeeded
    ``success`` [0–1], the runs that failed to run ``errors``, the shares [%] with an
    intercept ``missed`` and ``not_reached``, the worst miss's median, 90 % and max [m] (NaN
    when none was reached), and μ(T) of the setting ``mu_set`` and of the runs (mean)
    ``mu_run`` [–] (NaN when unknown)."""
    def share(g, column):
        return 100 * np.mean([bool(r[column]) for r in g])

    def stat(g, fn):
        v = [r["worst_miss_distance"] for r in g if r["worst_miss_distance"] is not None]
        return fn(v) if v else np.nan

    return {
        "success": np.array([np.mean([bool(r["success"]) for r in g]) for _, g in groups]),
        "errors": np.array([sum(r["status"] != "ok" for r in g) for _, g in groups]),
        "missed": np.array([share(g, "missed") for _, g in groups]),
        "not_reached": np.array([share(g, "not_reached") for _, g in groups]),
        "miss_med": np.array([stat(g, np.median) for _, g in groups]),
        "miss_p90": np.array([stat(g, lambda v: np.quantile(v, 0.9)) for _, g in groups]),
        "miss_max": np.array([stat(g, np.max) for _, g in groups]),
        "mu_set": np.array([np.nan if g[0]["mu_setting"] is None else g[0]["mu_setting"]
                            for _, g in groups]),
        "mu_run": np.array([np.nanmean([np.nan if r["mu_run"] is None else r["mu_run"]
                                        for r in g]) if any(r["mu_run"] is not None for r in g)
                            else np.nan for _, g in groups]),
    }


def _plot_shares(ax1, campaign: Campaign, xs, v: dict) -> None:
    """The top panel: the shares of runs [%] (failed runs counted above the axis) and, on a
    second axis, μ(T) of condition (9) of each setting and of its runs."""
    ax1.plot(xs, 100 * v["success"], "o-", color="C0", label="succeeded")
    ax1.plot(xs, v["missed"], "v--", color="C3", ms=4, label="an intercept missed")
    ax1.plot(xs, v["not_reached"], "s:", color="0.45", ms=4, label="an intercept not reached")
    handles = ax1.get_lines()
    for xv, e in zip(xs, v["errors"]):
        if e:
            ax1.annotate(f"{e} err", (xv, 0), textcoords="offset points", xytext=(0, 4),
                         ha="center", fontsize=7, color="C3")
    ax1.set_ylabel("runs [%]", color="C0")
    ax1.set_ylim(-5, 105)
    ax1.grid(True, alpha=0.3)
    mu_set, mu_run = v["mu_set"], v["mu_run"]
    if np.any(np.isfinite(mu_set)) or np.any(np.isfinite(mu_run)):
        ax_mu = ax1.twinx()
        ax1.set_zorder(ax_mu.get_zorder() + 1)  # the shares of runs drawn over μ
        ax1.patch.set_visible(False)
        T = campaign.plot.mu_window
        if np.any(np.isfinite(mu_set)):
            ax_mu.plot(xs, mu_set, "s--", color="C2", ms=4, label=f"μ({T:g} s), E[L(t)]")
        if np.any(np.isfinite(mu_run)):
            ax_mu.plot(xs, mu_run, "^:", color="C4", ms=4, label=f"μ({T:g} s), runs (mean)")
        ax_mu.set_ylabel("PE μ(T) of condition (9) [–]", color="C2")
        top = np.nanmax(np.concatenate([mu_set, mu_run]))
        ax_mu.set_ylim(0, 1.05 * top if top > 0 else 1.0)
        handles += ax_mu.get_lines()
    else:
        ax1.text(0.01, 0.02, "μ(T) not shown: drake_mon.analysis.graphs unavailable",
                 transform=ax1.transAxes, fontsize=7, color="0.4")
    ax1.legend(handles=handles, loc="center left", fontsize=8)


def _plot_misses(ax2, campaign: Campaign, xs, v: dict, label: str) -> None:
    """The middle panel: the worst miss of the reached intercepts [m] (median, 90 %, max)
    against the base scenario's ε."""
    ax2.plot(xs, v["miss_med"], "o-", color="C1", label="median")
    ax2.plot(xs, v["miss_p90"], "v--", color="C1", alpha=0.7, label="90 %")
    ax2.plot(xs, v["miss_max"], "x:", color="C3", label="max")
    try:
        from drake_mon.scenario import load_scenario
        eps = load_scenario(campaign.base).planner.epsilon
        ax2.axhline(eps, color="0.3", lw=0.8, ls="--", label=f"ε = {eps:g} m")
    except Exception:  # noqa: BLE001 - the reference line is optional
        pass
    ax2.set_ylabel("worst miss of the reached intercepts [m]")
    ax2.set_xlabel(label)
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)


DELAY_FIELDS = ("network.delay.seconds", "network.delay.max")
"""A campaign over one of these (a constant delay, or a random one's bound) marks τ_cert and τ*."""


def _delay_margins(campaign: Campaign) -> dict | None:
    """τ* and τ_cert of the base scenario's network (drake_mon.analysis.delay), or None."""
    try:
        from drake_mon.analysis.delay import margin_summary
        from drake_mon.campaign.fields import base_scenario_dict
        return margin_summary(scenario_from_dict(base_scenario_dict(campaign)))
    except Exception:  # noqa: BLE001 - the marks are optional
        return None


def _mark_margins(ax, delay: dict) -> None:
    if delay.get("tau_cert"):
        ax.axvline(delay["tau_cert"], color="tab:green", ls=":", lw=1.2,
                   label=f"τ_cert = {delay['tau_cert']:.3g} s")
    if delay.get("tau_star"):
        ax.axvline(delay["tau_star"], color="tab:red", ls=":", lw=1.2,
                   label=f"τ* = {delay['tau_star']:.3g} s")


def _plot_delay(ax, xs, groups, delay: dict, label: str) -> None:
    """‖x_TC‖ after the transient (median and max over the runs) against the delay."""
    def stat(g, fn):
        v = [r["x_tc_max_after_transient"] for r in g
             if r["x_tc_max_after_transient"] is not None]
        return fn(v) if v else np.nan

    ax.semilogy(xs, [stat(g, np.median) for _, g in groups], "o-", color="C0",
                label="max ‖x_TC‖ after the transient, median")
    ax.semilogy(xs, [stat(g, np.max) for _, g in groups], "x:", color="C3", label="… max")
    _mark_margins(ax, delay)
    ax.set_ylabel("‖x_TC‖ [–]")
    ax.set_xlabel(label)  # the label holds the field's unit
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def load_records(out_dir) -> list:
    """The run records of a campaign folder, sorted by run."""
    records = [read_json(p) for p in sorted(Path(out_dir, "runs").glob("run_*.json"))]
    return sorted(records, key=lambda r: r["run"])
