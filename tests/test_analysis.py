"""Verification package: graph tools, Theorem 1, error dynamics, SDP and SOS certificates."""

import math

import numpy as np
import pytest

from drake_mon.analysis import certificates as cert
from drake_mon.analysis import graphs, sos
from drake_mon.analysis.error_dynamics import CoordinationModel, paper_coordinates
from drake_mon.analysis.linalg import expm
from drake_mon.analysis import lmi32 as lmi
from drake_mon.analysis.theorem1 import appendix_b_gains, gamma_bar_lambda, theorem1
from drake_mon.scenario import CoordinationConfig, load_scenario


def adj(n, edges):
    A = np.zeros((n, n))
    for i, j in edges:
        A[i, j] = A[j, i] = 1.0
    return A


# ---------------------------------------------------------------- graphs
@pytest.mark.parametrize("n", range(2, 51))
def test_q_identities(n):
    Q = graphs.helmert_q(n)
    assert Q.shape == (n - 1, n)
    np.testing.assert_allclose(Q @ np.ones(n), 0, atol=1e-12)
    np.testing.assert_allclose(Q @ Q.T, np.eye(n - 1), atol=1e-12)
    np.testing.assert_allclose(Q.T @ Q, np.eye(n) - np.ones((n, n)) / n, atol=1e-12)


def test_reduced_laplacian_spectrum_is_laplacian_without_zero():
    A = adj(5, [(0, 1), (1, 2), (2, 3), (3, 4), (0, 4), (1, 3)])
    L = graphs.laplacian(A)
    w = np.linalg.eigvalsh(L)
    np.testing.assert_allclose(np.linalg.eigvalsh(graphs.reduced_laplacian(L)), w[1:],
                               atol=1e-12)


FOUR = graphs.GraphSignal(np.array([0.0, 1.0]),
                          np.array([adj(4, [(0, 1), (2, 3)]), adj(4, [(1, 2)])]), 2.0, True)


def test_mu_hand_computed_switching():
    # Each graph is disconnected, their union (the path 1-2-3-4) is connected.
    assert all(len(graphs.components(A)) > 1 for A in FOUR.adjacency)
    assert len(graphs.components(FOUR.union())) == 1
    # A window of 1 s starting at a switch sees one disconnected graph: μ(1) = 0.
    assert graphs.mu(FOUR, 1.0) == pytest.approx(0.0, abs=1e-12)
    # T = 2: every window sees 1 s of each graph, ∫L̄ = Q(L1 + L2)Qᵀ, λ_min = λ₂(P4) = 2 − √2.
    assert graphs.mu(FOUR, 2.0) == pytest.approx((2 - math.sqrt(2)) / 8, rel=1e-12)
    # T = 1.5: the worst window has 1 s of one graph and 0.5 s of the other.
    L1, L2 = (graphs.reduced_laplacian(graphs.laplacian(A)) for A in FOUR.adjacency)
    worst = min(np.linalg.eigvalsh(L1 + 0.5 * L2)[0], np.linalg.eigvalsh(0.5 * L1 + L2)[0])
    assert graphs.mu(FOUR, 1.5) == pytest.approx(worst / (4 * 1.5), rel=1e-10)
    T_min, reason = graphs.smallest_T(FOUR, tol=1e-4)
    assert reason is None and T_min == pytest.approx(1.0, abs=2e-4)
    assert graphs.mu(FOUR, T_min + 1e-3) > 0


def test_mu_complete_graph_is_one():
    K = graphs.GraphSignal(np.zeros(1), (np.ones((6, 6)) - np.eye(6))[None], 0.1, True)
    assert graphs.mu(K, 0.3) == pytest.approx(1.0)
    assert graphs.smallest_T(K) == (0.0, None)


def test_disconnected_schedule_mu_zero_with_reason():
    s = graphs.GraphSignal(np.array([0.0, 1.0]),
                           np.array([adj(4, [(0, 1)]), adj(4, [(2, 3)])]), 2.0, True)
    for T in (0.5, 2.0, 10.0):
        assert graphs.mu(s, T) == 0.0
    T_min, reason = graphs.smallest_T(s)
    assert T_min is None and "disconnected" in reason and "{0, 1}" in reason


def test_schedule_signal_and_recorded_run_agree():
    sc = load_scenario("diagrams/verify_4uav_switching.yaml")
    s = graphs.schedule_signal(sc.network, sc.names)
    assert s.periodic and s.period == pytest.approx(2.0)
    np.testing.assert_array_equal(s.adjacency[0], FOUR.adjacency[0])
    # A finite record of 10 periods has the same μ(T) as the periodic schedule.
    times = np.concatenate([s.times + 2.0 * r for r in range(10)])
    run = graphs.run_signal(times, np.concatenate([s.adjacency] * 10), 20.0)
    for T in (1.5, 2.0, 3.0):
        assert graphs.mu(run, T) == pytest.approx(graphs.mu(s, T), rel=1e-9)


