"""Communication delay: delivery (τ = 0 unchanged bit for bit; a delay of k update periods
against an independent method-of-steps integration of the delayed Eq. 13), the exact delay
margin (a two-vehicle case against its characteristic equation solved by hand; the sweep
against the rightmost root of an independent spectral discretization), the LK certificate
(never above τ* on random small graphs) and runs just below and above τ*."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drake_mon.analysis import delay as dl
from drake_mon.analysis.error_dynamics import CoordinationModel
from drake_mon.mission import simulate
from drake_mon.planning import plan
from drake_mon.scenario import CoordinationConfig, DelayConfig, load_scenario

GAINS = CoordinationConfig()  # the paper's a = 1.75, b = 4.25, k = 0.6
COMPLETE3 = np.ones((3, 3)) - np.eye(3)


@pytest.fixture(scope="module")
def paper():
    return load_scenario("diagrams/paper_3uav.yaml")


def _with(scenario, **network):
    return dataclasses.replace(scenario, network=dataclasses.replace(scenario.network,
                                                                     **network))


def _delayed(scenario, tau, **network):
    return _with(scenario, delay=DelayConfig(seconds=tau), **network)


# ---------------------------------------------------------------------------------------
# Delivery
# ---------------------------------------------------------------------------------------
def test_zero_delay_reproduces_the_log_bit_for_bit(paper):
    p = plan(paper)
    today = simulate(paper, p)
    zero = simulate(_delayed(paper, 0.0), p)
    for name in ("t", "gamma", "gamma_dot", "chi_I", "uav_state", "uav_command"):
        np.testing.assert_array_equal(getattr(zero, name), getattr(today, name), err_msg=name)
    # … and a delay changes the run (the field is read).
    delayed = simulate(_delayed(paper, 0.25), p, t_final=20.0)
    assert np.abs(delayed.gamma - today.gamma[:len(delayed.gamma)]).max() > 1e-6


def _method_of_steps(n, leaders, adjacency, gains, tau, gamma0, pace, t_end, delivery, h):
    """Eq. 13 with delayed neighbour terms, integrated interval by interval with scipy on
    its own (the law written out here, the history from the dense output of earlier
    intervals; before t = 0 each γ_j(θ) = γ_j(0) + θ).

    continuous: Σ_j a_ij (γ_i(t) − γ_j(t − τ)).
    sampled: the message of t_k, (γ_j(t_k), γ̇_j(t_k)), in force over [t_k + τ, t_{k+1} + τ),
    dead-reckoned: Σ_j a_ij (γ_i(t) − γ_j(t_k) − γ̇_j(t_k)(t − t_k)).
    """
    A = np.asarray(adjacency, float)
    d = A.sum(axis=1)
    followers = [i for i in range(n) if i not in leaders]
    nf = len(followers)
    pieces = []  # (t0, t1, dense solution)

    def history(t):
        if t <= 0.0:
            return np.asarray(gamma0, float) + t, np.ones(n)
        for t0, t1, sol in pieces:
            if t0 - 1e-12 <= t <= t1 + 1e-12:
                y = sol(t)
                return y[:n], y[n:2 * n]
        raise AssertionError(t)

    def rhs(t, y, received):
        g, gd, chi = y[:n], y[n:2 * n], y[2 * n:]
        if delivery == "continuous":
            others = history(t - tau)[0]
        else:
            tk, gk, gdk = received
            others = gk + gdk * (t - tk)
        e = d * g - A @ others
        p = np.full(n, float(pace))
        p[followers] = chi
        return np.concatenate([gd, -gains.b * (gd - p) - gains.a * e,
                               -gains.k * e[followers]])

    y = np.concatenate([gamma0, np.ones(n), np.ones(nf)])
    if delivery == "continuous":
        breaks = np.arange(0.0, t_end + tau, tau)
    else:  # arrivals t_k + τ, the first message (of t = 0) in force from 0
        breaks = np.r_[0.0, np.arange(tau, t_end + h, h)]
    breaks = breaks[breaks < t_end]
    breaks = np.r_[breaks, t_end]
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        tk = max(0.0, round((t0 - tau) / h) * h) if delivery == "sampled" else None
        received = (tk, *history(tk)) if delivery == "sampled" else None
        sol = solve_ivp(rhs, (t0, t1), y, args=(received,), method="DOP853", rtol=1e-11,
                        atol=1e-12, dense_output=True)
        pieces.append((t0, t1, sol.sol))
        y = sol.y[:, -1]
    return lambda t: np.array([history(s)[0] for s in t])


@pytest.mark.parametrize("delivery", ["sampled", "continuous"])
def test_a_delay_of_k_updates_matches_the_method_of_steps(paper, delivery):
    h = 1.0 / paper.network.rate
    tau = 3 * h
    s = _delayed(paper, tau, dropout_probability=0.0, delivery=delivery)
    gamma0 = [0.3, -0.2, 0.0]
    t, x, _, model = dl.simulate_coordination(s, delay=tau, delivery=delivery, t_end=12.0,
                                              pace=1.1, gamma0=gamma0, accuracy=1e-10)
    reference = _method_of_steps(3, model.leaders, COMPLETE3, s.coordination, tau, gamma0,
                                 1.1, 12.0, delivery, h)
    gamma = reference(t)
    err = np.abs(x[:, :3] - gamma).max()
    assert err < 1e-4, err
    # The delay matters at this size: without it the runs differ by far more.
    undelayed = dl.simulate_coordination(s, delay=0.0, delivery=delivery, t_end=12.0,
                                         pace=1.1, gamma0=gamma0, accuracy=1e-10)[1]
    assert np.abs(undelayed[:, :3] - gamma).max() > 100 * err


def test_a_delay_that_is_not_a_multiple_of_the_period_arrives_at_t_k_plus_tau(paper):
    """Sampled delivery, τ = 0.23 s with updates every 0.1 s: the held message changes
    exactly at t_k + τ (DiscreteTimeDelay of 2 periods + a hold with offset 0.03 s)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import VectorLogSink

    from drake_mon.systems.delivery import NetworkDelivery
    from drake_mon.systems.network import GraphProcess
    from drake_mon.systems.delivery import _clock

    net = GraphProcess(dataclasses.replace(paper.network, dropout_probability=0.0),
                       paper.names, 0)
    b = DiagramBuilder()
    d = NetworkDelivery("network", net, 3.0, "sampled", 0.23).add_to(b)
    src = b.AddSystem(_clock(3.0, 0.0))  # t
    from pydrake.systems.primitives import MatrixGain
    fan = b.AddSystem(MatrixGain(np.ones((3, 1))))  # every γ_j(t) = t, γ̇_j = t as well
    b.Connect(src.get_output_port(), fan.get_input_port())
    b.Connect(fan.get_output_port(), d.GetInputPort("gamma"))
    b.Connect(fan.get_output_port(), d.GetInputPort("gamma_dot"))
    sink = b.AddSystem(VectorLogSink(10, 0.01))
    b.Connect(d.GetOutputPort("messages"), sink.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    d.set_initial(diagram.GetMutableSubsystemContext(d.system, sim.get_mutable_context()),
                  np.zeros(3), np.ones(3))
    sim.AdvanceTo(2.0)
    log = sink.FindLog(sim.get_context())
    t, m = log.sample_times(), log.data().T
    stamp = m[:, -1]
    # In force: the last t_k with t_k + τ < t (a sink samples at t what held just before
    # the update at t; the integrator uses the new message from t on).
    for ti, si in zip(t[1:], stamp[1:]):
        k = math.floor((ti - 0.23) / 0.1 - 1e-6)
        expected = 0.0 if k < 0 else k * 0.1
        assert si == pytest.approx(expected, abs=1e-12), (ti, si)
        assert m[t.tolist().index(ti), 0] == pytest.approx(2 * expected, abs=1e-12)


# ---------------------------------------------------------------------------------------
# The exact margin
# ---------------------------------------------------------------------------------------
def _two_vehicle_margin(a, b, k):
    """Leader 1 and follower 2 on one link: the characteristic equation of the delayed
    Eq. 13, derived by hand, is (s² + bs + a)(s³ + bs² + as + bk) = a(as + bk) e^{−2sτ}.
    A root s = iω needs |P(iω)| = |Q(iω)| (a polynomial in ω, solved by numpy) and then
    2ωτ = −arg(P/Q) (mod 2π)."""
    P = np.polymul([1.0, b, a], [1.0, b, a, b * k])  # in s
    Q = np.array([a * a, a * b * k])

    def at(poly, w):
        return np.polyval(poly, 1j * w)

    # |P(iω)|² − |Q(iω)|² as a polynomial in ω: P(iω) has coefficients c_j i^j.
    def in_omega(poly):
        deg = len(poly) - 1
        return np.array([c * (1j) ** (deg - j) for j, c in enumerate(poly)])

    Pw, Qw = in_omega(P), in_omega(Q)
    diff = np.polysub(np.polymul(Pw, np.conj(Pw)), np.polymul(Qw, np.conj(Qw))).real
    taus = []
    for w in np.roots(diff):
        if abs(w.imag) < 1e-9 and w.real > 1e-9:
            w = w.real
            phase = -np.angle(at(P, w) / at(Q, w))
            taus.append((phase % (2 * np.pi)) / (2 * w))
    return min(taus)


@pytest.mark.parametrize("a,b,k", [(1.75, 4.25, 0.6), (0.8, 2.0, 0.3), (3.0, 1.5, 1.2)])
def test_two_vehicle_margin_against_its_characteristic_equation(a, b, k):
    model = CoordinationModel(2, [0], CoordinationConfig(a=a, b=b, k=k))
    ds = dl.delay_system(model, np.array([[0.0, 1.0], [1.0, 0.0]]))
    dm = dl.delay_margin(ds)
    assert dm["tau_star"] == pytest.approx(_two_vehicle_margin(a, b, k), rel=1e-9)
    assert dm["residual"] < 1e-12


def test_the_delayed_system_is_the_block_and_its_margin_is_where_the_rightmost_root_crosses():
    model = CoordinationModel(3, [2], GAINS)
    ds = dl.delay_system(model, COMPLETE3)
    A, _ = model.linearize(COMPLETE3)
    np.testing.assert_array_equal(ds.A0 + ds.A1, A)  # no delay: today's A(G)
    np.testing.assert_allclose(ds.Ae, model.error_dynamics(COMPLETE3).A, atol=1e-14)
    tau = dl.delay_margin(ds)["tau_star"]
    assert tau == pytest.approx(1.0804, abs=1e-4)  # the paper's gains, complete graph
    assert dl.exact_rate(ds, 0.99 * tau) > 0 > dl.exact_rate(ds, 1.01 * tau)
    assert abs(dl.rightmost_root(ds, tau).real) < 1e-9
    # The reduced (distributed-delay) form has the same roots bar s = 0.
    s = dl.rightmost_root(ds, 0.5)
    m = len(ds.Ae)
    M = s * np.eye(m) - ds.Ae - ds.F * (1 - np.exp(-0.5 * s)) / s
    assert np.linalg.svd(M, compute_uv=False)[-1] < 1e-9


@pytest.mark.parametrize("tau", [0.1, 0.3, 1.0])
def test_an_uncompensated_delay_slows_the_fleet_to_its_closed_form_pace(tau):
    """At equilibrium the followers' integrators need Σ_j a_ij(γ_i(t) − γ_j(t − τ)) = 0 and the
    disagreements sum to aτΣd·c over the fleet, so the common pace is
    c = γ̇_d n_l b / (n_l b + a τ Σ_i d_i)."""
    model = CoordinationModel(3, [2], GAINS)
    e = dl.settled_error(dl.delay_system(model, COMPLETE3), tau, pace=1.0)
    pace = 1.0 + e[model.n - 1:2 * model.n - 1]
    closed = GAINS.b / (GAINS.b + GAINS.a * tau * COMPLETE3.sum())
    np.testing.assert_allclose(pace, closed, rtol=1e-12)
    np.testing.assert_allclose(1.0 + e[2 * model.n - 1:], closed, rtol=1e-12)  # χ_I too


def _random_case(rng):
    n = int(rng.integers(2, 4))
    while True:
        A = np.triu((rng.random((n, n)) < 0.6).astype(float), 1)
        A = A + A.T
        from drake_mon.analysis.graphs import components
        if len(components(A)) == 1:
            break
    leaders = sorted(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist())
    gains = CoordinationConfig(a=float(rng.uniform(0.5, 3.0)), b=float(rng.uniform(1.0, 6.0)),
                               k=float(rng.uniform(0.1, 1.0)))
    return CoordinationModel(n, leaders, gains), A


@pytest.mark.parametrize("seed", range(4))
def test_the_certificate_never_exceeds_the_exact_margin(seed):
    model, A = _random_case(np.random.default_rng([26, seed]))
    ds = dl.delay_system(model, A)
    dm = dl.delay_margin(ds)
    tau = dm["tau_star"]
    assert math.isfinite(tau) and tau > 0
    assert dl.exact_rate(ds, 0.98 * tau) > 0 > dl.exact_rate(ds, 1.02 * tau)
    assert not dl.lk_certificate([ds], 1.01 * tau).feasible
    assert not dl.lk_certificate([ds], 1.01 * tau, mu=0.5).feasible
    c = dl.certified_delay([ds], tau, rel_tol=0.05)
    assert c is not None and 0 < c.tau <= tau and c.margin > 0
    # The certified rate at τ_cert/2 never exceeds the exact one.
    exact = dl.exact_rate(ds, 0.5 * c.tau)
    assert dl.certified_rate([ds], 0.5 * c.tau, 1.2 * exact, fractions=(1.0, 0.95)) == 0.0 \
        or exact > 0
    # A delay per link that may jump: its couplings add up to the common delay's, and
    # since a constant delay is one such delay, its certificate stays below τ* too.
    couplings = dl.pair_couplings(model, A)
    np.testing.assert_allclose(sum(F for _, F in couplings), ds.F, atol=1e-12)
    graphs = dl.jump_graphs(model, [A])
    assert not dl.jump_certificate(graphs, 1.01 * tau).feasible
    jump = dl.certified_jump_delay(model, [A], tau)
    assert 0 < jump <= c.tau * 1.01 and dl.jump_certificate(graphs, jump).margin > 0


def test_switching_certificate_covers_each_graph_and_is_below_the_smallest_margin():
    model = CoordinationModel(3, [2], GAINS)
    path = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], float)
    systems = [dl.delay_system(model, A) for A in (COMPLETE3, path)]
    stars = [dl.delay_margin(ds)["tau_star"] for ds in systems]
    c = dl.certified_delay(systems, min(stars), rel_tol=0.05)
    assert 0 < c.tau <= min(stars)
    for ds in systems:  # the common functional (its P, S, Z, R) holds for each graph
        assert dl._recheck([(ds.Ae, ds.F)], c.tau, 0.0, None, c.P, c.S, c.Z, c.R) > 0


