"""What Theorem 1 still covers after a fault (:mod:`drake_mon.scenario.faults`).

After vehicles are lost (or lose their radio for good) the fleet left is the scenario's with
those vehicles taken out: fewer vehicles, the schedule's graphs without their links
(:func:`fleet_after`). Its network is judged by the same laws as the whole fleet's
(:func:`drake_mon.analysis.network_judgement.pe_analysis`: the PE condition (9), μ(T) =
min_t λ_min((1/(nT))∫_t^{t+T} L̄ dτ) with n the vehicles left, and the certificates and
exact rates of :mod:`drake_mon.analysis.certificates` on the error dynamics (30) of the
fleet left), one entry per fault (:func:`fault_analysis`):

* ``lost`` / ``radio_lost`` for good — the network of the vehicles left from the fault on
  (a fleet left without a leader is not tied to the target: Theorem 1 does not apply);
* ``radio_lost`` for a while — during the outage the vehicle is isolated (μ = 0 over any
  window inside it: (9) needs T longer than the outage), after it the network is the
  scenario's again;
* ``sensor_lost`` — the network is unchanged; the leader flies on its estimator's
  prediction (a follower with ``sensor: true`` may take over: the Replanner's hand-over).
"""

from __future__ import annotations

import dataclasses

from drake_mon.analysis.network_judgement import certify, pe_analysis

_FAULT_SAMPLES = 5
"""Seeded sample paths of a random graph process per fault (verify's ``samples`` is the
whole fleet's)."""


def fleet_after(scenario, lost, leaders=()):
    """The scenario of the vehicles left when the vehicles named in ``lost`` are gone: the
    vehicles and the schedule's edges without them, the vehicles named in ``leaders``
    leaders (a hand-over), no faults. Not validated (a fleet left without a leader is
    returned as it is)."""
    lost = set(lost)
    promoted = set(leaders)
    net = scenario.network
    schedule = [dataclasses.replace(e, edges=[list(x) for x in e.edges
                                              if x[0] not in lost and x[1] not in lost])
                for e in net.schedule]
    return dataclasses.replace(
        scenario, vehicles=[dataclasses.replace(v, leader=v.leader or v.name in promoted)
                            for v in scenario.vehicles if v.name not in lost],
        network=dataclasses.replace(net, schedule=schedule), faults=[])


def network_after(sub, samples: int = _FAULT_SAMPLES, solver: str = "auto") -> dict:
    """μ, T and the certified and exact rates of the fleet ``sub``'s network (the laws of
    :mod:`drake_mon.analysis.network_judgement`)."""
    from drake_mon.analysis.error_dynamics import model_for

    pe = pe_analysis(sub, samples)
    out = {"vehicles_left": list(sub.names), "mu": float(pe["mu"]), "T": pe["T"],
           "T_min": pe["T_min"], "mu_kind": pe["kind"], "certified_rate": None,
           "exact_rate": None, "stable": False, "messages": []}
    if not sub.leaders:
        out["messages"].append("no leader left: the fleet is not tied to the target")
        return out
    if sub.n < 2:
        out["messages"].append("one vehicle left: nothing to coordinate")
        out.update(stable=True)
        return out
    model = model_for(sub)
    cr = certify(sub, model, pe, solver, out["messages"])
    out.update(certified_rate=cr["certified_rate"], stable=bool(cr["stable"]),
               exact_rate=cr["exact_rate"] if cr["exact_rate"] is not None
               else cr.get("exact_mean_square_rate"))
    return out


def fault_analysis(scenario, samples: int = _FAULT_SAMPLES, solver: str = "auto") -> list:
    """One entry per fault, in time order: {vehicle, kind, at, until, the network after it
    (:func:`network_after`), phrase} (module docstring)."""
    from drake_mon.scenario.faults import handover_plan

    out, gone = [], []
    base = None
    handovers = handover_plan(scenario)
    for f in sorted(scenario.faults, key=lambda f: f.at):
        holders = list(scenario.leaders)  # a chain of hand-overs: the role's last holder
        for h in handovers:
            if h["blind_since"] <= f.at + 1e-9:
                holders[h["channel"]] = h["to"]
        led = [scenario.names[i] for i in holders if i not in scenario.leaders]
        until = None if f.duration is None else float(f.at + f.duration)
        entry = {"vehicle": f.vehicle, "kind": f.kind, "at": float(f.at), "until": until}
        if f.kind == "lost" or (f.kind == "radio_lost" and until is None):
            gone.append(f.vehicle)
            entry.update(network_after(fleet_after(scenario, gone, led), samples, solver))
            entry["phrase"] = _phrase_left(f, entry)
        elif f.kind == "radio_lost":
            base = base or network_after(fleet_after(scenario, gone, led), samples, solver)
            entry.update(base, outage_mu=0.0)
            entry["phrase"] = (f"while {f.vehicle}'s radio is lost ({f.at:g}–{until:g} s) it "
                               f"is isolated (μ = 0 over any window inside the outage: (9) "
                               f"needs T > {f.duration:g} s); after it the network's μ is "
                               f"{entry['mu']:.4g}" + _rate(entry))
        else:
            entry.update(network_after(fleet_after(scenario, gone, led), samples, solver))
            span = "for good" if until is None else f"until {until:g} s"
            entry["phrase"] = (f"{f.vehicle}'s sensor is lost at {f.at:g} s ({span}): the "
                               f"network is unchanged (μ = {entry['mu']:.4g}"
                               + _rate(entry) + ")")
        out.append(entry)
    return out


def _rate(entry) -> str:
    if entry["certified_rate"]:
        return f"; certified rate {entry['certified_rate']:.4g} 1/s"
    if entry["stable"] and entry["exact_rate"] is not None:
        return f"; exact rate {entry['exact_rate']:.4g} 1/s, no certificate"
    return "; no rate certified"


def _phrase_left(f, entry) -> str:
    what = "is lost" if f.kind == "lost" else "loses its radio for good"
    head = f"after {f.vehicle} {what} at {f.at:g} s"
    if any("no leader left" in m for m in entry["messages"]):
        return f"{head} no leader is left: Theorem 1 does not apply"
    if not entry["mu"] > 0:
        return (f"{head} the network's μ is 0 (the vehicles left are not connected over any "
                "window): Theorem 1 does not apply")
    return f"{head} the network's μ is {entry['mu']:.4g}" + _rate(entry)