def test_sampled_dropouts_worst_case_below_expected():
    sc = load_scenario("diagrams/paper_3uav.yaml")
    sigs = graphs.sampled_signals(sc.network, sc.names, [1, 2, 3], 60.0)
    e = graphs.expected_signal(sc.network, sc.names)
    p = 1 - sc.network.dropout_probability
    assert graphs.mu(e, 1.0) == pytest.approx(p)  # E[L̄] = p L̄_complete, λ_min = p·n
    worst = min(graphs.mu(s, 1.0) for s in sigs)
    assert 0 < worst < p
    # One update can lose every link: μ at one update period is 0 for some sample.
    assert min(graphs.mu(s, 0.1) for s in sigs) == 0.0


# ---------------------------------------------------------------- error dynamics
def test_error_dynamics_from_blocks_match_appendix_a():
    """The blocks' error dynamics, in the paper's x̄_TC = S x_TC, are Eq. 30 (homogeneous part)."""
    n, leaders, a, b, k = 4, [0], 1.75, 4.25, 0.6
    model = CoordinationModel(n, leaders, CoordinationConfig(a=a, b=b, k=k))
    A = adj(n, [(0, 1), (1, 2), (2, 3), (0, 3)])
    ed = model.error_dynamics(A)
    assert ed.invariance_residual < 1e-12
    S = paper_coordinates(n, leaders, a, b, k)
    Abar = S @ ed.A @ np.linalg.inv(S)
    Q = graphs.helmert_q(n)
    L = graphs.laplacian(A)
    Lb = Q @ L @ Q.T
    C = np.eye(n)[:, 1:]
    m = n - 1
    # Eq. 30 (typed here only to check the blocks against the paper).
    r1 = np.hstack([-(a / b) * Lb + (b * k / a) * Q @ C @ C.T @ Q.T, (a / b) * Lb @ Q,
                    b * Q @ C])
    r2 = np.hstack([-(a / b) * L @ Q.T + (b * k / a) * C @ C.T @ Q.T,
                    -(b * np.eye(n) - (a / b) * L), b * C])
    CQQC = C.T @ Q.T @ Q @ C
    r3 = np.hstack([-(b * k * k / (a * a)) * CQQC @ C.T @ Q.T, np.zeros((m, n)),
                    -(k * b / a) * CQQC])
    A30 = np.vstack([r1, r2, r3])
    # The blocks' dynamics in the paper's coordinates are Eq. 30 entry by entry (with S's
    # third block row as derived, see paper_coordinates).
    np.testing.assert_allclose(Abar, A30, atol=1e-12)


def test_single_graph_rate_is_spectral_abscissa_and_cqlf_reaches_it():
    model = CoordinationModel(3, [2], CoordinationConfig(a=1.75, b=4.25, k=0.6))
    ed = model.error_dynamics(np.ones((3, 3)) - np.eye(3))
    exact = -cert.spectral_abscissa(ed.A)
    c = cert.best_common_rate([ed.A], ed.E, solver="clarabel")
    assert 0.95 * exact <= c.rate <= exact + 1e-9
    # Re-check independent of the certificate object: P ≻ 0 and AᵀP + PA + 2λP ⪯ 0.
    P = c.P
    assert np.linalg.eigvalsh(P)[0] > 0
    assert np.linalg.eigvalsh(ed.A.T @ P + P @ ed.A + 2 * c.rate * P)[-1] <= 1e-9 * np.linalg.norm(P)


def test_no_cqlf_for_chain_star_switching():
    """Two connected graphs, yet no common quadratic V: the SDP says so instead of a rate."""
    sc = load_scenario("diagrams/verify_5uav.yaml")
    c_ = sc.coordination
    model = CoordinationModel(sc.n, sc.leaders, c_)
    s = graphs.schedule_signal(sc.network, sc.names)
    modes = [model.error_dynamics(A).A for A in s.adjacency]
    assert all(cert.spectral_abscissa(A) < 0 for A in modes)
    c = cert.best_common_rate(modes, solver="clarabel")
    assert c.rate == 0.0 and "no common quadratic" in c.message
    exact = cert.exact_periodic_rate(modes, s.durations)["rate"]
    sw = cert.best_periodic_rate(modes, s.durations, pieces=1, upper=exact)
    assert 0.95 * exact <= sw.rate <= exact + 1e-9