# ---------------------------------------------------------------------------------------
# Runs below and above the margin
# ---------------------------------------------------------------------------------------
def test_a_run_just_below_the_margin_stays_bounded_and_one_above_diverges(paper):
    s = _with(paper, dropout_probability=0.0, delivery="continuous")
    model = CoordinationModel(3, paper.leaders, paper.coordination)
    ds = dl.delay_system(model, COMPLETE3)
    tau_star = dl.delay_margin(ds)["tau_star"]
    gamma0 = [0.3, -0.2, 0.0]
    deviations = {}
    for f in (0.9, 1.2):
        tau = f * tau_star
        t, _, e, _ = dl.simulate_coordination(s, delay=tau, t_end=60.0, gamma0=gamma0,
                                              accuracy=1e-7)
        dev = np.linalg.norm(e - dl.settled_error(ds, tau), axis=1)
        late = t > 20.0
        rate = -np.polyfit(t[late], np.log(dev[late]), 1)[0]
        deviations[f] = (dev, rate)
        assert rate == pytest.approx(dl.exact_rate(ds, tau), abs=2e-3)
    below, above = deviations[0.9][0], deviations[1.2][0]
    assert below[-1] < below[0] and below[-200:].max() < below[:200].max()
    t_late = t[t > 20.0]
    assert above[-1] > 2.0 * above[t > 20.0][0] and t_late[-1] - t_late[0] > 30.0


