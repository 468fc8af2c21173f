"""A campaign's runs: the grid settings, the seeds and random draws of every run
(``numpy.random.SeedSequence(master_seed).spawn``; see :mod:`.schema`), and their expansion into
:class:`RunSpec` (each a concrete scenario and a simulation seed).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np

from drake_mon.campaign.fields import base_scenario_dict, expand_field, set_field


@dataclasses.dataclass
class RunSpec:
    """One run of a campaign: its index, grid setting, parameter values and seed."""

    index: int
    setting: int
    seed: int
    params: dict
    """Concrete field path -> value (every varied field, ``[*]`` expanded per vehicle)."""
    scenario: dict
    """The run's scenario as plain data (``scenario_to_dict``)."""

    @property
    def name(self) -> str:
        return f"run_{self.index:06d}"


def grid_parameters(c) -> list:
    return [p for p in c.parameters if p.distribution == "grid"]


def grid_settings(c) -> list:
    """The Cartesian product of the campaign's grids, in order (the last grid varies fastest).

    Args:
        c: the Campaign.

    Returns:
        list: one {field: value} per grid setting ([{}] without grids).
    """
    grids = grid_parameters(c)
    if not grids:
        return [{}]
    return [dict(zip([p.field for p in grids], combo))
            for combo in itertools.product(*[p.grid() for p in grids])]


def _draw(p, rng, size: int) -> np.ndarray:
    if p.distribution == "uniform":
        return rng.uniform(p.low, p.high, size)
    if p.distribution == "loguniform":
        return np.exp(rng.uniform(math.log(p.low), math.log(p.high), size))
    if p.distribution == "normal":
        return rng.normal(p.mean, p.std, size)
    return np.asarray(p.values, float)[rng.integers(0, len(p.values), size)]


def run_seeds(c, n_runs: int):
    """The seeds of every run (see :mod:`.schema`: SeedSequence(master_seed).spawn).

    Args:
        c: the Campaign.
        n_runs: the number of runs.

    Returns:
        list: (simulation seed, SeedSequence of the random draws) of each run index.
    """
    root = np.random.SeedSequence(c.master_seed)
    children = root.spawn(c.runs if c.common_seeds else n_runs)
    out = []
    for i in range(n_runs):
        child = children[i % c.runs] if c.common_seeds else children[i]
        draws = np.random.SeedSequence(child.entropy, spawn_key=child.spawn_key + (0,))
        out.append((int(child.generate_state(1)[0]), draws))
    return out


def expand_runs(c, base: dict | None = None) -> list:
    """Every run of the campaign, in index order (see the module docstring).

    Args:
        c: the Campaign.
        base: the base scenario with the fixed overrides (default:
            :func:`.fields.base_scenario_dict`).

    Returns:
        list: the RunSpecs; run i of setting s has index s·runs + r.
    """
    base = base_scenario_dict(c) if base is None else base
    settings = grid_settings(c)
    n_runs = len(settings) * c.runs
    seeds = run_seeds(c, n_runs)
    random_specs = [p for p in c.parameters if p.distribution != "grid"]
    runs = []
    for s, setting in enumerate(settings):
        for r in range(c.runs):
            i = s * c.runs + r
            seed, draw_seq = seeds[i]
            data = json.loads(json.dumps(base))
            params = {}
            for field, value in setting.items():
                for concrete in expand_field(data, field, field, text=isinstance(value, str)):
                    set_field(data, concrete, value)
                    params[concrete] = value if isinstance(value, str) else float(value)
            rng = np.random.default_rng(draw_seq)
            for p in random_specs:
                concrete_paths = expand_field(data, p.field, p.field)
                values = _draw(p, rng, len(concrete_paths))
                for concrete, value in zip(concrete_paths, values):
                    set_field(data, concrete, float(value))
                    params[concrete] = value if isinstance(value, str) else float(value)
            runs.append(RunSpec(index=i, setting=s, seed=seed, params=params, scenario=data))
    return runs
