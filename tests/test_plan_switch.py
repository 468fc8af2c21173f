"""The switchable reference law flown in Python floats (drake_mon.systems.plan_switch.reference_at,
SwitchableReference) and in numpy (reference_from_window, the vectorized engine's) against the
same law as symbolic expressions (switchable_reference_law after scale_law): equal
bit for bit at points before, on and after a plan, across every region switch of its windows,
on the paper plan and on a replanned one (the region before it being the old plan's)."""

from pathlib import Path

import numpy as np
import pytest

from drake_mon.planning import load_plan
from drake_mon.planning.regions import WINDOW, plan_regions
from drake_mon.systems.block import SymbolicBlock
from drake_mon.systems.plan_switch import (SwitchableReference, reference_at,
                                           reference_from_window, scale_law, scalar_table,
                                           switchable_reference_law, window_table)

ROOT = Path(__file__).resolve().parents[1]
PAPER_PLAN = ROOT / "notebooks" / "plans" / "paper_3uav"


class _Symbolic:
    """scale_law → switchable_reference_law, evaluated by Drake."""

    def __init__(self, n, degree):
        self.scale = SymbolicBlock("s", law=scale_law("s", n))
        self.law = SymbolicBlock("r", law=switchable_reference_law("r", n, degree))
        self.sctx, self.ctx = self.scale.CreateDefaultContext(), self.law.CreateDefaultContext()

    def __call__(self, scale, window, gamma):
        self.scale.GetInputPort("plan_scale").FixValue(self.sctx, scale)
        self.scale.GetInputPort("gamma").FixValue(self.sctx, gamma)
        self.law.GetInputPort("virtual_time").FixValue(
            self.ctx, self.scale.GetOutputPort("virtual_time").Eval(self.sctx))
        self.law.GetInputPort("plan").FixValue(self.ctx, window)
        return self.law.GetOutputPort("reference").Eval(self.ctx).copy()


def _points(regions, r0, rng, count):
    """γ in and around the window's three regions, and just either side of its two bounds
    (as γ: the bounds are in u = (γ − t_mid)/h)."""
    t_mid, inv_h = regions.scale
    inner = [b for b in regions.bounds[r0:r0 + WINDOW - 1] if b < 1e29]
    lo = t_mid + (min(inner, default=0.0) - 1.5) / inv_h
    hi = t_mid + (max(inner, default=0.0) + 1.5) / inv_h
    gammas = list(rng.uniform(lo, hi, count))
    for b in inner:
        g = t_mid + b / inv_h
        gammas += [g, np.nextafter(g, -np.inf), np.nextafter(g, np.inf), g - 1e-9, g + 1e-9]
    return gammas


def _plans():
    """The paper plan's regions, and those of the same curves re-anchored 40 s later with the
    paper plan in force before them (the region before is then the old plan's segment at
    γ_0, as the Replanner builds it)."""
    import dataclasses

    paper = load_plan(PAPER_PLAN)
    later = dataclasses.replace(paper, segment_breaks=np.asarray(paper.segment_breaks) + 40.0)
    return {"paper": plan_regions(paper), "replanned": plan_regions(later, before=paper)}


@pytest.mark.parametrize("name", ["paper", "replanned"])
def test_numpy_reference_is_the_symbolic_law_bit_for_bit(name):
    regions = _plans()[name]
    n, degree = regions.coefficients.shape[0], regions.coefficients.shape[-1] - 1
    symbolic = _Symbolic(n, degree)
    rng = np.random.default_rng(3)
    compared = differ = 0
    for r0 in range(regions.regions - WINDOW + 1):
        window = regions.window(r0)
        table = window_table(window, n, degree)
        floats = scalar_table(window, n, degree)
        for g in _points(regions, r0, rng, 60):
            gamma = np.array([g, g + 0.31, g - 0.27])[:n]
            want = symbolic(regions.scale, window, gamma)
            fleet = reference_from_window(regions.scale, window, gamma, n, degree, table)
            scalar = reference_at(floats, window[:WINDOW].tolist(), regions.scale.tolist(),
                                  gamma.tolist(), degree)
            differ += int(np.sum(want != fleet.T.reshape(-1)))
            differ += int(np.sum(want != np.array(scalar)))
            compared += 2 * want.size
    assert compared > 3000
    assert differ == 0


def test_switchable_reference_system_reads_its_ports_and_follows_a_new_plan():
    """The LeafSystem's output is the law's; a new ``plan`` input (a slid window) is read at
    once (the kept Horner table is the new window's)."""
    regions = plan_regions(load_plan(PAPER_PLAN))
    n, degree = regions.coefficients.shape[0], regions.coefficients.shape[-1] - 1
    system = SwitchableReference(n, degree)
    ctx = system.CreateDefaultContext()
    symbolic = _Symbolic(n, degree)
    system.GetInputPort("plan_scale").FixValue(ctx, regions.scale)
    for g in (-5.0, 20.0, 60.0, 110.0, 140.0, 160.0, 20.0):
        gamma = np.array([g, g + 0.07, g - 0.05])
        window = regions.window(regions.window_start(g))
        system.GetInputPort("gamma").FixValue(ctx, gamma)
        system.GetInputPort("plan").FixValue(ctx, window)
        got = system.GetOutputPort("reference").Eval(ctx)
        np.testing.assert_array_equal(got, symbolic(regions.scale, window, gamma))
    with pytest.raises(ValueError, match="degree"):
        SwitchableReference(n, 2)
