"""Theorem 1's constants (drake_mon/analysis/theorem1.py) written out by hand from Appendix B
and the module's discrepancy notes, at a set of gains where (32) is feasible (the proof's own
gains at b = 40) and where it is not (the paper's gains): every closed-form constant, both
conditions and their reasons, the bound (21) and the choice of T. The SDP's answer (δ, c̄₃, β)
is the input of the closed forms; the SDP itself is tested in test_analysis.py."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from drake_mon.analysis.error_dynamics import paper_coordinates
from drake_mon.analysis.theorem1 import (appendix_b_gains, best_T, bound_21,
                                         condition_20_for_no_gains, theorem1,
                                         theorem1_for_scenario)

N, N_L, MU, T = 3, 1, 1.0, 0.5
BOUNDS = dict(gamma_dot_max=0.3, gamma_ddot_max=0.1, gamma_dot_d_max=0.25,
              gamma_ddot_d_max=0.1)


def _gamma_bar(a, b, n, mu, T):
    r = a / b * n
    return r * mu / (1 + r * T) ** 2


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture
def feasible():
    g = appendix_b_gains(N, 40.0, MU, T)
    return g, theorem1(N, N_L, g["a"], g["b"], g["k"], MU, T, x0_norm=0.02, **BOUNDS)


def test_the_proofs_gains():
    g = appendix_b_gains(N, 40.0, MU, T)
    a = 40.0 / 3
    assert g["a"] == pytest.approx(a) and g["b"] == 40.0
    assert g["k"] == pytest.approx(_gamma_bar(a, 40.0, 3, MU, T) / (4 * 40.0 * 3))


def test_closed_form_constants_by_hand(feasible):
    g, th = feasible
    a, b, k = g["a"], g["b"], g["k"]
    assert th.lmi_32_feasible
    gb = _gamma_bar(a, b, N, MU, T)
    assert th.gamma_bar_lambda == pytest.approx(gb, rel=1e-12)
    assert th.gamma_bar_lambda_as_printed == pytest.approx(gb / T, rel=1e-12)
    c3, beta, delta = th.lmi.c3, th.lmi.beta, th.lmi.delta
    assert (th.c3, th.c4, th.beta, th.delta) == (c3, c3, beta, delta)
    lam = delta * gb
    assert th.lambda_tc == pytest.approx(lam, rel=1e-9)
    assert th.delta_max == pytest.approx(N_L / N / (4 * b))
    assert th.lambda_tc_bound == pytest.approx(N_L / N / (4 * b) * gb)
    c1 = min(c3 / (2 * N), c3 * b / (2 * a * N))
    # Khalil's Lemma 4.14 with k_λ = e^{γ̄_λT} (the PE window's bound; discrepancy 11).
    assert th.k_lambda == pytest.approx(math.exp(gb * T), rel=1e-12)
    c2 = math.exp(2 * gb * T) * c3 / (2 * gb)
    a2k2 = a ** 2 / k ** 2
    w_min, w_max = min(c1, beta / 2, a2k2), max(c2, beta / 2, a2k2 * N / N_L)
    eta = beta * math.sqrt(N) + 2 * a2k2 * (N / N_L) * math.sqrt(N - N_L)
    eta_printed = beta * math.sqrt(N) + 2 * a2k2 * (N_L / N) * math.sqrt(N - N_L)
    S = paper_coordinates(N, [0], a, b, k)
    nS, nSi = np.linalg.norm(S, 2), np.linalg.norm(np.linalg.inv(S), 2)
    kappa1 = nSi * math.sqrt(w_max / w_min) * nS
    kappa2 = nSi * eta / (2 * lam * w_min)
    kappa2_printed = nSi * math.sqrt(w_max / w_min) * eta_printed / (2 * gb * w_min)
    for name, value in [("c1", c1), ("c2", c2), ("w_min", w_min), ("w_max", w_max),
                        ("eta", eta), ("eta_as_printed", eta_printed), ("norm_S", nS),
                        ("norm_S_inv", nSi), ("kappa1", kappa1), ("kappa2", kappa2),
                        ("kappa2_as_printed", kappa2_printed)]:
        assert getattr(th, name) == pytest.approx(value, rel=1e-9, abs=0), name
    # (19) holds (0.25 < 0.3); (20): max(0.02, 0.1) against the smaller of the two bounds.
    rhs = min((0.3 - 0.25) / (kappa1 + kappa2), 0.1 / (3 * b * kappa1 + 3 * b * kappa2 + 1))
    assert th.condition_19 and th.condition_20_lhs == 0.1
    # (abs=0: pytest.approx's default absolute tolerance, 1e-12, would accept any value of
    # this size, 1.3e-16.)
    assert th.condition_20_rhs == pytest.approx(rhs, rel=1e-9, abs=0)
    assert not th.condition_20
    assert (th.mu, th.T, th.x0_norm, th.n, th.n_l) == (MU, T, 0.02, N, N_L)
    # Its gain-free necessary condition fails: 0.1 ≥ 0.3 − 0.25.
    assert th.condition_20_necessary == ("(20) fails for every gain: max(‖x_TC(0)‖, γ̈_d,max) "
                                         "= 0.1 ≥ γ̇_i,max − γ̇_d,max = 0.05 (κ₁ ≥ 1)")
    assert th.condition_20_impossible
    assert th.condition_20_reason.startswith(th.condition_20_necessary + "; (20) fails at the "
                                             "certifying δ: max(‖x_TC(0)‖, γ̈_d,max) = 0.1 is "
                                             "not below ")
    s = th.summary()
    assert s["lmi_32_feasible"] is True and s["condition_20_impossible"] is True
    assert s["kappa1"] == th.kappa1 and s["lmi"] == th.lmi.summary() and s["n_l"] == N_L


def test_condition_20_can_hold_with_small_errors_and_a_slow_desired_pace(feasible):
    g, _ = feasible
    # κ₁ ≈ 2.5e6 and κ₂ ≈ 6.4e12 here: (20) asks for errors below 1e-13.
    loose = dict(gamma_dot_max=0.9, gamma_ddot_max=1e6, gamma_dot_d_max=0.1,
                 gamma_ddot_d_max=1e-16)
    th = theorem1(N, N_L, g["a"], g["b"], g["k"], MU, T, x0_norm=1e-16, **loose)
    rhs = min(0.8 / (th.kappa1 + th.kappa2), 1e6 / (3 * 40 * (th.kappa1 + th.kappa2) + 1))
    assert th.condition_20_rhs == pytest.approx(rhs, rel=1e-9, abs=0)
    assert th.condition_20 and th.condition_20_reason == "" and th.condition_20_necessary == ""
    assert not th.condition_20_impossible
    # Just above the bound, it fails (and says so with both numbers).
    th = theorem1(N, N_L, g["a"], g["b"], g["k"], MU, T, x0_norm=1.01 * rhs, **loose)
    assert not th.condition_20 and th.condition_20_lhs == pytest.approx(1.01 * rhs)
    assert f"is not below {rhs:.3g}" in th.condition_20_reason
    # The second necessary bound: γ̈_i,max/(3b + 1) = 0.5/121.
    th = theorem1(N, N_L, g["a"], g["b"], g["k"], MU, T, x0_norm=0.01,
                  **dict(loose, gamma_ddot_max=0.5))
    assert th.condition_20_necessary == ("(20) fails for every a, k at b = 40: max(‖x_TC(0)‖, "
                                         "γ̈_d,max) = 0.01 ≥ γ̈_i,max/(3b + 1) = 0.00413 "
                                         "(κ₁ ≥ 1, κ₂ > 0)")


def test_where_32_is_infeasible_there_are_no_constants():
    th = theorem1(3, 1, 1.75, 4.25, 0.6, MU, T, x0_norm=0.02, **BOUNDS)
    assert not th.lmi_32_feasible
    for name in ("c1", "c2", "c3", "c4", "beta", "delta", "lambda_tc", "w_min", "w_max", "eta",
                 "kappa1", "kappa2", "kappa2_as_printed", "condition_20_rhs"):
        assert getattr(th, name) is None, name
    assert not th.condition_20
    assert "(32) is infeasible, so there are no κ₁, κ₂: " + th.lmi.reason in \
        th.condition_20_reason
    # Still given: the gain-free numbers.
    assert th.gamma_bar_lambda == pytest.approx(_gamma_bar(1.75, 4.25, 3, MU, T))
    assert th.delta_max == pytest.approx(1 / 3 / 17.0)


def test_condition_19_fails_when_the_desired_pace_may_exceed_the_vehicles():
    th = theorem1(3, 1, 1.75, 4.25, 0.6, MU, T, x0_norm=0.0,
                  **dict(BOUNDS, gamma_dot_d_max=0.3))
    assert not th.condition_19 and th.condition_20_impossible
    assert th.condition_20_reason.startswith("(19) fails: γ̇_d,max = 0.3 ≥ γ̇_i,max = 0.3; ")
    assert th.condition_20_reason.count("(19) fails") == 1
    assert th.condition_20_reason.split("; ")[1].startswith(
        "(20) fails for every a, k at b = 4.25: max(‖x_TC(0)‖, γ̈_d,max) = 0.1 ≥ ")
    assert condition_20_for_no_gains(0.0, 0.3, 0.3, 0.0) == \
        "(19) fails: γ̇_d,max = 0.3 ≥ γ̇_i,max = 0.3"
    assert condition_20_for_no_gains(0.01, 0.3, 0.25, 0.02) == ""
    assert condition_20_for_no_gains(0.05, 0.3, 0.25, 0.02).startswith(
        "(20) fails for every gain: max(‖x_TC(0)‖, γ̈_d,max) = 0.05 ≥ ")
    # At equality it fails too (0.25 = 0.5 − 0.25 exactly in binary).
    assert condition_20_for_no_gains(0.25, 0.5, 0.25, 0.0).startswith("(20) fails for every gain")
    assert condition_20_for_no_gains(0.2499, 0.5, 0.25, 0.0) == ""


def test_bound_21_and_the_best_window():
    t = np.array([0.0, 1.0, 4.0])
    np.testing.assert_allclose(bound_21(t, 0.5, 0.1, 2.0, 3.0, 0.25),
                               2.0 * 0.5 * np.exp(-0.25 * t) + 3.0 * 0.1)
    # μ(T) = min(1, T/2): γ̄_λ(T) = rμ/(1+rT)² with r = (a/b)n = 1 is largest at T = 1
    # among the grid (T/2/(1+T)² grows up to T = 1, then decreases).
    Ts = [0.25, 0.5, 1.0, 2.0, 4.0]
    T_best, mu, g = best_T(lambda T: min(1.0, T / 2), 1.0, 3.0, 3, Ts)
    assert (T_best, mu) == (1.0, 0.5) and g == pytest.approx(0.5 / 4)
    assert best_T(lambda T: 0.0, 1.0, 3.0, 3, Ts) == (None, 0.0, 0.0)
    # A window with μ = 0 is passed over, not the end of the search.
    assert best_T(lambda T: 0.0 if T < 0.3 else min(1.0, T / 2), 1.0, 3.0, 3, Ts)[0] == 1.0


def test_for_a_scenario_the_leaders_and_gains_are_the_scenarios():
    from drake_mon.scenario import load_scenario
    s = load_scenario("diagrams/five_uav_two_leaders.yaml")
    th = theorem1_for_scenario(s, MU, T, 0.02)
    c = s.coordination
    assert (th.n, th.n_l, th.a, th.b, th.k) == (5, 2, c.a, c.b, c.k)
    S = paper_coordinates(5, s.leaders, c.a, c.b, c.k)
    assert th.norm_S == pytest.approx(np.linalg.norm(S, 2), rel=1e-12)
    assert th.condition_19 == (c.gamma_dot_d_max < c.gamma_dot_max)


def _stub_lmi(c3, beta, delta, g):
    return SimpleNamespace(feasible=True, c3=c3, beta=beta, delta=delta, lambda_tc=delta * g,
                           reason="", summary=lambda: {})


@pytest.mark.parametrize("n_l", [1, 2])
@pytest.mark.parametrize("a, b, k, c3, beta", [
    (2.0, 1.0, 1.0, 1.0, 0.1),      # c̄₁ = c̄₃b/(2an) < c̄₃/(2n); w_min = β/2; w_max = (a²/k²)n/n_l
    (2.0, 1.0, 1.0, 100.0, 40.0),   # w_min = a²/k²; w_max = c̄₂
    (0.5, 1.0, 1.0, 1.0, 1000.0),   # c̄₁ = c̄₃/(2n); w_max = β/2
])
def test_closed_forms_wherever_each_term_is_the_active_one(monkeypatch, a, b, k, c3, beta, n_l):
    """The closed forms at given (δ, c̄₃, β), (32)'s answer stubbed: gains and answers chosen so
    that each term of the min and max of c̄₁, w_min, w_max is the one that counts."""
    import drake_mon.analysis.theorem1 as mod
    g = _gamma_bar(a, b, N, MU, T)
    delta = 0.5 * n_l / N / (4 * b)
    monkeypatch.setattr(mod, "lmi32", lambda *args, **kw: _stub_lmi(c3, beta, delta, g))
    # γ̈_i,max small enough that (20)'s second bound is the one that counts.
    loose = dict(gamma_dot_max=0.9, gamma_ddot_max=0.05, gamma_dot_d_max=0.1,
                 gamma_ddot_d_max=1e-3)
    th = theorem1(N, n_l, a, b, k, MU, T, x0_norm=1e-3, **loose)
    assert th.n_l == n_l
    c1 = min(c3 / (2 * N), c3 * b / (2 * a * N))
    c2 = math.exp(2 * g * T) * c3 / (2 * g)  # k_λ² c̄₃/(2γ̄_λ), k_λ = e^{γ̄_λT}
    a2k2 = a * a / (k * k)
    w_min, w_max = min(c1, beta / 2, a2k2), max(c2, beta / 2, a2k2 * N / n_l)
    eta = beta * math.sqrt(N) + 2 * a2k2 * (N / n_l) * math.sqrt(N - n_l)
    eta_printed = beta * math.sqrt(N) + 2 * a2k2 * (n_l / N) * math.sqrt(N - n_l)
    S = paper_coordinates(N, list(range(n_l)), a, b, k)
    nS, nSi = np.linalg.norm(S, 2), np.linalg.norm(np.linalg.inv(S), 2)
    lam = delta * g
    kappa1 = nSi * math.sqrt(w_max / w_min) * nS
    kappa2 = nSi * eta / (2 * lam * w_min)
    rhs = min(0.8 / (kappa1 + kappa2), 0.05 / (3 * b * kappa1 + 3 * b * kappa2 + 1))
    assert rhs < 0.8 / (kappa1 + kappa2)
    expected = dict(c1=c1, c2=c2, c3=c3, c4=c3, beta=beta, delta=delta, lambda_tc=lam,
                    w_min=w_min, w_max=w_max, eta=eta, eta_as_printed=eta_printed, kappa1=kappa1,
                    kappa2=kappa2, condition_20_rhs=rhs,
                    kappa2_as_printed=nSi * math.sqrt(w_max / w_min) * eta_printed
                    / (2 * g * w_min))
    for name, value in expected.items():
        assert getattr(th, name) == pytest.approx(value, rel=1e-12, abs=0), name
    assert th.condition_20 == (1e-3 < rhs)


def test_an_asked_delta_is_the_one_evaluated(feasible):
    g, th = feasible
    half = 0.5 * th.delta_max
    at = theorem1(N, N_L, g["a"], g["b"], g["k"], MU, T, x0_norm=0.02, delta=half, **BOUNDS)
    assert at.lmi_32_feasible and at.delta == pytest.approx(half, rel=1e-9)
    assert at.lambda_tc == pytest.approx(half * at.gamma_bar_lambda, rel=1e-9)
    from drake_mon.scenario import load_scenario
    s = load_scenario("diagrams/paper_3uav.yaml")
    assert theorem1_for_scenario(s, MU, T, 0.02, delta=1e-4).lmi.requested_delta == 1e-4


def test_k_lambda_is_needed_on_a_switching_schedule():
    """Khalil's Lemma 4.14 needs ‖Φ(t, τ)‖ ≤ k_λe^{−γ̄_λ(t−τ)} for φ̇ = −(a/b)L̄(t)φ (28). On the
    5-UAV schedule an initial φ in the null space of the first graph's L̄ does not move over
    that graph's 2 s, so k_λ = 1 (the paper) fails; k_λ = e^{γ̄_λT} (the PE window's bound) holds
    for every (t, τ) of a grid over two periods."""
    from drake_mon.analysis import graphs
    from drake_mon.analysis.lmi32 import k_lambda_of
    from drake_mon.analysis.linalg import expm
    from drake_mon.scenario import load_scenario

    sc = load_scenario("diagrams/five_uav_two_leaders.yaml")
    sig = graphs.schedule_signal(sc.network, sc.names)
    c = sc.coordination
    n = sc.n
    Ts = np.linspace(2.0, 8.0, 13)
    T, mu, gb = best_T(lambda t: graphs.mu(sig, t), c.a, c.b, n, Ts)
    assert gb > 0
    k_lam = k_lambda_of(gb, T)
    assert k_lam == pytest.approx(math.exp(gb * T)) and k_lam > 1
    Q = graphs.helmert_q(n)
    Lbars = [graphs.reduced_laplacian(graphs.laplacian(A), Q) for A in sig.adjacency]
    w, V = np.linalg.eigh(Lbars[0])
    phi0 = V[:, 0]
    assert w[0] == pytest.approx(0.0, abs=1e-12)  # the first graph alone is disconnected
    phi2 = expm(-(c.a / c.b) * Lbars[0] * sig.durations[0]) @ phi0
    ratio = np.linalg.norm(phi2) / np.linalg.norm(phi0)
    assert ratio == pytest.approx(1.0, abs=1e-9)
    assert ratio > math.exp(-gb * sig.durations[0])  # k_λ = 1 is violated
    assert ratio <= k_lam * math.exp(-gb * sig.durations[0])
    # ‖Φ(t, τ)‖e^{γ̄_λ(t−τ)} ≤ k_λ over a grid of (τ, t) on two periods (steps of 0.25 s).
    h = 0.25
    epoch = [int(np.searchsorted(sig.times, (s * h) % sig.period, side="right")) - 1
             for s in range(int(2 * sig.period / h))]
    steps = [expm(-(c.a / c.b) * Lbars[j] * h) for j in epoch]
    worst = 0.0
    for i in range(len(steps)):
        Phi = np.eye(n - 1)
        for j in range(i, len(steps)):
            Phi = steps[j] @ Phi
            worst = max(worst, np.linalg.norm(Phi, 2) * math.exp(gb * (j - i + 1) * h))
    assert 1.0 < worst <= k_lam


@pytest.mark.slow
def test_bound_21_lies_above_a_simulated_run_where_32_holds(tmp_path):
    """The proof's gains at b = 60 on the paper mission (rate-limited pace law: (18) holds):
    (32) is feasible with k_λ = e^{γ̄_λT}, and the bound (21) with those κ₁, κ₂, λ_TC lies
    above the simulated ‖x_TC(t)‖ (a step of 0.01 s: b·h must stay inside RK2's region)."""
    import dataclasses

    from pydrake.systems.analysis import SimulatorConfig

    from drake_mon.reports.verify import verify
    from drake_mon.mission import simulate
    from drake_mon.planning.reference import offset_path_plan
    from drake_mon.scenario import load_scenario

    sc = load_scenario("diagrams/paper_3uav.yaml")
    g = appendix_b_gains(3, 60.0, 0.36, 0.8)
    sc = dataclasses.replace(
        sc, t_final=30.0, simulator=SimulatorConfig(integration_scheme="runge_kutta2",
                                                     max_step_size=0.01,
                                                     use_error_control=False),
        coordination=dataclasses.replace(sc.coordination, a=g["a"], b=60.0, k=g["k"]))
    assert sc.coordination.pace_law == "rate_limited"
    log = simulate(sc, offset_path_plan(sc), t_final=30.0)
    r = verify(sc, samples=3, log=log)
    assert r.lmi_32_feasible and r.k_lambda > 1
    sim = r.simulation
    assert sim.gamma_dot_d_jump is None
    assert sim.sup_gamma_ddot_d_observed <= sc.coordination.gamma_ddot_d_max
    assert sim.bound_theorem1 is not None and sim.theorem1_bound_above_simulation
    assert np.all(sim.bound_theorem1 >= sim.x_tc_norm)
    # The bound with the paper's k_λ = 1 has smaller constants; the corrected one is the
    # larger (c̄₂ grows by k_λ²).
    th1 = r.theorem1
    assert th1["c2"] == pytest.approx(th1["k_lambda"] ** 2 * th1["c3"]
                                      / (2 * th1["gamma_bar_lambda"]))
