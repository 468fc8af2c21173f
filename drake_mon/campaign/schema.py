"""The campaign file: typed dataclasses read with ``yaml_load_typed``, and its expansion into runs.

A campaign is a base scenario (a scenario YAML file), overrides applied to every run
(``fixed``), the parameters to vary and how (``parameters``), the number of runs of each grid
setting (``runs``) and a master seed. Example (``diagrams/campaign_dropout.yaml``)::

    name: dropout
    base: paper_3uav.yaml            # relative to the campaign file
    parameters:
      - field: network.dropout_probability
        linspace: [0.0, 0.9, 10]     # a grid: 0, 0.1, ..., 0.9
    runs: 20                         # runs per grid setting: 200 in all
    master_seed: 2024

Parameters name a scenario field by its dotted path, with list items by index or, for
``vehicles``, by name or ``*`` (every vehicle): ``network.dropout_probability``,
``network.rate``, ``target.speed_changes[0].time``, ``target.speed_changes[0].speed``,
``vehicles[*].initial_gamma``, ``vehicles[uav1].initial_pose_offset[2]``, ``coordination.a``.
Quote a path inside a flow mapping (``{field: "vehicles[*].initial_gamma", ...}``): there
YAML reads ``[`` and ``*`` as syntax. A parameter is either a grid (``values`` or ``linspace``, or ``choices``: text values of a text field such as ``faults[0].vehicle``; all grids form a Cartesian product of
settings) or random (``distribution``: uniform, loguniform, normal or choice), drawn anew for
each run — independently for each vehicle of a ``[*]`` field.

Expansion (:func:`expand_runs`): run i of setting s has index ``s * runs + r``; its
simulation seed is ``int(child.generate_state(1)[0])`` and its random parameters are drawn
from a generator seeded by a grandchild of the same ``child`` of
``numpy.random.SeedSequence(master_seed).spawn(n_runs)[i]`` (with ``common_seeds: true``:
``.spawn(runs)[r]``, the same seeds and draws in every setting — common random numbers).
Nothing depends on the number of workers or the order in which runs complete.

The field paths are :mod:`.fields`, the expansion into runs and the seeding :mod:`.runs`, the
fingerprint :mod:`.fingerprint`; which runs share a plan is
:func:`drake_mon.planning.key.planning_key`.

Note for maintainers: no ``from __future__ import annotations`` here and builtin ``list[...]``
/ ``dict[...]`` annotations, or ``yaml_load_typed`` cannot read the schema.
"""

import copy
import dataclasses
import math
import typing
from pathlib import Path

import numpy as np

from drake_mon.scenario import typed_yaml
from drake_mon.campaign.fields import (base_scenario_dict, expand_field, field_tokens, get_field,
                                      set_field, short_setting)
from drake_mon.campaign.runs import grid_parameters, grid_settings
from drake_mon.util.errors import ScenarioError
from drake_mon.scenario import MAX_SEED, MAX_TIME, scenario_from_dict
from drake_mon.scenario.validation import Fields, fmt, ChangeValidator, validate

Optional = typing.Optional

DISTRIBUTIONS = ("grid", "uniform", "loguniform", "normal", "choice")

MAX_RUNS = 10 ** 5
"""Most runs of a campaign (``runs`` × grid settings), checked before anything is
allocated: the parent holds every run's scenario in memory and writes one file per run
(at the bound, the runs of the paper scenario take tens of seconds and over a gigabyte to
expand)."""