def test_periodic_certificate_for_disconnected_modes():
    model = CoordinationModel(4, [0], CoordinationConfig(a=1.75, b=4.25, k=0.6))
    dyn = [model.error_dynamics(A) for A in FOUR.adjacency]
    modes = [d.A for d in dyn]
    # Each mode is only marginally stable: no common quadratic Lyapunov function.
    assert all(cert.spectral_abscissa(A) > -1e-9 for A in modes)
    assert cert.best_common_rate(modes).rate == 0.0
    exact = cert.exact_periodic_rate(modes, FOUR.durations)["rate"]
    c = cert.best_periodic_rate(modes, FOUR.durations, dyn[0].E, pieces=2, solver="clarabel",
                                upper=exact, max_solves=5)
    assert 0 < c.rate <= exact + 1e-9
    plist = cert._periodic_pieces(modes, FOUR.durations, 2)
    assert cert.periodic_rate_of(c.P, plist) >= c.rate
    # The certificate is a P(t) for every t, not only at the nodes: AᵀP + PA + Ṗ + 2λP ⪯ 0 and
    # P ≻ 0 inside the pieces (Ṗ by central differences), P continuous at the nodes, and the
    # proved eigenvalue bounds of κ₁ hold.
    top, bottom = cert.periodic_bounds(c.P, plist, c.rate)
    for j, (A, h, _) in enumerate(plist):
        end = cert.periodic_p_of_t(c.P, plist, c.rate, j, h)
        np.testing.assert_allclose(end, c.P[(j + 1) % len(c.P)], rtol=1e-8,
                                   atol=1e-8 * np.abs(end).max())
        for s in np.linspace(0.05, 0.95, 7) * h:
            P = cert.periodic_p_of_t(c.P, plist, c.rate, j, s)
            eps = 1e-5 * h
            Pd = (cert.periodic_p_of_t(c.P, plist, c.rate, j, s + eps)
                  - cert.periodic_p_of_t(c.P, plist, c.rate, j, s - eps)) / (2 * eps)
            w = np.linalg.eigvalsh(P)
            assert bottom * (1 - 1e-9) <= w[0] and w[-1] <= top * (1 + 1e-9)
            lyap = A.T @ P + P @ A + Pd + 2 * c.rate * P
            assert np.linalg.eigvalsh(lyap)[-1] <= 1e-6 * w[-1]


def test_periodic_certificate_five_uav_schedule():
    """The notebook's case: two disconnected graphs alternating every 2 s (Floquet rate
    0.113 1/s). A P(t) linear between nodes certified nothing with 4 pieces per epoch; the
    flow-exact P(t) certifies within the bisection tolerance of the exact rate."""
    sc = load_scenario("diagrams/five_uav_two_leaders.yaml")
    c_ = sc.coordination
    model = CoordinationModel(sc.n, sc.leaders, c_)
    s = graphs.schedule_signal(sc.network, sc.names)
    dyn = [model.error_dynamics(A) for A in s.adjacency]
    modes = [d.A for d in dyn]
    exact = cert.exact_periodic_rate(modes, s.durations)["rate"]
    assert exact == pytest.approx(0.1129, abs=1e-3)
    c = cert.best_periodic_rate(modes, s.durations, dyn[0].E, upper=exact)
    assert 0.95 * exact <= c.rate <= exact + 1e-12
    assert c.kappa1 >= 1 and c.kappa2 > 0


def test_mean_square_certificate_paper_network():
    model = CoordinationModel(3, [2], CoordinationConfig(a=1.75, b=4.25, k=0.6))
    h, keep = 0.1, 0.8
    gp = graphs.enumerate_graphs(np.ones((3, 3)) - np.eye(3), keep)
    assert sum(p for _, p in gp) == pytest.approx(1.0)
    trans = [expm(model.error_dynamics(A).A * h) for A, _ in gp]
    probs = [p for _, p in gp]
    exact = cert.exact_mean_square_rate(trans, probs, h)["rate"]
    c = cert.best_mean_square_rate(trans, probs, h)
    assert 0.9 * exact <= c.rate <= exact + 1e-9


def test_expm_matches_series():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(6, 6))
    S, term = np.eye(6), np.eye(6)
    for j in range(1, 60):
        term = term @ A / j
        S = S + term
    np.testing.assert_allclose(expm(A), S, rtol=1e-10, atol=1e-10)


# ---------------------------------------------------------------- Theorem 1
def test_gamma_bar_as_printed_exceeds_true_rate():
    """The printed γ̄_λ (extra 1/T) is not a lower bound: constant complete graph, small T."""
    a, b, n, T = 1.75, 4.25, 3, 0.1
    true_rate = (a / b) * n  # φ̇ = −(a/b)L̄φ with L̄ = nI
    assert gamma_bar_lambda(a, b, n, 1.0, T) <= true_rate
    assert gamma_bar_lambda(a, b, n, 1.0, T, as_printed=True) > true_rate


