"""verify's delay analysis begun in a process of its own (analysis/delay/margin.py,
``start_delay_analysis``): the same dict bit for bit as computed in place, and in place where
a process cannot or need not be had."""

import multiprocessing

from drake_mon.analysis import delay
from drake_mon.analysis.error_dynamics import model_for
from drake_mon.scenario import load_scenario


def test_a_large_network_is_analysed_in_a_forked_process_to_the_same_dict():
    """verify_20uav (59 error states ≥ BACKGROUND_STATES): the analysis runs in a pool
    process and returns the in-place dict exactly (τ* of both graphs included), then the
    process is gone; the margins are the recorded ones."""
    scenario = load_scenario("diagrams/verify_20uav.yaml")
    n_error = model_for(scenario).n_error
    assert n_error >= delay.BACKGROUND_STATES
    started = delay.start_delay_analysis(scenario, n_error)
    assert started._pool is not None
    here = delay.delay_analysis(scenario)
    there = started.result()
    assert started._pool is None
    seconds = there.pop("seconds"), here.pop("seconds")
    assert all(s > 0 for s in seconds)
    assert there == here
    taus = sorted(g["tau_star"] for g in there["graphs"])
    assert abs(taus[0] - 0.5606723912356921) < 1e-12
    assert abs(taus[1] - 1.6085213614095957) < 1e-12


def test_small_networks_and_daemonic_processes_analyse_in_place(monkeypatch):
    """Below BACKGROUND_STATES, or in a daemonic process (a campaign's worker), no process is
    started and the result is the analysis itself; cancel before any result is harmless."""
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    n_error = model_for(scenario).n_error
    started = delay.start_delay_analysis(scenario, n_error)
    assert n_error < delay.BACKGROUND_STATES and started._pool is None
    started.cancel()
    got, want = started.result(), delay.delay_analysis(scenario)
    got.pop("seconds"), want.pop("seconds")
    assert got == want
    monkeypatch.setattr(multiprocessing.current_process(), "daemon", True, raising=False)
    assert delay.start_delay_analysis(scenario, 10 ** 3)._pool is None


def test_a_cancelled_analysis_ends_its_process():
    scenario = load_scenario("diagrams/verify_20uav.yaml")
    started = delay.start_delay_analysis(scenario, delay.BACKGROUND_STATES)
    pool = started._pool
    started.cancel()
    assert started._pool is None and pool._state != "RUN"
