"""The benchmark's numpy peer (benchmarks/scipy_peer.py) flies the diagram's mission: it calls
the mission's own law functions, so for every pace law, engine and delivery it stays within
the benchmark's gap limit of the diagram, and a law changed in its module changes both."""

import sys

import numpy as np
import pytest

from conftest import ROOT
from drake_mon.mission import Mission
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario

sys.path.insert(0, str(ROOT / "benchmarks"))
import scipy_peer  # noqa: E402


def _paper(pace_law, delivery="sampled", t_final=8.0, estimator="alpha_beta"):
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    s.t_final = t_final
    s.coordination.pace_law = pace_law
    s.target.estimator = estimator
    s.network.delivery = delivery
    plan = Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))
    return s, plan


def _gap(log, peer):
    assert log.t.shape == peer["t"].shape and np.allclose(log.t, peer["t"], rtol=0, atol=1e-9)
    return float(np.max(np.abs(log.uav_state[..., :2] - peer["uav_state"][..., :2])))


@pytest.mark.parametrize("pace_law", ["paper", "rate_limited", "feedforward"])
@pytest.mark.parametrize("engine", ["symbolic", "vectorized"])
def test_peer_flies_the_diagram_for_every_pace_law_and_engine(pace_law, engine):
    s, plan = _paper(pace_law)
    log = Mission(s, plan, engine=engine).run()
    peer = scipy_peer.simulate_rk2(s, plan)
    assert _gap(log, peer) <= scipy_peer.GAP_LIMIT
    assert np.max(np.abs(log.gamma - peer["gamma"])) <= 1e-9
    # The two laws differ by far more than the gap (the check can see a drift).
    other = scipy_peer.simulate_rk2(_paper("paper" if pace_law != "paper" else
                                           "rate_limited")[0], plan)
    assert _gap(log, other) > 100 * scipy_peer.GAP_LIMIT


def test_peer_flies_the_feedforward_law_on_the_kalman_estimate():
    """The feedforward law on the Kalman estimate (the rate offset reaches the followers)."""
    s, plan = _paper("feedforward", estimator="kalman", t_final=12.0)
    s.target.sensor_noise = 0.3
    log = Mission(s, plan, engine="vectorized").run()
    peer = scipy_peer.simulate_rk2(s, plan)
    assert _gap(log, peer) <= scipy_peer.GAP_LIMIT
    other = scipy_peer.simulate_rk2(_paper("feedforward", t_final=12.0)[0], plan)
    assert np.max(np.abs(other["gamma"] - peer["gamma"])) > 1e-6  # the estimator is read


def test_peer_flies_continuous_delivery():
    s, plan = _paper("rate_limited", "continuous")
    log = Mission(s, plan, engine="vectorized").run()
    assert _gap(log, scipy_peer.simulate_rk2(s, plan)) <= scipy_peer.GAP_LIMIT


def test_a_changed_law_is_flown_by_the_diagram_and_the_peer_alike(monkeypatch):
    """A law replaced in its module (here the pace law, its filter's rate biased) reaches both
    the diagram's PacePI and the peer: they stay within the gap limit of each other, while
    both move far from the unchanged mission."""
    import drake_mon.systems.pace as pace
    s, plan = _paper("rate_limited")
    before = scipy_peer.simulate_rk2(s, plan)
    law = pace.pace_law

    def biased(gamma, gamma_t, integral, gains, flown=None, rate=None):
        v, i_dot, sat, rate = law(gamma, gamma_t, integral, gains, flown, rate)
        return v, i_dot, sat, rate + 0.01

    monkeypatch.setattr(pace, "pace_law", biased)
    log = Mission(s, plan, engine="symbolic").run()
    after = scipy_peer.simulate_rk2(s, plan)
    assert _gap(log, after) <= scipy_peer.GAP_LIMIT
    assert np.max(np.abs(after["gamma"] - before["gamma"])) > 1e-3


def test_peer_refuses_a_delayed_network():
    s, plan = _paper("rate_limited")
    s.network.delay.seconds = 0.05
    with pytest.raises(ValueError, match="undelayed"):
        scipy_peer.simulate_rk2(s, plan)