KW = dict(gamma_dot_max=0.3, gamma_ddot_max=0.1, gamma_dot_d_max=0.25, gamma_ddot_d_max=0.1,
          x0_norm=0.5)
COUNTER = dict(n=3, n_l=1, a=1e-4, b=0.2, k=1e-7, mu=1.0, T=0.1)
"""The issue's counterexample to "(32) holds for no gains"."""


def _brute_force_rate(terms, g, count=160):
    """The largest λ over a log grid of (c̄₃, β), by numpy alone (independent of the SDP)."""
    best = -math.inf
    for c3 in np.geomspace(1e-6, 1e4, count) * g:
        for beta in np.geomspace(1e-6, 1e6, count):
            best = max(best, lmi.rate_of(terms, c3, beta))
    return best


def test_lmi32_counterexample_is_feasible_and_agrees_with_the_eigenvalues():
    r = lmi.lmi32(**COUNTER)
    assert r.feasible and r.lambda_tc > 0 and r.c3 > 0 and r.beta > 0
    g = lmi.gamma_bar_lambda(COUNTER["a"], COUNTER["b"], 3, 1.0, 0.1)
    assert r.k_lambda == pytest.approx(math.exp(g * 0.1))  # k_λ = e^{γ̄_λT}
    terms = lmi.lmi32_terms(3, 1, COUNTER["a"], COUNTER["b"], COUNTER["k"], g, r.k_lambda)
    # At the returned (δ, c̄₃, β) the matrix of (32) is PSD (its smallest eigenvalue is zero to
    # rounding: λ_TC is the largest λ these c̄₃, β prove) ...
    M = terms.matrix(r.c3, r.beta, r.lambda_tc)
    w = np.linalg.eigvalsh(M)
    np.testing.assert_allclose(w, r.eigenvalues)
    assert w[0] >= -1e-12 * w[-1]
    # ... and not PSD a little beyond it.
    assert np.linalg.eigvalsh(terms.matrix(r.c3, r.beta, 1.001 * r.lambda_tc))[0] < 0
    assert r.delta == pytest.approx(r.lambda_tc / g)
    # No (c̄₃, β) of a dense grid does better: the SDP found the optimum.
    assert _brute_force_rate(terms, g) <= r.lambda_tc * (1 + 2e-3)
    # The evaluation, δ at 1 % of its limit with the printed c̄₃ = k/a, β = 2c̄₃/γ̄_λ:
    # smallest eigenvalue 2.7·10⁻⁵ > 0.
    dmax = 1 / 3 / (4 * 0.2)
    eig = lmi.paper_choice_eigenvalues(3, 1, 1e-4, 0.2, 1e-7, 1.0, 0.1, 0.01 * dmax)
    assert eig[0] == pytest.approx(2.7e-5, rel=0.02)
    assert lmi.lmi32(**COUNTER, delta=0.01 * dmax).feasible


def test_lmi32_infeasible_with_delta_near_its_limit():
    dmax = 1 / 3 / (4 * 0.2)
    near = lmi.lmi32(**COUNTER, delta=0.99 * dmax)
    assert not near.feasible and near.lambda_infeasible is not None
    assert "M₃₃" in near.reason  # exceeds the diagonal's bound (bk/a)(n_l/n)
    # With the proof's gains at b = 20 the diagonal allows δ up to the limit, yet the couplings
    # do not: the largest δ is 0.63 of it (0.89 with the paper's k_λ = 1), and at 0.99
    # infeasibility is proved by a Farkas certificate Z ⪰ 0, re-checked here with numpy.
    g = appendix_b_gains(3, 20.0, 1.0, 0.5)
    near = lmi.lmi32(3, 1, g["a"], 20.0, g["k"], 1.0, 0.5, delta=0.99 / 3 / 80)
    assert not near.feasible and "Farkas" in near.reason
    gb = lmi.gamma_bar_lambda(g["a"], 20.0, 3, 1.0, 0.5)
    terms = lmi.lmi32_terms(3, 1, g["a"], 20.0, g["k"], gb, near.k_lambda)
    cert_ = lmi.farkas_certificate(terms, 0.99 / 3 / 80 * gb)
    Z = cert_["Z"]
    assert np.linalg.eigvalsh(Z)[0] >= -1e-12
    S0, Sc, Sb = terms.pencil(0.99 / 3 / 80 * gb)
    assert np.sum(Z * S0) < 0 and np.sum(Z * Sc) <= 0 and np.sum(Z * Sb) <= 0
    best = lmi.lmi32(3, 1, g["a"], 20.0, g["k"], 1.0, 0.5)
    assert best.feasible and 0.6 < best.delta_fraction < 0.66
    assert best.lambda_infeasible is not None
    assert best.lambda_tc <= best.lambda_infeasible <= best.lambda_tc * 1.01
    paper_k = lmi.lmi32(3, 1, g["a"], 20.0, g["k"], 1.0, 0.5, k_lambda=1.0)
    assert paper_k.feasible and 0.85 < paper_k.delta_fraction < 0.95