@pytest.mark.parametrize("field", ["network.delay.seconds", "network.delay.max"])
def test_the_delay_campaign_marks_the_margins_and_draws_x_tc(tmp_path, field):
    """campaign_delay.yaml: its summary figure has the third panel (‖x_TC‖ against τ) and
    the margins of its base network (continuous delivery, no dropouts) are τ* and τ_cert;
    so has a campaign over a random delay's bound."""
    import matplotlib.image

    from drake_mon.campaign import summary
    from drake_mon.campaign.schema import load_campaign

    campaign = load_campaign("diagrams/campaign_delay.yaml")
    campaign = dataclasses.replace(
        campaign, plot=dataclasses.replace(campaign.plot, x=field),
        parameters=[dataclasses.replace(campaign.parameters[0], field=field)])
    margins = summary._delay_margins(campaign)
    assert margins["tau_star"] == pytest.approx(1.0804, abs=1e-4)
    assert 0.8 * margins["tau_star"] <= margins["tau_cert"] <= margins["tau_star"]
    rows = [{field: tau, "status": "ok", "success": tau == 0.0,
             "missed": tau > 0, "not_reached": False, "worst_miss_distance": 10 * tau,
             "mu_setting": None, "mu_run": None, "x_tc_max_after_transient": 0.1 + tau}
            for tau in (0.0, 0.5, 1.0, 1.3) for _ in range(2)]
    path = summary.plot_summary(campaign, rows, tmp_path / "summary.png")
    height = matplotlib.image.imread(path).shape[0]
    assert height > 1000  # three panels (9.5 in at 110 dpi), not two (7 in)


