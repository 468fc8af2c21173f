"""The scipy-backed analysis (issue 28: scipy.linalg.expm, scipy.linalg.eigh(F, P),
scipy.linalg.solve_discrete_lyapunov) gives the certificates and rates the hand-written numpy
code gave on the shipped scenarios: the exact Floquet and mean-square rates, the Stein
certificate and every rate re-checked from a given P to 1e-9 relative. The SDP certificates
(an interior-point solve inside a bisection) move with 10⁻¹⁶ changes of their input at the
solver's own tolerance: measured against the fixture, ≤ 2.1·10⁻⁷ relative in the rate and
≤ 3·10⁻⁶ in κ₁, κ₂ (five_uav_two_leaders' nominal schedule, κ₁ ≈ 4·10⁵; either of expm or the
generalized eigenvalues changed alone moves it as much); they are held to 10⁻⁶ and 10⁻⁵.

tests/fixtures/analysis_reference.json was recorded by :func:`_record` (and
:func:`_record_nominal`) with the code before the change (its commit is in the fixture).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_mon.analysis import certificates as cert
from drake_mon.analysis import graphs
from drake_mon.analysis import network_judgement as judgement
from drake_mon.analysis.error_dynamics import model_for
from drake_mon.analysis.linalg import expm, generalized_eigvalsh
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = json.loads((ROOT / "tests/fixtures/analysis_reference.json").read_text())["scenarios"]
HEAVY = {"diagrams/verify_5uav.yaml": "its SDP bisections take 19 s",
         "benchmarks/scenarios/long_watch_5uav.yaml": "its 2¹⁰ enumerated graphs take 18 s"}
"""Left out of the default suite (checked once for issue 28: every value within 1e-9 of the
fixture but the SDP certificates, rate within 4.6·10⁻⁸ and κ within 2.3·10⁻⁷)."""
SAME = {"diagrams/long_watch.yaml": "diagrams/paper_3uav.yaml"}
"""Scenarios whose network and gains are another's (the same record): checked once."""
CHECKED = sorted(p for p in REFERENCE if p not in HEAVY and p not in SAME)