def test_lmi32_with_the_proofs_gains_holds_for_large_b_only_when_c3_beta_are_searched():
    """Appendix B: a = b/n, k = γ̄_λ/(4bn), c̄₃ = k/a, β = 2c̄₃/γ̄_λ, δ < (n_l/n)/(4b) make (32)
    hold "for sufficiently large b". With those printed c̄₃, β it fails for every b (the Schur
    complement of M₃₃ in M₁₁ is c̄₃(1 − bk/(aγ̄)) − M₁₃²/M₃₃ < 0, M₁₃²/M₃₃ ≥ 2bc̄₃); with c̄₃ and β
    searched it holds from b ≈ 17.1 on (μ = 1, T = 0.5, n = 3; from b ≈ 11.4 with the paper's
    k_λ = 1, from b ≈ 7.0 with the printed γ̄_λ and k_λ = 1), and δ approaches the limit as b
    grows."""
    fractions = {}
    for b in (4.0, 10.0, 40.0, 400.0):
        g = appendix_b_gains(3, b, 1.0, 0.5)
        th = theorem1(3, 1, g["a"], b, g["k"], 1.0, 0.5, **KW)
        gb = th.gamma_bar_lambda
        terms = lmi.lmi32_terms(3, 1, g["a"], b, g["k"], gb, th.k_lambda)
        c3, beta = lmi.paper_choice(g["a"], g["k"], gb)
        M = terms.M(c3, beta)
        assert M[0, 0] - M[0, 2] ** 2 / M[2, 2] < 0
        for f in (0.01, 0.5, 0.99):
            assert lmi.paper_choice_eigenvalues(3, 1, g["a"], b, g["k"], 1.0, 0.5,
                                                f * th.delta_max)[0] < 0
        fractions[b] = th.lmi.delta_fraction if th.lmi.feasible else None
    assert fractions[4.0] is None and fractions[10.0] is None
    assert 0.9 < fractions[40.0] < fractions[400.0] < 1.0
    # The threshold in b under each form of the constants (the README's figures).
    def feasible_at(b, **form):
        gb = lmi.gamma_bar_lambda(b / 3, b, 3, 1.0, 0.5, as_printed=form.get("as_printed", False))
        return lmi.lmi32(3, 1, b / 3, b, gb / (12 * b), 1.0, 0.5, **form).feasible
    assert not feasible_at(17.0) and feasible_at(17.3)
    assert not feasible_at(11.3, k_lambda=1.0) and feasible_at(11.5, k_lambda=1.0)
    assert not feasible_at(6.9, as_printed=True) and feasible_at(7.1, as_printed=True)


def test_theorem1_constants_at_the_certifying_delta():
    g = appendix_b_gains(3, 40.0, 1.0, 0.5)
    th = theorem1(3, 1, g["a"], 40.0, g["k"], 1.0, 0.5, **KW)
    assert th.lmi_32_feasible
    assert th.c3 == th.lmi.c3 and th.beta == th.lmi.beta and th.c4 == th.c3
    assert th.lambda_tc == pytest.approx(th.delta * th.gamma_bar_lambda)
    assert th.lambda_tc < th.lambda_tc_bound
    assert th.c2 == pytest.approx(th.k_lambda ** 2 * th.c3 / (2 * th.gamma_bar_lambda))
    assert th.k_lambda == pytest.approx(math.exp(th.gamma_bar_lambda * 0.5)) and th.k_lambda > 1
    assert th.kappa1 >= 1 and th.kappa2 > 0 and th.condition_19
    # (20) with the paper's bounds cannot hold whatever the gains: γ̈_d,max = 0.1 is not below
    # γ̇_i,max − γ̇_d,max = 0.05 and κ₁ ≥ 1.
    assert not th.condition_20 and th.condition_20_impossible
    assert "for every gain" in th.condition_20_necessary
    assert th.condition_20_rhs < th.condition_20_lhs
    # Where (32) is infeasible there are no constants at all.
    paper = theorem1(3, 1, 1.75, 4.25, 0.6, 1.0, 0.5, **KW)
    assert not paper.lmi_32_feasible and paper.kappa1 is None and paper.lambda_tc is None
    # The paper's gains fail the diagonal: bk/a = 1.46 ≥ γ̄_λ (k > (a/b)²nμ for every μ ≤ 1).
    assert "M₁₁" in paper.lmi.reason and 0.6 > (1.75 / 4.25) ** 2 * 3


