"""Which gains does Theorem 1 cover for my network? (32) and (20) over a grid of (a, b).

For a scenario, the PE constants (μ, T) of its network come from
:func:`~drake_mon.analysis.network_judgement.pe_analysis` (the T that maximizes γ̄_λ at the scenario's
gains) and ‖x_TC(0)‖ from its initial virtual times. At each (a, b) of a logarithmic grid, with
the scenario's k (and, for comparison, smaller k), :func:`~drake_mon.analysis.theorem1.theorem1`
solves (32) (δ, c̄₃, β searched) and evaluates (20) at the certifying δ. The map shows where
(32) is feasible, the largest certified λ_TC there, and where (20) holds too.

Two necessary conditions explain most of the picture without a solver: M₁₁ ≥ λD₁₁ needs
bk/a < γ̄_λ = (a/b)nμ/(1 + (a/b)nT)², which for any a, b needs k < k_sup = μ/(nT²) (the supremum
of (a/b)γ̄_λ over a/b); and M₂₂ ≥ λD₂₂ needs b² > an. ``drake-mon gain-map SCENARIO… -o DIR``
writes the figure ``gain_map.png`` and the numbers ``gain_map.json``.
"""

from __future__ import annotations

import dataclasses
import textwrap
from pathlib import Path

import numpy as np

from drake_mon.util import progress
from drake_mon.util.files import writing
from drake_mon.analysis.theorem1 import condition_20_for_no_gains, theorem1_for_scenario