@dataclasses.dataclass
class ParameterSpec:
    """One varied scenario field."""

    field: str = ""
    """Dotted path of the scenario field, e.g. ``network.dropout_probability`` or
    ``vehicles[*].initial_gamma`` (see the module docstring)."""

    distribution: str = "grid"
    """"grid" (the values of ``values`` or ``linspace``, one setting each), or a random draw
    per run: "uniform" / "loguniform" on [low, high], "normal" (mean, std), "choice" (one of
    ``values``, equally likely)."""

    values: list[float] = dataclasses.field(default_factory=list)
    """The grid values (distribution "grid") or the choices (distribution "choice")."""

    linspace: list[float] = dataclasses.field(default_factory=list)
    """[start, stop, count]: a grid of ``count`` evenly spaced values, ends included
    (instead of ``values``)."""

    choices: list[str] = dataclasses.field(default_factory=list)
    """A grid of text values of a text field (instead of ``values``), e.g. the vehicle
    ``faults[0].vehicle`` loses."""

    low: Optional[float] = None
    """Lower end of a uniform or loguniform distribution."""

    high: Optional[float] = None
    """Upper end of a uniform or loguniform distribution."""

    mean: Optional[float] = None
    """Mean of a normal distribution."""

    std: Optional[float] = None
    """Standard deviation of a normal distribution, ≥ 0."""

    def grid_size(self) -> int:
        """The number of grid values, without making them (0 unless a grid)."""
        if self.distribution != "grid":
            return 0
        if self.choices:
            return len(self.choices)
        return int(self.linspace[2]) if len(self.linspace) == 3 else len(self.values)

    def validate(self, f: Fields) -> None:
        f.require(bool(self.field), "field", "must name a scenario field (e.g. "
                  "network.dropout_probability), got ''")
        f.one_of("distribution", DISTRIBUTIONS)
        d = self.distribution
        if d == "grid":
            given = sum(map(bool, (self.values, self.linspace, self.choices)))
            f.require(given == 1, None, "a grid needs exactly one of values, linspace or "
                      f"choices, got {'none' if not given else given}")
            if self.linspace:
                f.require(len(self.linspace) == 3, "linspace",
                          f"must be [start, stop, count], got {self.linspace}")
                count = self.linspace[2]
                f.require(count == int(count) and 1 <= count <= MAX_RUNS, "linspace",
                          f"count must be an integer in [1, {fmt(MAX_RUNS)}], got {count:g}")
        else:
            f.require(not self.choices, "choices", f"text choices are a grid only, got "
                      f"distribution {d!r}")
        if d == "choice":
            f.require(bool(self.values), "values", "a choice needs values, got none")
        elif d in ("uniform", "loguniform"):
            for name in ("low", "high"):
                f.require(f.value(name) is not None, name, f"{d} needs low and high, got null")
            f.require(self.low <= self.high, "high",
                      f"must be ≥ low ({self.low}), got {self.high}")
            if d == "loguniform":
                f.number("low", gt=0)
        elif d == "normal":
            for name in ("mean", "std"):
                f.require(f.value(name) is not None, name, "normal needs mean and std, got null")
            f.number("std", ge=0)

    def grid(self) -> list:
        """The grid values (distribution "grid"; text for ``choices``)."""
        if self.choices:
            return [str(v) for v in self.choices]
        if self.linspace:
            start, stop, count = self.linspace
            # Rounded to 12 significant digits so that 0.1·3 is written 0.3.
            return [float(f"{v:.12g}") for v in np.linspace(start, stop, int(count))]
        return [float(v) for v in self.values]


@dataclasses.dataclass
class PlotConfig:
    """The summary figure."""

    x: str = ""
    """The parameter (its ``field``) on the x axis; empty: the first grid parameter, else
    the first parameter (random values are binned)."""

    bins: int = 10
    """Bins of a random x parameter."""

    mu_window: float = 5.0
    """T [s] of the PE condition (9) for the μ(T) axis (and the summary's ``mu_run``)."""

    def validate(self, f: Fields) -> None:
        f.integer("bins", ge=1, le=1000)
        f.number("mu_window", gt=0, le=MAX_TIME, unit="s")


@dataclasses.dataclass
class Campaign:
    """A Monte-Carlo campaign over a base scenario."""

    name: str = "campaign"
    description: str = ""

    base: str = ""
    """The base scenario YAML file (relative paths are relative to the campaign file)."""

    plan: Optional[str] = None
    """An existing plan (``plan.npz`` or its folder) used by every run; null: the campaign
    plans once for each distinct planning-relevant part of the runs' scenarios."""

    fixed: dict[str, float] = dataclasses.field(default_factory=dict)
    """Overrides of the base scenario applied to every run: field path -> value
    (e.g. ``{t_final: 20.0}``)."""

    fixed_choices: dict[str, str] = dataclasses.field(default_factory=dict)
    """Overrides with a text value, applied like ``fixed`` (e.g.
    ``{network.delivery: continuous}``)."""

    parameters: list[ParameterSpec] = dataclasses.field(default_factory=list)
    """The varied fields."""

    runs: int = 1
    """Runs of each grid setting (the campaign has ``runs`` × the grid's settings runs)."""

    master_seed: int = 0
    """The seed of ``numpy.random.SeedSequence`` that every run's seed is spawned from."""

    common_seeds: bool = False
    """Give run r of every setting the same seed and random draws (common random numbers:
    settings differ only in the grid parameters)."""

    coordination: bool = True
    """False flies the nominal timing γ_i(t) = t (the ablation of Fig. 6)."""

    save_logs: bool = False
    """Also write each run's full mission log (``DIR/runs/run_NNNNNN.npz``)."""

    plot: PlotConfig = dataclasses.field(default_factory=PlotConfig)

    def validate(self, f: Fields) -> None:
        f.text("name")
        f.require(bool(self.base), "base", "a campaign needs a base scenario file, got ''")
        f.integer("runs", ge=1, le=MAX_RUNS)
        f.integer("master_seed", ge=0, le=MAX_SEED)
        settings = math.prod(p.grid_size() for p in grid_parameters(self))
        f.require(self.runs * settings <= MAX_RUNS, "runs",
                  f"the campaign would have {self.runs * settings:,} runs ({self.runs} runs × "
                  f"{settings:,} grid settings), at most {fmt(MAX_RUNS)}, got {self.runs}")
        fields = [p.field for p in self.parameters]
        for j, p in enumerate(self.parameters):
            f.at("parameters", j).require(fields.count(p.field) == 1, "field",
                                          f"is varied twice, got {p.field}")
        f.at("plot").require(not self.plot.x or self.plot.x in fields, "x",
                             f"must be a varied parameter, got {self.plot.x!r}")