def test_lmi32_matches_brute_force_on_random_gains():
    rng = np.random.default_rng(3)
    for _ in range(6):
        n = int(rng.integers(3, 7))
        a, b = 10 ** rng.uniform(-1, 3), 10 ** rng.uniform(0, 3.5)
        mu, T = rng.uniform(0.2, 1.0), 10 ** rng.uniform(-1, 0.3)
        g = lmi.gamma_bar_lambda(a, b, n, mu, T)
        k = 10 ** rng.uniform(-3, -0.5) * (a / b) * g  # below the diagonal's bound bk/a < γ̄
        r = lmi.lmi32(n, 1, a, b, k, mu, T)
        brute = _brute_force_rate(lmi.lmi32_terms(n, 1, a, b, k, g, r.k_lambda), g,
                                  count=90)
        if r.feasible:
            assert brute <= r.lambda_tc * (1 + 2e-3)
        else:
            assert brute <= 0


def test_lmi32_command_reproduces_the_readme(capsys):
    from drake_mon.cli import main
    assert main(["lmi32", "--n", "3", "--leaders", "1", "--mu", "1", "--T", "0.1", "--a",
                 "1e-4", "--b", "0.2", "--k", "1e-7", "--delta-fraction", "0.01", "0.99"]) == 0
    out = capsys.readouterr().out
    assert "(32) FEASIBLE" in out and "smallest eigenvalue 2.7e-05 (holds)" in out
    assert "δ = 0.99 × limit: (32) infeasible" in out
    assert main(["lmi32", "--n", "3", "--leaders", "1", "--mu", "1", "--T", "0.5",
                 "--proof-gains", "--b", "10", "40"]) == 0
    out = capsys.readouterr().out.split("\n")
    assert "INFEASIBLE" in out[1] and "FEASIBLE" in out[3]
    assert main(["lmi32", "--n", "3", "--leaders", "3", "--mu", "1", "--T", "0.5",
                 "--proof-gains", "--b", "10"]) == 2
    assert "--leaders" in capsys.readouterr().err


# ---------------------------------------------------------------- SOS
def test_tracker_sos_holds_on_small_set_fails_with_backward_equilibrium():
    sc = load_scenario("diagrams/paper_3uav.yaml")
    ok = sos.tracker_decrease(sc.tracker, sc.limits, 1.5, radius=1.0,
                              heading_max=math.radians(45), omega_r_max=0.1)
    assert ok.holds and ok.margin > 0
    assert ok.details["sampled_min_minus_Vdot_over_rho"] > ok.details["epsilon"]
    bad = sos.tracker_decrease(sc.tracker, sc.limits, 1.5, radius=1.0, heading_max=math.pi)
    assert not bad.holds


def test_coordination_iss_sos_holds_below_rate_fails_above():
    model = CoordinationModel(3, [2], CoordinationConfig(a=1.75, b=4.25, k=0.6))
    ed = model.error_dynamics(np.ones((3, 3)) - np.eye(3))
    exact = -cert.spectral_abscissa(ed.A)
    ok = sos.coordination_iss([ed.A], ed.E, 0.5 * exact)
    assert ok.holds and ok.details["dissipation_max_eigenvalue"] < 0
    assert ok.details["P_min_eigenvalue"] > 0
    bad = sos.coordination_iss([ed.A], ed.E, 1.3 * exact)
    assert not bad.holds


# ---------------------------------------------------------------- verify (whole)
@pytest.fixture(scope="module")
def report_4uav():
    from drake_mon.reports.verify import verify
    return verify(load_scenario("diagrams/verify_4uav_switching.yaml"))


def test_verify_certified_between_closed_form_and_floquet(report_4uav):
    r = report_4uav
    assert r.stable and r.mu > 0 and r.verdict == "stable"
    assert 0.95 * r.exact_rate <= r.certified_rate <= r.exact_rate + 1e-9
    assert r.certified_rate_kind == "periodic"
    assert r.simulation.certified_bound_above_simulation is True
    # (32) is infeasible for these gains: no Theorem 1 constants, no bound (21) claimed.
    assert r.lmi_32_feasible is False and r.lambda_tc is None
    assert r.simulation.theorem1_bound_above_simulation is None
    assert r.simulation.bound_theorem1 is None
    assert any(m.startswith("(32) is infeasible for the scenario's gains") for m in r.messages)
    assert r.simulation.mu_of_run == pytest.approx(r.mu, rel=1e-6)