@dataclasses.dataclass
class GainMap:
    """(32) and (20) over a grid of (a, b) at fixed k, μ, T (arrays are (len(b), len(a)))."""

    scenario: str
    n: int
    n_l: int
    k: float
    mu: float
    T: float
    x0_norm: float
    a: np.ndarray
    b: np.ndarray
    feasible: np.ndarray
    lambda_tc: np.ndarray
    """The largest certified λ_TC [1/s] (NaN where (32) is infeasible)."""
    delta_fraction: np.ndarray
    """δ/((n_l/n)/(4b)) at that λ_TC (NaN where infeasible)."""
    condition_20: np.ndarray
    scenario_gains: tuple[float, float, float]
    """The scenario's own (a, b, k)."""
    condition_20_never: str
    """Why (20) fails at every point of the grid ("" if it does not)."""

    @property
    def k_sup(self) -> float:
        """μ/(nT²): (32) needs k below it for some (a, b) (M₁₁ > 0 needs bk/a < γ̄_λ)."""
        return self.mu / (self.n * self.T ** 2)

    def summary(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("a", "b", "feasible", "lambda_tc", "delta_fraction", "condition_20"):
            out[name] = np.asarray(out[name]).tolist()
        out.update(k_sup=self.k_sup, feasible_points=int(self.feasible.sum()),
                   condition_20_points=int(self.condition_20.sum()),
                   points=int(self.feasible.size))
        return out


def gain_map(scenario, mu: float, T: float, x0_norm: float, a_values, b_values,
             k: float | None = None, bar=None) -> GainMap:
    """(32) and (20) at every (a, b) of the grid, at the scenario's k unless ``k`` is given;
    ``bar`` (a :class:`drake_mon.util.progress.Bar`) advances by one per row of the grid."""
    c = scenario.coordination
    k = c.k if k is None else float(k)
    a_values, b_values = np.asarray(a_values, float), np.asarray(b_values, float)
    shape = (len(b_values), len(a_values))
    feasible = np.zeros(shape, bool)
    c20 = np.zeros(shape, bool)
    lam = np.full(shape, np.nan)
    frac = np.full(shape, np.nan)
    for i, b in enumerate(b_values):
        for j, a in enumerate(a_values):
            s = dataclasses.replace(scenario, coordination=dataclasses.replace(c, a=a, b=b, k=k))
            th = theorem1_for_scenario(s, mu, T, x0_norm)
            feasible[i, j] = th.lmi.feasible
            c20[i, j] = th.condition_20
            if th.lmi.feasible:
                lam[i, j], frac[i, j] = th.lambda_tc, th.lmi.delta_fraction
        if bar is not None:
            bar.update(len(a_values))
    return GainMap(scenario.name, scenario.n, len(scenario.leaders), k, float(mu), float(T),
                   float(x0_norm), a_values, b_values, feasible, lam, frac, c20,
                   (c.a, c.b, c.k), condition_20_for_no_gains(
                       x0_norm, c.gamma_dot_max, c.gamma_dot_d_max, c.gamma_ddot_d_max))


def scenario_gain_maps(scenario, grid: int = 41, a_range=(1e-2, 1e4), b_range=(1e-2, 1e4),
                       k_factors=(0.1, 0.01), samples: int = 10) -> list[GainMap]:
    """The maps of one scenario: at its own k, then at k = factor · k_sup for each factor."""
    from drake_mon.analysis.error_dynamics import model_for
    from drake_mon.analysis.network_judgement import pe_analysis

    pe = pe_analysis(scenario, samples)
    if not pe["mu"] > 0:
        raise ValueError(f"{scenario.name}: μ = 0 ({pe['reason']}); Theorem 1 does not apply")
    x0 = float(np.linalg.norm(model_for(scenario).initial_error(
        [v.initial_gamma for v in scenario.vehicles])))
    a_values = np.geomspace(*a_range, grid)
    b_values = np.geomspace(*b_range, grid)
    k_sup = pe["mu"] / (scenario.n * pe["T"] ** 2)
    ks = [scenario.coordination.k] + [f * k_sup for f in k_factors]
    with progress.Bar(len(ks) * grid * grid, f"gain map of {scenario.name}", unit="point",
                      leave=False) as bar:
        return [gain_map(scenario, pe["mu"], pe["T"], x0, a_values, b_values, k, bar)
                for k in ks]


def plot_gain_maps(rows: list[list[GainMap]], path) -> Path:
    """One row per scenario, one panel per k: log10 λ_TC where (32) is feasible, hatched where
    (20) holds too, the scenario's (a, b) (star) and the paper's choice a = b/n (dashed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finite = [np.log10(m.lambda_tc[m.feasible]) for row in rows for m in row if m.feasible.any()]
    lo, hi = ((min(v.min() for v in finite), max(v.max() for v in finite)) if finite
              else (-6.0, 0.0))
    ncol = max(len(r) for r in rows)
    fig, axes = plt.subplots(len(rows), ncol, figsize=(5.2 * ncol, 4.8 * len(rows)),
                             squeeze=False, layout="constrained")
    image = None
    for r, row in enumerate(rows):
        for col, m in enumerate(row):
            ax = axes[r][col]
            A, B = np.meshgrid(m.a, m.b)
            ax.pcolormesh(A, B, np.where(m.feasible, np.nan, 1.0), cmap="Greys", vmin=0,
                          vmax=4, shading="nearest")
            image = ax.pcolormesh(A, B, np.log10(m.lambda_tc), cmap="viridis", vmin=lo,
                                  vmax=hi, shading="nearest")
            if m.condition_20.any():
                ax.contourf(A, B, m.condition_20.astype(float), levels=[0.5, 1.5],
                            hatches=["//"], colors="none")
            ax.plot(m.b / m.n, m.b, "w--", lw=1, label="a = b/n (Appendix B)")
            sa, sb, sk = m.scenario_gains
            ax.plot(sa, sb, "r*", ms=12, label=f"scenario: a = {sa:g}, b = {sb:g}")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlim(m.a[0], m.a[-1])
            ax.set_ylim(m.b[0], m.b[-1])
            ax.set_xlabel("a [1/s²]")
            ax.set_ylabel("b [1/s]")
            which = "scenario's k" if m.k == sk else f"k = {m.k / m.k_sup:g}·k_sup"
            ax.set_title(f"{m.scenario}: {which} = {m.k:.3g}\n(32) feasible at "
                         f"{int(m.feasible.sum())}/{m.feasible.size}, (20) at "
                         f"{int(m.condition_20.sum())}", fontsize=9)
            note = [f"μ = {m.mu:.3g}, T = {m.T:.3g} s, k_sup = μ/(nT²) = {m.k_sup:.3g}"]
            if m.k >= m.k_sup:
                note.append("k ≥ k_sup: M₁₁ < 0 for every (a, b)")
            if m.condition_20_never:
                note.extend(textwrap.wrap(m.condition_20_never, 52))
            ax.text(0.02, 0.02, "\n".join(note), transform=ax.transAxes, fontsize=6.5,
                    va="bottom", bbox=dict(facecolor="white", alpha=0.8, lw=0))
            if r == 0 and col == 0:
                ax.legend(fontsize=7, loc="upper left")
        for col in range(len(row), ncol):
            axes[r][col].axis("off")
    cbar = fig.colorbar(image, ax=axes, shrink=0.6)
    cbar.set_label("log₁₀ λ_TC [1/s] certified by (32) (grey: infeasible)")
    fig.suptitle("Theorem 1's coverage: where (32) holds (colour), where (20) holds too (hatched)")
    with writing(path):
        fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