# ----------------------------------------------------------------------------------------
# Loading and validation
# ----------------------------------------------------------------------------------------
def load_campaign(path) -> Campaign:
    """Reads and validates a campaign YAML file; relative ``base`` and ``plan`` paths are
    resolved against the file's folder (the returned Campaign holds absolute paths)."""
    path = Path(path)
    campaign = typed_yaml.load_typed(Campaign, path=path, what="campaign")
    return _resolve_and_validate(campaign, path.parent)


def parse_campaign(text: str, source: str = "<string>", base_dir=".") -> Campaign:
    campaign = typed_yaml.load_typed(Campaign, text=text, where=source, what="campaign")
    return _resolve_and_validate(campaign, Path(base_dir))


def _resolve_and_validate(campaign: Campaign, base_dir: Path) -> Campaign:
    if campaign.base:
        campaign.base = str((base_dir / campaign.base).resolve())
    if campaign.plan:
        campaign.plan = str((base_dir / campaign.plan).resolve())
    validate_campaign(campaign)
    return campaign


def validate_campaign(c: Campaign) -> None:
    """Checks the campaign (its fields, then against its base scenario: the fixed
    overrides, the parameters' field paths, every grid setting); raises ScenarioError
    naming the field."""
    validate(c)
    if c.plan and not (Path(c.plan).is_file() or (Path(c.plan) / "plan.npz").is_file()):
        raise ScenarioError("plan", f"no such plan file, got {c.plan}")
    base = base_scenario_dict(c)
    try:
        base_scenario = scenario_from_dict(base)
    except ScenarioError as e:
        origin = "fixed_choices" if e.where in c.fixed_choices else "fixed"
        raise ScenarioError(f"{origin}: {e.where}", e.message) from None
    for j, p in enumerate(c.parameters):
        expand_field(base, p.field, f"parameters[{j}].field", text=bool(p.choices))
    # Every grid setting must be a valid scenario (random draws are checked per run, and an
    # invalid draw is that run's recorded error). Each setting is applied in place to one
    # typed copy of the base and checked by the rules that can see the fields it changes
    # (ChangeValidator: the rules that read the changed fields, 10⁵ settings in seconds), then undone; the
    # scenario of each run is built only when the run is.
    fields = [p.field for p in c.parameters]
    concrete = {p.field: [field_tokens(path) for path in expand_field(base, p.field, p.field,
                                                                      text=bool(p.choices))]
                for p in grid_parameters(c)}
    scenario = copy.deepcopy(base_scenario)
    checker = ChangeValidator(scenario)
    for setting in grid_settings(c):
        changed = [tokens for field in setting for tokens in concrete[field]]
        old = [get_field(scenario, tokens) for tokens in changed]

        def apply(setting=setting):
            for field, value in setting.items():
                for tokens in concrete[field]:
                    set_field(scenario, tokens, value, where=field)
        try:
            checker.check(changed, apply)
        except ScenarioError as e:
            j = fields.index(next(iter(setting))) if len(setting) == 1 else None
            where = f"parameters[{j}]" if j is not None else "parameters"
            raise ScenarioError(f"{where} (setting {short_setting(setting)})",
                                f"{e.where}: {e.message}") from None
        finally:
            for tokens, value in zip(changed, old):
                set_field(scenario, tokens, value, exact=True)