def test_verify_unstable_example_reported_unstable():
    from drake_mon.reports.verify import verify
    r = verify(load_scenario("diagrams/unstable_example.yaml"))
    assert r.mu > 0                         # the PE condition holds …
    assert r.stable is False                # … but the law is unstable
    assert r.verdict == "unstable" and r.floquet_spectral_radius > 1
    assert r.exact_rate < 0 and r.certified_rate is None
    assert any(m.startswith("UNSTABLE although the PE condition (9) holds")
               for m in r.messages)


def test_verify_disconnected_schedule():
    from drake_mon.reports.verify import verify
    r = verify(load_scenario("diagrams/verify_disconnected.yaml"))
    assert r.mu == 0.0 and r.T is None and r.stable is False
    assert any("μ = 0 because the union of all graphs is disconnected" in m
               for m in r.messages)


def test_verify_paper_bound_above_simulation(tmp_path):
    from drake_mon.cli import main
    from drake_mon.util.files import read_json
    assert main(["verify", "diagrams/paper_3uav.yaml", "-o", str(tmp_path)]) == 0
    r = read_json(tmp_path / "verify.json")
    for key in ("mu", "T", "lmi_32_feasible", "lambda_tc", "delta", "kappa1", "kappa2",
                "condition_19", "condition_20", "certified_rate", "certified_rate_solver",
                "exact_rate", "stable", "messages"):
        assert key in r
    assert r["exact_rate"] is None          # a random dropout process is not periodic
    assert r["lmi_32_feasible"] is False and r["condition_20"] is False
    assert r["theorem1"]["lmi"]["reason"].startswith("M₁₁ ≥ λD needs λ ≤ γ̄_λ/k_λ² − bk/a")
    text = " ".join(r["messages"])
    assert "b large enough" not in text and "(20) fails for every gain" in text
    assert r["certified_rate"] > 0
    assert (tmp_path / r["figure"]).stat().st_size > 10000
    # The figure says why Theorem 1's bound is missing (PNG text chunk written with it).
    from PIL import Image
    with Image.open(tmp_path / r["figure"]) as im:
        assert im.info["Description"].startswith("no bound: (32) infeasible for these gains")
        # ... and draws what is certified instead: the mean-square decay rate.
        assert "the certified decay rate is drawn instead" in im.info["Description"]
    from drake_mon.viz.verify_figures import certified_decay
    from types import SimpleNamespace
    best = next(c for c in r["certificates"] if c["kind"] == r["certified_rate_kind"])
    assert best["kappa1"] > 1 and best["kappa2"] is None
    sim = SimpleNamespace(bound_certified=None)
    assert certified_decay(SimpleNamespace(simulation=sim, **{k: r[k] for k in (
        "certified_rate", "certified_rate_kind", "certificates")})) == pytest.approx(
        (best["kappa1"], r["certified_rate"], "mean square"))
    # The delay curve samples τ from next to nothing up to τ_cert.
    curve = r["delay_margin"]["curve"]
    assert len(curve["tau"]) >= 10 and curve["tau"][0] < 0.05 * r["delay_margin"]["tau_cert"]
    # Both forms of γ̄_λ are recorded, the one used and the printed one (an extra 1/T).
    assert r["gamma_bar_lambda_as_printed"] == pytest.approx(r["gamma_bar_lambda"] / r["T"])
    assert r["k_lambda"] == pytest.approx(math.exp(r["gamma_bar_lambda"] * r["T"]))
    assert r["lmi_32_feasible_as_printed"] is not None
    assert any("the printed form with 1/T gives" in m for m in r["messages"])


def test_verify_reports_32_feasible_with_its_delta_and_20_at_that_delta(tmp_path):
    """Gains Theorem 1 covers on the paper's network (the proof's a = b/n, k = γ̄_λ/(4bn) at
    b = 60): verify says (32) is feasible, with the certifying δ, and (19)/(20) at that δ."""
    import dataclasses

    from drake_mon.reports.verify import verify
    sc = load_scenario("diagrams/paper_3uav.yaml")
    g = appendix_b_gains(3, 60.0, 0.36, 0.8)
    sc = dataclasses.replace(sc, coordination=dataclasses.replace(
        sc.coordination, a=g["a"], b=60.0, k=g["k"]))
    r = verify(sc, simulate=False, samples=3)
    assert r.lmi_32_feasible and r.lambda_tc > 0 and 0 < r.delta_fraction < 1
    th = r.theorem1
    assert r.delta == pytest.approx(r.lambda_tc / th["gamma_bar_lambda"])
    msg = next(m for m in r.messages if m.startswith("(32) is feasible"))
    assert f"at δ = {r.delta:.4g}" in msg and "re-checked" in msg
    at = next(m for m in r.messages if m.startswith("at that δ:"))
    assert "(19) holds" in at and "(20) fails" in at and f"κ₁ = {r.kappa1:.4g}" in at
    assert r.condition_20 is False and r.kappa1 >= 1
    assert r.certified_over_lambda_tc > 1  # the certificate is sharper than Theorem 1
    assert r.simulation is None