def _iid_process(sc):
    """(transitions, probabilities, h) of an enumerable i.i.d. graph process, else None."""
    net = sc.network
    keep = 1.0 - net.dropout_probability
    base = None
    if net.topology == "random":
        base = np.ones((sc.n, sc.n)) - np.eye(sc.n)
        keep *= net.edge_probability
    elif len(net.schedule) <= 1:
        base = graphs.schedule_signal(net, sc.names).adjacency[0]
    if base is None or int(np.sum(base > 0) // 2) > judgement.MAX_ENUMERATED_LINKS:
        return None
    h = 1.0 / net.rate
    model = model_for(sc)
    gp = graphs.enumerate_graphs(base, keep)
    return [expm(model.error_dynamics(A).A * h) for A, _ in gp], [p for _, p in gp], h


def _record(path, sdp: bool) -> dict:
    sc = load_scenario(ROOT / path)
    model = model_for(sc)
    rec = {}
    if graphs.is_deterministic(sc.network):
        sig = graphs.schedule_signal(sc.network, sc.names, sc.random_seed)
        modes = [model.error_dynamics(A).A for A in sig.adjacency]
        ex = cert.exact_periodic_rate(modes, sig.durations)
        rec["floquet_rate"] = ex["rate"]
        rec["spectral_radius"] = ex["spectral_radius"]
        if ex["rate"] > 0:
            st = cert.stein_period_certificate(modes, sig.durations)
            rec.update(stein_rate=st.rate, stein_kappa1=st.kappa1, stein_margin=st.margin)
            rec["cqlf_rate_of_steinP"] = cert.cqlf_rate_of(st.P, judgement._distinct(modes))
            plist = cert._periodic_pieces(modes, sig.durations, 2)
            rec["periodic_rate_of_steinP"] = cert.periodic_rate_of([st.P] * len(plist), plist)
            rec["geig_steinP"] = list(generalized_eigvalsh(modes[0].T @ st.P + st.P @ modes[0],
                                                           st.P))
        if sdp and model.n_error <= judgement.MAX_SDP_STATES and ex["rate"] > 0:
            cr = judgement.certify(sc, model, {"deterministic": True, "signal": sig}, "auto", [])
            rec["certificates"] = [[c.kind, c.rate, c.kappa1, c.kappa2]
                                   for c in cr["certificates"]]
    else:
        process = _iid_process(sc)
        if process is not None:
            trans, probs, h = process
            ex = cert.exact_mean_square_rate(trans, probs, h)
            rec["ms_rate"] = ex["rate"]
            rec["ms_spectral_radius"] = ex["spectral_radius"]
            K = cert._ms_operator(trans, probs)
            rec["ms_rate_of_identity"] = cert.ms_rate_of(np.eye(trans[0].shape[0]), K, h)
            if sdp:
                c = cert.best_mean_square_rate(trans, probs, h)
                rec["certificates"] = [[c.kind, c.rate, c.kappa1, c.kappa2]]
    return rec


def _record_nominal(path, sdp: bool) -> dict:
    """The nominal (no-dropout) schedule of a scenario whose process is random."""
    sc = load_scenario(ROOT / path)
    if graphs.is_deterministic(sc.network) or sc.network.topology != "schedule":
        return {}
    model = model_for(sc)
    sig = graphs.schedule_signal(sc.network, sc.names)
    modes = [model.error_dynamics(A).A for A in sig.adjacency]
    ex = cert.exact_periodic_rate(modes, sig.durations)
    rec = {"nominal_floquet_rate": ex["rate"], "nominal_spectral_radius": ex["spectral_radius"]}
    if ex["rate"] > 0:
        st = cert.stein_period_certificate(modes, sig.durations)
        rec.update(nominal_stein_rate=st.rate, nominal_stein_kappa1=st.kappa1)
        plist = cert._periodic_pieces(modes, sig.durations, 2)
        rec["nominal_periodic_rate_of_steinP"] = cert.periodic_rate_of([st.P] * len(plist),
                                                                       plist)
        if sdp and model.n_error <= judgement.MAX_SDP_STATES:
            c = cert.best_periodic_rate(modes, sig.durations,
                                        model.error_dynamics(sig.adjacency[0]).E,
                                        upper=ex["rate"])
            rec["nominal_periodic_certificate"] = [c.kind, c.rate, c.kappa1, c.kappa2]
    return rec


def _assert_same(got, want, where, rel=1e-9):
    if isinstance(want, str) or want is None:
        assert got == want, where
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for k, (g, w) in enumerate(zip(got, want)):
            _assert_same(g, w, f"{where}[{k}]", rel)
    else:
        assert got == pytest.approx(want, rel=rel, abs=1e-12), where


def _check(path, sdp):
    want = REFERENCE[path]
    got = {**_record(path, sdp), **_record_nominal(path, sdp)}
    keys = [k for k in want if sdp or "certificate" not in k]
    assert keys, path
    for k in keys:
        if "certificate" not in k:
            _assert_same(got[k], want[k], f"{path}: {k}")
            continue
        for g, w in zip(*(x if isinstance(x[0], list) else [x] for x in (got[k], want[k]))):
            assert g[0] == w[0], (path, k)
            _assert_same(g[1], w[1], f"{path}: {k} rate", rel=1e-6)
            _assert_same(g[2:], w[2:], f"{path}: {k} kappa", rel=1e-5)


def test_left_out_scenarios_have_the_same_records():
    for path, other in SAME.items():
        assert REFERENCE[path] == REFERENCE[other]


@pytest.mark.parametrize("path", CHECKED)
def test_rates_and_stein_certificate_unchanged(path):
    """Floquet and mean-square rates, the Stein certificate (rate, κ₁, margin), the rates
    re-checked from a fixed P (generalized eigenvalues): as the numpy code gave them."""
    _check(path, sdp=False)


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in CHECKED
                                  if any("certificate" in k for k in REFERENCE[p])])
def test_sdp_certificates_unchanged(path):
    """The SDP certificates (common quadratic, periodic P(t), mean square) of verify: rates and
    κ₁, κ₂ as before (their bisections read the re-check, now on scipy.linalg.eigh)."""
    _check(path, sdp=True)


def test_generalized_eigvalsh_refuses_an_indefinite_p():
    with pytest.raises(np.linalg.LinAlgError):
        generalized_eigvalsh(np.eye(2), np.diag([1.0, -1.0]))
    assert generalized_eigvalsh(np.diag([2.0, 3.0]), np.diag([4.0, 1.0])) == \
        pytest.approx([0.5, 3.0])
    assert math.isclose(float(expm(np.array([[0.0, 1.0], [-1.0, 0.0]]))[0, 1]), math.sin(1.0))