# ---------------------------------------------------------------------------------------
# A bounded random delay per message
# ---------------------------------------------------------------------------------------
def _random(scenario, tau_max, **network):
    return _with(scenario, delay=DelayConfig(max=tau_max, distribution="uniform"), **network)


def test_random_delays_are_drawn_on_the_receive_grid_within_max_and_seeded():
    from drake_mon.systems.delivery import delay_draws
    from drake_mon.util.receive_grid import receive_grid

    h = 0.1
    delta = h / receive_grid(h)
    assert delta == pytest.approx(0.01)
    draws = delay_draws(7, 1000, 3, 0.35, h)
    assert draws.shape == (1000, 3, 3) and draws.dtype.kind == "i"
    assert draws.min() == 0 and draws.max() == 34  # δ⌊τ̃/δ⌋ ≤ 0.34 s < max
    # uniform on the grid: every tick 0 … 34 equally likely (mean 17 ticks)
    assert draws.mean() == pytest.approx(17.0, abs=0.3)
    counts = np.bincount(draws.ravel(), minlength=35)
    assert counts.min() > 0.8 * counts.mean()
    np.testing.assert_array_equal(delay_draws(7, 1000, 3, 0.35, h), draws)
    assert (delay_draws(8, 1000, 3, 0.35, h) != draws).mean() > 0.9
    # a pure function of (seed, update): a shorter run draws the same first updates
    np.testing.assert_array_equal(delay_draws(7, 300, 3, 0.35, h), draws[:300])
    # the constant-delay case and max = 0
    assert not delay_draws(7, 10, 3, 0.0, h).any()