def test_lossy_five_uav_certified_within_10_percent_of_exact_mean_square_rate():
    """The shipped 5-UAV scenario (two disconnected graphs alternating every 2 s, 30 % i.i.d.
    packet loss per link and update): verify's periodic Markov-jump certificate against an
    exact mean-square rate computed here by other means — the second-moment recursion
    X ↦ Σ_G p(G) Φ_G X Φ_Gᵀ iterated update by update (no Kronecker operator), Φ from scipy —
    and a Monte-Carlo estimate of E‖e‖² on link sequences drawn by the mission's own
    GraphProcess."""
    import scipy.linalg

    from drake_mon.analysis.network_judgement import markov_jump_steps
    from drake_mon.systems.network import GraphProcess

    sc = load_scenario("diagrams/five_uav_two_leaders.yaml")
    model = CoordinationModel(sc.n, sc.leaders, sc.coordination)
    steps, why = markov_jump_steps(sc, model)
    assert why == "" and [c for *_, c, _ in steps] == [20, 20]
    ex = cert.exact_periodic_mean_square_rate(steps)
    c = cert.best_periodic_mean_square_rate(steps)
    assert ex["period"] == pytest.approx(4.0)
    # Independent: enumerate each epoch's link losses by hand, iterate the recursion.
    h, keep = 0.1, 1.0 - sc.network.dropout_probability
    index = {name: i for i, name in enumerate(sc.names)}
    epochs = []
    for epoch in sc.network.schedule:
        edges = [(index[a], index[b]) for a, b in epoch.edges]
        pairs = []
        for mask in range(2 ** len(edges)):
            A = np.zeros((sc.n, sc.n))
            on = 0
            for bit, (i, j) in enumerate(edges):
                if mask >> bit & 1:
                    A[i, j] = A[j, i] = 1.0
                    on += 1
            p = keep ** on * (1 - keep) ** (len(edges) - on)
            pairs.append((scipy.linalg.expm(model.error_dynamics(A).A * h), p))
        epochs.append((pairs, int(round(epoch.duration / h))))

    def one_period(X):
        for pairs, count in epochs:
            for _ in range(count):
                X = sum(p * Phi @ X @ Phi.T for Phi, p in pairs)
        return X

    X = np.eye(model.n_error)
    for _ in range(200):  # power iteration to the dominant mode of the period map
        X = one_period(X)
        X = X / np.trace(X)
    exact = -math.log(np.trace(one_period(X)) / np.trace(X)) / (2 * 4.0)
    assert ex["rate"] == pytest.approx(exact, rel=1e-6)
    assert 0.9 * exact <= c.rate <= exact * (1 + 1e-9)
    assert c.kind == "periodic_mean_square" and c.margin >= 0
    # Monte Carlo: E‖e_k‖² over 300 sample paths of the mission's link process.
    e0 = model.initial_error([v.initial_gamma for v in sc.vehicles], gamma_dot0=np.ones(sc.n) * 1.05)
    cache = {}
    K = 80
    finals = []
    for seed in range(300):
        A_seq = GraphProcess(sc.network, sc.names, seed).adjacency_sequence(K)
        e = e0.copy()
        for A in A_seq:
            key = A.tobytes()
            if key not in cache:
                cache[key] = scipy.linalg.expm(model.error_dynamics(A).A * h)
            e = cache[key] @ e
        finals.append(e @ e)
    X = np.outer(e0, e0)
    for _ in range(K // 40):
        X = one_period(X)
    predicted = np.trace(X)
    mc = np.mean(finals)
    sem = np.std(finals) / math.sqrt(len(finals))
    assert abs(mc - predicted) <= 4 * sem + 1e-3 * predicted
    assert predicted < 0.6 * (e0 @ e0)  # it decays


def test_verify_certifies_the_shipped_lossy_five_uav_scenario():
    from drake_mon.reports.verify import verify
    r = verify(load_scenario("diagrams/five_uav_two_leaders.yaml"), simulate=False, samples=2)
    assert r.verdict == "stable" and r.stable
    assert r.certified_rate_kind == "periodic_mean_square"
    assert 0.9 * r.exact_mean_square_rate <= r.certified_rate <= r.exact_mean_square_rate
    assert r.mean_square_period == pytest.approx(4.0) and r.mean_square_spectral_radius < 1
