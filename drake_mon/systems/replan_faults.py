"""What the Replanner knows of the faults (:mod:`drake_mon.scenario.faults`): each learned
at its first check at or after ``at + detection_delay``, the leaders' pace-law channels after
a hand-over, and which leaders' samples it still trusts."""

from __future__ import annotations

import numpy as np


class FaultBook:
    """The fault bookkeeping of :class:`~drake_mon.systems.replanner.Replanner` (a mixin: it
    reads the Replanner's scenario, ``faults``, ``_fault_plan``, ``_handovers``, ``_lost``
    and ``_sample``)."""

    @staticmethod
    def _fault_schedule(scenario) -> list:
        """(learn time, fault index, vehicle index) of every fault, in time order."""
        names = scenario.names
        out = [(float(f.at + f.detection_delay), j, names.index(f.vehicle))
               for j, f in enumerate(scenario.faults)]
        return sorted(out)

    def _learn(self, t, xd) -> None:
        """The faults learned by the check at t (:attr:`faults`; a loss, or a radio lost for
        good, marks the vehicle learned lost)."""
        lost = None
        for when, j, v in self._fault_plan:
            if when > t + 1e-9 or any(f["fault"] == j for f in self.faults):
                continue
            f = self.scenario.faults[j]
            until = None if f.duration is None else float(f.at + f.duration)
            self.faults.append({"fault": j, "vehicle": f.vehicle, "kind": f.kind,
                                "at": float(f.at), "until": until, "learned": float(t)})
            if f.kind == "lost" or (f.kind == "radio_lost" and until is None):
                lost = np.array(xd.get_vector(self._lost).value()) if lost is None else lost
                lost[v] = max(lost[v], 1.0)
            if f.kind in ("lost", "sensor_lost") and not self._seeing(t).any():
                self.faults[-1]["unobserved"] = float(t)
        if lost is not None:
            xd.get_mutable_vector(self._lost).SetFromVector(lost)
        names = self.scenario.names
        for h in self._handovers:
            if t >= h["at"] - 1e-9 and not any(f["kind"] == "handover" and f["at"] == h["at"]
                                               for f in self.faults):
                self.faults.append({"fault": None, "vehicle": names[h["from"]],
                                    "kind": "handover", "to": names[h["to"]],
                                    "at": float(h["at"]), "until": None, "learned": float(t)})

    def _owners(self, t) -> list:
        """The vehicle of each leader's pace-law channel at t (a hand-over moves one)."""
        out = list(self.leaders)
        for h in self._handovers:
            if t >= h["at"] - 1e-9:
                out[h["channel"]] = h["to"]
        return out

    def _known(self, t, kinds, vehicle=None) -> list:
        """The learned faults of ``kinds`` in force at t (of ``vehicle`` when given)."""
        return [f for f in self.faults if f["kind"] in kinds
                and (vehicle is None or f["vehicle"] == self.scenario.names[vehicle])
                and (f["until"] is None or t < f["until"] - 1e-9)]

    def _seeing(self, t) -> np.ndarray:
        """(n_l,) bool: the leaders whose sensor the Replanner knows to measure at t."""
        return np.array([not self._known(t, ("lost", "sensor_lost"), i)
                         for i in self._owners(t)], bool)

    def _samples(self, context, t) -> np.ndarray:
        """(m, 3) the samples [γ̂, r̂, t_k] of the leaders known to see the target at t (all
        of them, each flying on its prediction, when none does)."""
        s = np.array(self._sample.Eval(context)).reshape(-1, 3)
        seeing = self._seeing(t)
        return s[seeing] if seeing.any() else s