def _event_by_event(n, leaders, adjacency, delays, gains, gamma0, pace, t_end, h, delta,
                    continuous=False):
    """The delayed law with a delay per message, written out on its own. Sampled: the message
    of update k from j to i, (γ_j(t_k), γ̇_j(t_k)) over the link of update k, arrives at
    t_k + delays[k, i, j]; continuous: a message every δ (tick m, the links of the update in
    force then), delays[m, i, j]. Receiver i uses from each j the freshest message that has
    arrived (brute force over all arrivals), dead-reckoned from its time s: to t (sampled),
    to t − τ of that message (continuous: γ_j(t − τ)). Integrated with scipy between
    consecutive events, the messages read from the solution when sent. Times in ticks δ
    (integers) so that no event is rounded."""
    q = int(round(h / delta))
    step = 1 if continuous else q
    count = len(delays)
    arrive = np.arange(count)[:, None, None] * step + np.rint(delays / delta).astype(int)
    followers = [i for i in range(n) if i not in leaders]
    end = int(round(t_end / delta))
    events = sorted({g for g in arrive.ravel() if g < end} | set(range(0, end, step)) | {end})
    sent = {}  # m -> (γ(s), γ̇(s))

    def in_force(g):
        w, c, v = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        for i in range(n):
            for j in range(n):
                arrived = [m for m in range(count) if arrive[m, i, j] <= g and i != j]
                m = max(arrived, default=0)
                if i != j and adjacency[min(m * step // q, len(adjacency) - 1)][i, j]:
                    gk, gdk = sent[m]
                    lag = delays[m, i, j] if continuous else 0.0
                    w[i, j], v[i, j] = 1.0, gdk[j]
                    c[i, j] = gk[j] - gdk[j] * (m * step * delta + lag)
        return w, c, v

    def rhs(t, y, w, c, v):
        g, gd, chi = y[:n], y[n:2 * n], y[2 * n:]
        e = (w * (g[:, None] - c - v * t)).sum(axis=1)
        p = np.full(n, float(pace))
        p[followers] = chi
        return np.concatenate([gd, -gains.b * (gd - p) - gains.a * e, -gains.k * e[followers]])

    y = np.concatenate([gamma0, np.ones(n), np.ones(len(followers))])
    pieces = []
    for g0, g1 in zip(events[:-1], events[1:]):
        if g0 % step == 0:
            sent[g0 // step] = (y[:n].copy(), y[n:2 * n].copy())
        sol = solve_ivp(rhs, (g0 * delta, g1 * delta), y, args=in_force(g0), method="DOP853",
                        rtol=1e-11, atol=1e-12, dense_output=True)
        pieces.append((g0 * delta, g1 * delta, sol.sol))
        y = sol.y[:, -1]

    def gamma(t):
        out = []
        for s in t:
            for t0, t1, sol in pieces:
                if t0 - 1e-12 <= s <= t1 + 1e-12:
                    out.append(sol(s)[:n])
                    break
        return np.array(out)
    return gamma


def test_a_random_delay_matches_an_event_by_event_reference(paper):
    """τ_k,ij uniform on [0, 0.35 s] (more than the period, so messages overtake each
    other), with the scenario's dropouts: the simulated γ against the reference within
    1e-4 s; the reference without delay is far off."""
    from drake_mon.systems.delivery import NetworkDelivery
    from drake_mon.systems.network import GraphProcess

    s = _random(paper, 0.35)
    h, t_end, gamma0 = 1.0 / paper.network.rate, 8.0, [0.3, -0.2, 0.0]
    net = GraphProcess(s.network, s.names, s.random_seed)
    built = NetworkDelivery("network", net, t_end, "sampled", s.network.delay,
                            seed=s.random_seed)
    delays = built.delays
    K = len(delays)
    arrive = np.arange(K)[:, None, None] * 10 + np.rint(delays / 0.01)
    overtaken = (arrive[:-1] > arrive[1:]).sum()
    assert overtaken > 50  # a later update's message arrives first
    t, x, _, model = dl.simulate_coordination(s, delay=s.network.delay, delivery="sampled",
                                              t_end=t_end, pace=1.1, gamma0=gamma0,
                                              accuracy=1e-10)
    adjacency = net.adjacency_sequence(K)
    assert (adjacency.sum(axis=(1, 2)) < 6).sum() > 10  # links are lost too
    reference = _event_by_event(3, model.leaders, adjacency, delays, s.coordination,
                                np.array(gamma0), 1.1, t_end, h, 0.01)(t)
    err = np.abs(x[:, :3] - reference).max()
    assert err < 1e-4, err
    constant = dl.simulate_coordination(s, delay=0.35, delivery="sampled", t_end=t_end,
                                        pace=1.1, gamma0=gamma0, accuracy=1e-10)[1]
    assert np.abs(constant[:, :3] - reference).max() > 100 * err


def test_a_random_delay_forced_constant_is_the_constant_delay(paper):
    """Every message delayed 0.23 s through the random-delay diagram (shift register and
    selection) flies the constant-delay diagram's run (delay line), to rounding."""
    s = _delayed(paper, 0.23)
    t_end, gamma0 = 12.0, [0.3, -0.2, 0.0]
    K = int(round(t_end * paper.network.rate)) + 1
    runs = [dl.simulate_coordination(s, delay=0.23, delivery="sampled", t_end=t_end,
                                     pace=1.1, gamma0=gamma0, accuracy=1e-10,
                                     delays=delays)[1]
            for delays in (None, np.full((K, 3, 3), 0.23))]
    assert np.abs(runs[0] - runs[1]).max() < 1e-8


def test_messages_arriving_out_of_order_the_freshest_wins(paper):
    """Receiver 0 from sender 1: update 5's message takes 0.35 s, update 6's none, the later
    ones 0.5 s. Update 6 is in force from 0.6 s; update 5, arriving at 0.85 s, is ignored;
    update 7 takes over at 1.2 s. The other pairs have no delay."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

    from drake_mon.systems.delivery import NetworkDelivery, _clock
    from drake_mon.systems.network import GraphProcess

    net = GraphProcess(dataclasses.replace(paper.network, dropout_probability=0.0),
                       paper.names, 0)
    K = 21
    delays = np.zeros((K, 3, 3))
    delays[5, 0, 1], delays[7:, 0, 1] = 0.35, 0.5
    b = DiagramBuilder()
    d = NetworkDelivery("network", net, 2.0, "sampled", delays=delays).add_to(b)
    clock = b.AddSystem(_clock(2.0, 0.0))
    fan = b.AddSystem(MatrixGain(np.array([[1.0], [2.0], [3.0]])))  # γ_j = (j + 1) t
    b.Connect(clock.get_output_port(), fan.get_input_port())
    b.Connect(fan.get_output_port(), d.GetInputPort("gamma"))
    ones = b.AddSystem(ConstantVectorSource(np.ones(3)))  # γ̇_j = 1: c_j(t_k) = j·t_k
    b.Connect(ones.get_output_port(), d.GetInputPort("gamma_dot"))
    diagram = b.Build()
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    d.set_initial(diagram.GetMutableSubsystemContext(d.system, context), np.arange(3.0),
                  np.ones(3))
    port = d.system.GetOutputPort("messages")
    for t, expected in ((0.55, 0.4), (0.65, 0.6), (0.95, 0.6), (1.15, 0.6), (1.25, 0.7),
                        (1.35, 0.8), (1.95, 1.4)):
        sim.AdvanceTo(t)
        m = port.Eval(diagram.GetSubsystemContext(d.system, context))
        now = math.floor(t / 0.1 + 1e-9) * 0.1
        # S'_0 = c_1(t_κ01) + c_2(t_now), R_0 = 2, d_0 = 2, stamp 0
        assert m[0] - 2 * now == pytest.approx(expected, abs=1e-12), t
        assert m[3] == 2.0 and m[6] == 2.0 and m[9] == 0.0
        assert m[1] == pytest.approx(0 * now + 2 * now, abs=1e-12)  # receiver 1: no delay


def test_a_random_delay_flies_the_same_log_for_the_same_seed_and_another_for_another(paper):
    """The paper mission (25 s) with τ_k ≤ 0.5 s: the same seed gives the same log bit for
    bit; another seed (other delays, links and sensor noise) another; the verdict names
    the random delay and compares its bound with the constant-delay margins."""
    from drake_mon.metrics import evaluate_mission

    s, p = _random(paper, 0.5), plan(paper)
    first, again = (simulate(s, p, t_final=25.0) for _ in range(2))
    other = simulate(s, p, seed=paper.random_seed + 1, t_final=25.0)
    for name in ("t", "gamma", "gamma_dot", "chi_I", "uav_state", "uav_command"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    assert np.abs(other.gamma - first.gamma).max() > 1e-6
    # only the delays differ from the constant 0.5 s run of the same seed
    constant = simulate(_delayed(paper, 0.5), p, t_final=25.0)
    assert np.abs(constant.gamma - first.gamma).max() > 1e-6
    metrics = evaluate_mission(first, p, s)
    assert metrics.delay["random"] and metrics.delay["distribution"] == "uniform"
    assert metrics.delay["delay"] == 0.5 and metrics.delay["inside_certified_margin"]
    assert "random delay per message 0 ≤ τ_k ≤ 0.5 s (uniform)" in metrics.verdict
    assert metrics.delay["tau_cert_jumping"] == pytest.approx(0.40, abs=0.02)
    assert not metrics.delay["inside_jumping_margin"]
    assert "outside the margin certified for a delay per link that jumps" in metrics.verdict


def test_a_random_delay_below_the_margin_stays_coordinated(paper):
    """τ_k uniform on [0, 0.9 τ*]: the fleet's disagreement from an uncoordinated start
    decays (dead reckoning from each message's stamp predicts a common pace exactly) and
    the pace settles at the leaders'."""
    star = dl.margin_summary(paper)["tau_star"]
    s = _random(paper, round(0.9 * star, 2))
    t, x, _, _ = dl.simulate_coordination(s, delay=s.network.delay, delivery="sampled",
                                          t_end=40.0, pace=1.1, gamma0=[0.3, -0.2, 0.0],
                                          accuracy=1e-9)
    spread = np.ptp(x[:, :3], axis=1)
    assert spread[0] > 0.4
    for t0, bound in ((10.0, 2e-2), (20.0, 1e-3), (39.0, 1e-5)):
        assert spread[t >= t0].max() < bound, (t0, spread[t >= t0].max())
    np.testing.assert_allclose(x[-1, 3:6], 1.1, atol=1e-5)


def test_a_random_delay_in_continuous_delivery_matches_an_event_by_event_reference(paper):
    """Continuous delivery, a delay per 10 ms sample uniform on [0, 0.3 s] with the
    scenario's dropouts: each vehicle hears γ_j(t − τ(t)), τ(t) the delay of the freshest
    sample that has arrived (dead-reckoned from it); the simulated γ against the reference
    within 1e-4 s, and the same samples forced to a constant 0.23 s fly the constant-delay
    diagram's run to rounding."""
    from drake_mon.systems.delivery import NetworkDelivery
    from drake_mon.systems.network import GraphProcess

    s = _random(paper, 0.3, delivery="continuous")
    h, t_end, gamma0 = 1.0 / paper.network.rate, 3.0, [0.3, -0.2, 0.0]
    net = GraphProcess(s.network, s.names, s.random_seed)
    delays = NetworkDelivery("network", net, t_end, "continuous", s.network.delay,
                             seed=s.random_seed).delays
    assert delays.shape == (301, 3, 3) and delays.max() <= 0.3
    t, x, _, model = dl.simulate_coordination(s, delay=s.network.delay,
                                              delivery="continuous", t_end=t_end, pace=1.1,
                                              gamma0=gamma0, accuracy=1e-10)
    reference = _event_by_event(3, model.leaders, net.adjacency_sequence(31), delays,
                                s.coordination, np.array(gamma0), 1.1, t_end, h, 0.01,
                                continuous=True)(t)
    err = np.abs(x[:, :3] - reference).max()
    assert err < 1e-4, err
    undelayed = dl.simulate_coordination(s, delay=0.0, delivery="continuous", t_end=t_end,
                                         pace=1.1, gamma0=gamma0, accuracy=1e-10)[1]
    assert np.abs(undelayed[:, :3] - reference).max() > 100 * err
    constant = [dl.simulate_coordination(_delayed(s, 0.23), delay=0.23, delivery="continuous",
                                         t_end=t_end, pace=1.1, gamma0=gamma0,
                                         accuracy=1e-10, delays=d)[1]
                for d in (None, np.full((301, 3, 3), 0.23))]
    assert np.abs(constant[0] - constant[1]).max() < 1e-8


@pytest.mark.parametrize("delivery", ["sampled", "continuous"])
def test_a_random_delay_over_a_network_that_never_links_delivers_nothing(paper, delivery):
    """No pair is ever linked (edge probability 0): the random delay's delivery is silent
    and the loop flies as without delay."""
    s = _random(paper, 0.3, topology="random", edge_probability=0.0, delivery=delivery)
    runs = [dl.simulate_coordination(s, delay=d, delivery=delivery, t_end=3.0, pace=1.1,
                                     gamma0=[0.3, -0.2, 0.0], accuracy=1e-10)[1]
            for d in (s.network.delay, 0.0)]
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-9)


def test_a_random_delay_below_the_jumping_margin_decays_in_continuous_delivery(paper):
    """The jump-tolerant certificate of the paper's complete graph is τ_cert,jump ≈ 0.40 s
    (0.37 τ*); with τ_k ≤ 0.95 of it per 10 ms sample and no pace to keep (γ̇_d = 0, so no
    offset from the uncompensated delay), continuous delivery's error decays from an
    uncoordinated start, the sum of the followers' and the leader's errors to 1e-4."""
    model = CoordinationModel(3, paper.leaders, paper.coordination)
    star = dl.delay_margin(dl.delay_system(model, COMPLETE3))["tau_star"]
    jump = dl.certified_jump_delay(model, [COMPLETE3], star)
    assert 0.35 * star < jump < 0.45 * star
    s = _random(paper, round(0.95 * jump, 2), delivery="continuous", dropout_probability=0.0)
    t, _, e, _ = dl.simulate_coordination(s, delay=s.network.delay, delivery="continuous",
                                          t_end=40.0, pace=0.0, gamma0=[0.3, -0.2, 0.0],
                                          accuracy=1e-9)
    size = np.linalg.norm(e, axis=1)
    assert size[0] > 0.3
    assert size[t >= 20.0].max() < 1e-2 * size[0] and size[t >= 39.0].max() < 1e-4


def test_an_exponential_delay_truncated_at_max_has_its_mean():
    """Exponential of mean μ = 0.1 s truncated at 0.5 s: the draws' mean against the
    truncated distribution's, μ − τ_max e^{−τ_max/μ}/(1 − e^{−τ_max/μ}), less half a tick
    (⌊τ̃/δ⌋); most draws short, none beyond max; a monotone map of the uniform law's draws
    (the same stream)."""
    from drake_mon.systems.delivery import delay_draws

    mu, top, h = 0.1, 0.5, 0.1
    draws = delay_draws(3, 4000, 3, top, h, "exponential", mu) * 0.01
    expected = mu - top * math.exp(-top / mu) / (1.0 - math.exp(-top / mu))
    assert draws.mean() == pytest.approx(expected - 0.005, abs=2e-3)
    assert draws.max() <= top and np.median(draws) < 0.08
    uniform = delay_draws(3, 4000, 3, top, h)
    u, x = uniform.ravel(), draws.ravel()
    ticks = np.unique(u)
    assert all(x[u == a].max() <= x[u == b].min() for a, b in zip(ticks[:-1], ticks[1:]))
    with pytest.raises(ValueError, match="mean"):
        delay_draws(3, 10, 3, top, h, "exponential")


def _every_crossing(ds, grid=512):
    """The oracle of the coarse-to-fine search: every crossing of the full fine sweep (all
    grid points, every sign change of a matched branch refined), the smallest first."""
    thetas = np.linspace(0.0, 2.0 * np.pi, grid + 1)[1:-1]
    out = dl._fine_crossings(ds, thetas, dl._eig(ds, thetas[0]))
    return sorted(out)


@pytest.mark.parametrize("seed", range(6))
def test_the_coarse_to_fine_margin_is_the_full_sweeps_smallest_crossing(seed):
    """On random connected graphs of 4–9 vehicles and random gains, the margin searched
    coarse to fine is the smallest crossing of the full fine sweep (to 1e-9 s) and searches
    fewer intervals than there are coarse ones."""
    rng = np.random.default_rng([34, seed])
    from drake_mon.analysis.graphs import components
    n = int(rng.integers(4, 10))
    while True:
        A = np.triu((rng.random((n, n)) < 0.4).astype(float), 1)
        A = A + A.T
        if len(components(A)) == 1:
            break
    leaders = sorted(rng.choice(n, size=int(rng.integers(1, 3)), replace=False).tolist())
    gains = CoordinationConfig(a=float(rng.uniform(0.5, 3.0)), b=float(rng.uniform(1.0, 6.0)),
                               k=float(rng.uniform(0.1, 1.0)))
    ds = dl.delay_system(CoordinationModel(n, leaders, gains), A)
    dm = dl.delay_margin(ds)
    every = _every_crossing(ds)
    assert every and dm["tau_star"] == pytest.approx(every[0][0], abs=1e-9)
    assert dm["omega"] == pytest.approx(every[0][1], abs=1e-9)
    assert dm["searched"] < 511 // dl.COARSE
    assert dl.exact_rate(ds, 0.99 * dm["tau_star"]) > 0 > dl.exact_rate(ds, 1.01 * dm["tau_star"])


@pytest.mark.parametrize("graph,tau_star", [(0, 0.5606723912356912), (1, 1.6085213614095968)])
def test_twenty_vehicle_margins_are_the_recorded_ones(graph, tau_star):
    """verify_20uav's chain and star: the margins the full sweep with bisection gave before
    the coarse-to-fine search (recorded), to 1e-9 s."""
    from drake_mon.analysis import graphs
    from drake_mon.analysis.error_dynamics import model_for
    from drake_mon.analysis.linalg import distinct
    s = load_scenario("diagrams/verify_20uav.yaml")
    schedule = distinct(graphs.schedule_signal(s.network, s.names).adjacency)
    ds = dl.delay_system(model_for(s), schedule[graph])
    assert dl.delay_margin(ds)["tau_star"] == pytest.approx(tau_star, abs=1e-9)
