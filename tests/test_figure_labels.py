"""Every figure drake_mon writes reads without the code: each axes that draws data has an x
and a y label with a unit in brackets (or shares the axis with one that has), and a legend
(its own or the figure's) wherever it draws more than one series; the colours keep one
meaning: a vehicle's colour is that vehicle's in every figure, and no pair, limit or replan
line takes a vehicle's colour and style, and no two labelled lines of one axes look alike.

Checked on matplotlib's objects, not on pixels: ``Figure.savefig`` (and the GIF writer's
``Animation.save``) are wrapped to hand each figure to :func:`problems` just before it is
written, while the real writers draw it — the paper figures (Figs. 3–8), the monitoring
figures, the verification figure, the gain map, a campaign's summary and the GIF's frame.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.animation  # noqa: E402
import matplotlib.collections  # noqa: E402
import matplotlib.colors  # noqa: E402
import matplotlib.lines  # noqa: E402
import matplotlib.markers  # noqa: E402
import matplotlib.figure  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from drake_mon.viz.colors import COLORS, LIMIT_STYLE, REPLAN_COLOR, vehicle_color  # noqa: E402
from drake_mon.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"


def _axis_label(ax, which: str) -> str:
    """The axis label of ``ax``, or of an axes it shares that axis with."""
    group = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    for a in [ax, *group.get_siblings(ax)]:
        text = a.get_xlabel() if which == "x" else a.get_ylabel()
        if text.strip():
            return text
    return ""


def _series(ax) -> list:
    """What an axes draws that a reader must tell apart: lines with data, scatter and
    line collections, images."""
    lines = [ln for ln in ax.lines if ln.get_visible() and len(np.atleast_1d(ln.get_xdata()))]
    cols = [c for c in ax.collections if c.get_visible()
            and (len(c.get_offsets()) or len(getattr(c, "get_paths", lambda: [])()))]
    return lines + cols + list(ax.images)


def problems(fig) -> list[str]:
    """What a reader could not read off ``fig`` (empty: nothing)."""
    out = []
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or not _series(ax):
            continue
        name = f"{title!r} axes {k} {ax.get_title()!r}"
        if getattr(ax, "_colorbar", None) is not None:  # a colour bar: its own label
            if not (ax.get_ylabel() + ax.get_xlabel()).strip():
                out.append(f"{name}: a colour bar without a label")
            continue
        for which in ("x", "y"):
            ticks = ax.get_xticks() if which == "x" else ax.get_yticks()
            if not len(ticks):  # a picture without a scale (the GIF's close-up)
                continue
            label = _axis_label(ax, which)
            if not label:
                out.append(f"{name}: no {which} label")
            elif "[" not in label or "]" not in label:
                out.append(f"{name}: {which} label {label!r} has no unit in brackets")
        styles = {}
        for ln in ax.lines:  # no two meanings in one look
            if ln.get_label().startswith("_"):
                continue
            look = (matplotlib.colors.to_hex(ln.get_color()), ln.get_alpha(),
                    str(ln.get_linestyle()),
                    str(ln.get_marker()), str(getattr(ln, "get_gapcolor", lambda: None)()))
            styles.setdefault(look, set()).add(ln.get_label())
        out += [f"{name}: {sorted(labels)} drawn alike {look}"
                for look, labels in styles.items() if len(labels) > 1]
        if len(_series(ax)) > 1:
            legends = [leg for leg in [ax.get_legend(), *fig.legends] if leg is not None]
            # A legend in another panel counts when it names every series labelled here
            # (panels that repeat the same series, or that share the x axis).
            labels = {ln.get_label() for ln in ax.lines if not ln.get_label().startswith("_")}
            legends += [a.get_legend() for a in fig.axes if a is not ax and a.get_legend()
                        and (ax in a.get_shared_x_axes().get_siblings(a) or labels and
                             labels <= {t.get_text() for t in a.get_legend().get_texts()})]
            if not legends:
                out.append(f"{name}: {len(_series(ax))} series and no legend")
            for leg in legends:
                empty = [t for t in leg.get_texts() if not t.get_text().strip()]
                if empty:
                    out.append(f"{name}: a legend entry without text")
        out += [f"{name}: {what}" for what in _unexplained_marks(fig, ax)]
    return out


def _mark(artist):
    """(marker, filled) of a line or scatter that draws markers, else None; a marker given
    as (sides, style, angle) — a heading triangle — is the same mark at any angle."""
    if isinstance(artist, matplotlib.lines.Line2D):
        marker = artist.get_marker()
        if marker in (None, "None", "none", "", " ", ","):
            return None
        face = artist.get_markerfacecolor()
        filled = not (isinstance(face, str) and face.lower() == "none") and \
            matplotlib.colors.to_rgba(face)[3] > 0
        if isinstance(marker, tuple):
            return ("polygon", marker[:2], bool(filled))
        style = matplotlib.markers.MarkerStyle(marker)
        path = style.get_path().transformed(style.get_transform())
    elif isinstance(artist, matplotlib.collections.PathCollection):
        if not len(artist.get_offsets()) or not artist.get_paths():
            return None
        faces = artist.get_facecolors()
        filled = bool(len(faces)) and float(np.max(faces[:, 3])) > 0
        path = artist.get_paths()[0]
    else:
        return None
    return ("path", str(np.round(path.vertices, 3).tolist()), bool(filled))


def _legend_marks(leg) -> set:
    handles = getattr(leg, "legend_handles", None) or getattr(leg, "legendHandles", [])
    return {m for m in (_mark(h) for h in handles) if m is not None}


def _unexplained_marks(fig, ax) -> list[str]:
    """Marks drawn on ``ax`` that no legend of the figure shows (a marker style drawn ⇒ in a
    legend; colour aside: a vehicle's marks are explained once in grey), and replan lines
    whose style no legend of the figure shows."""
    legends = [leg for a in fig.axes for leg in [a.get_legend()] if leg is not None] + \
        list(fig.legends)
    shown = set().union(*(_legend_marks(leg) for leg in legends)) if legends else set()
    drawn = [a for a in list(ax.lines) + list(ax.collections) if a.get_visible()]
    out = []
    for artist in drawn:
        if isinstance(artist, matplotlib.lines.Line2D) and \
                not len(np.atleast_1d(artist.get_xdata())):
            continue
        mark = _mark(artist)
        if mark is not None and mark not in shown:
            out.append(f"mark {mark} drawn and in no legend")
    every = [leg for a in fig.axes for leg in [a.get_legend()] if leg is not None] + \
        list(fig.legends)
    styles = {str(h.get_linestyle()) for leg in every
              for h in (getattr(leg, "legend_handles", None) or [])
              if isinstance(h, matplotlib.lines.Line2D)
              and matplotlib.colors.to_hex(h.get_color()) == REPLAN_COLOR}
    for ln in ax.lines:
        if matplotlib.colors.to_hex(ln.get_color()) == REPLAN_COLOR and \
                str(ln.get_linestyle()) not in styles:
            out.append(f"replan line style {ln.get_linestyle()!r} in no legend")
    return sorted(set(out))


@pytest.fixture
def written(monkeypatch):
    """{file name: problems} of every figure saved while the test runs."""
    seen = {}
    save = matplotlib.figure.Figure.savefig
    animate = matplotlib.animation.Animation.save

    def final(path) -> str:  # the staged names of atomic writes: .summary.png.tmp.png
        parts = Path(str(path)).name.lstrip(".").split(".")
        return f"{parts[0]}.{parts[-1]}"

    def savefig(self, fname, *args, **kwargs):
        seen[final(fname)] = problems(self)
        return save(self, fname, *args, **kwargs)

    def anim_save(self, filename, *args, **kwargs):
        fig = self._fig
        self._init_draw()  # the first frame drawn, as the writer will see it
        seen[final(filename)] = problems(fig)
        return animate(self, filename, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    monkeypatch.setattr(matplotlib.animation.Animation, "save", anim_save)
    return seen


def _assert_readable(seen, expected):
    assert set(expected) <= set(seen), f"not written: {set(expected) - set(seen)}"
    bad = {name: p for name, p in seen.items() if p}
    assert not bad, bad


@pytest.fixture(scope="module")
def paper_run():
    from drake_mon.mission import simulate
    from drake_mon.planning import plan

    scenario = load_scenario(PAPER)
    the_plan = plan(scenario, progress=False)
    return scenario, the_plan, simulate(scenario, the_plan, t_final=60.0)


def test_the_paper_figures_are_labelled(written, paper_run, tmp_path):
    from drake_mon.viz import figures

    scenario, the_plan, log = paper_run
    figures.save_all(tmp_path, log, the_plan, scenario, log_nominal=log)
    _assert_readable(written, [f"{name}.png" for name in figures.FIGURES] +
                     ["fig6_snapshots.png"])


def test_the_monitoring_figures_are_labelled(written, tmp_path):
    from drake_mon.viz import figures, monitoring_figures
    from drake_mon.mission import simulate
    from drake_mon.planning import plan

    scenario = load_scenario(ROOT / "diagrams" / "long_watch.yaml")
    the_plan = plan(scenario, progress=False)
    log = simulate(scenario, the_plan, t_final=56.0)  # one window replan, switched
    assert any(r["outcome"] == "switched" for r in log.replans)
    figures.save_all(tmp_path, log, the_plan, scenario)
    _assert_readable(written, [f"{name}.png" for name in monitoring_figures.FIGURES])


def test_the_analysis_figures_are_labelled(written, paper_run, tmp_path):
    from drake_mon.analysis.gain_map import plot_gain_maps, scenario_gain_maps
    from drake_mon.reports.verify import verify
    from drake_mon.viz.verify_figures import write_figure

    scenario, _, log = paper_run
    report = verify(scenario, log=log)
    assert write_figure(report, tmp_path / "verify_bound.png") is not None
    plot_gain_maps([scenario_gain_maps(scenario, grid=3)], tmp_path / "gain_map.png")
    _assert_readable(written, ["verify_bound.png", "gain_map.png"])


def test_the_campaign_summary_is_labelled(written, paper_run, tmp_path):
    from drake_mon.campaign import run_campaign
    from drake_mon.planning import save_plan

    scenario, the_plan, _ = paper_run
    save_plan(the_plan, scenario, tmp_path / "plan")
    (tmp_path / "c.yaml").write_text(
        f"name: labels\nbase: {PAPER}\nplan: {tmp_path / 'plan' / 'plan.npz'}\n"
        "fixed: {t_final: 12.0}\nparameters:\n  - field: network.dropout_probability\n"
        "    values: [0.0, 0.5]\nruns: 1\nmaster_seed: 5\nplot: {x: network.dropout_probability}\n")
    run_campaign(tmp_path / "c.yaml", tmp_path / "out", workers=0, progress=False)
    _assert_readable(written, ["summary.png"])


def test_the_gif_frame_is_labelled(written, paper_run, tmp_path):
    from drake_mon.viz.animate import render_gif

    scenario, the_plan, log = paper_run
    render_gif(log, tmp_path / "mission.gif", frames=2, scenario=scenario, plan=the_plan)
    _assert_readable(written, ["mission.gif"])


def test_the_checker_finds_what_is_missing():
    fig = matplotlib.figure.Figure()
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1])
    ax.plot([0, 1], [1, 0])
    ax.set_xlabel("t")
    found = problems(fig)
    assert any("no y label" in p for p in found)
    assert any("no unit" in p for p in found)
    assert any("no legend" in p for p in found)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("d [m]")
    ax.legend(["a", "b"])
    assert problems(fig) == []
    ax.plot([0, 1], [0.5, 0.5], color=ax.lines[0].get_color(), label="c")
    ax.lines[0].set_label("a")
    assert any("drawn alike" in p for p in problems(fig))


def test_colours_keep_one_meaning():
    from drake_mon.viz.colors import pair_style

    assert len(set(COLORS)) == len(COLORS)
    assert vehicle_color(0) == vehicle_color(len(COLORS))
    # A pair's line is dashed in both vehicles' colours: never one vehicle's solid line.
    style = pair_style(0, 2)
    assert (style["color"], style["gapcolor"]) == (vehicle_color(0), vehicle_color(2))
    assert style["ls"] != "-"
    # Limits and replan lines are in no vehicle's colour.
    assert LIMIT_STYLE["color"] not in COLORS and REPLAN_COLOR not in COLORS


def test_the_checker_finds_marks_no_legend_explains():
    fig = matplotlib.figure.Figure()
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1], "o", mfc="none", label="within")
    ax.legend()
    assert _unexplained_marks(fig, ax) == []
    ax.plot([0.5], [0.5], "o", color="C1")  # a filled ring: not the hollow one explained
    ax.scatter([0.2], [0.2], marker="x")
    found = _unexplained_marks(fig, ax)
    assert len(found) == 2 and all("in no legend" in p for p in found)


def test_every_trigger_has_its_own_style_and_each_is_in_the_legend():
    """Distinct triggers are drawn distinctly (line style in the timelines, marker in the
    plane), every trigger a replan can name has a style, and a timeline with a switch of
    each trigger (and a failed replan) names each in its legend."""
    import inspect
    import re
    from types import SimpleNamespace

    from drake_mon.systems import replanner
    from drake_mon.viz.colors import TRIGGER_STYLES
    from drake_mon.viz.monitoring_figures import mark_replans

    returned = set(re.findall(r'return "(\w+)"', inspect.getsource(
        replanner.Replanner._trigger)))
    assert returned == set(replanner.FIRED_TRIGGERS)
    assert set(replanner.FIRED_TRIGGERS) < set(TRIGGER_STYLES)
    lines = [str(v["ls"]) for v in TRIGGER_STYLES.values()]
    marks = [v["marker"] for v in TRIGGER_STYLES.values()]
    assert len(set(lines)) == len(lines) and len(set(marks)) == len(marks)
    records = [{"outcome": "switched", "trigger": name, "switch_time": 10.0 * k,
                "time": 10.0 * k} for k, name in enumerate(replanner.FIRED_TRIGGERS)]
    records.append({"outcome": "failed", "trigger": "window", "time": 55.0})
    fig = matplotlib.figure.Figure()
    ax = fig.add_subplot()
    ax.plot([0, 60], [0, 1], label="a signal")
    mark_replans(ax, SimpleNamespace(replans=records))
    ax.legend()
    assert _unexplained_marks(fig, ax) == []
    texts = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {f"plan switch ({name})" for name in replanner.FIRED_TRIGGERS} < texts
    assert "failed replan" in texts
