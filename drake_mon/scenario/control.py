"""The ``coordination`` and ``tracker`` sections: the gains and bounds of time coordination
(Eq. 13/14), the leaders' pace law (Eq. 23) with (4), (5), (17), (18), and the virtual
target tracker (Problem 2)."""

import dataclasses

from drake_mon.scenario.validation import Fields
from drake_mon.scenario.limits import MAX_GAIN


@dataclasses.dataclass
class CoordinationConfig:
    """Time coordination (Eq. 13/14), the pace law (Eq. 23) and their bounds (4), (5), (17), (18)."""

    a: float = 1.75
    """Coupling gain a of Eq. 13 [1/s²]."""

    b: float = 4.25
    """Damping gain b of Eq. 13 [1/s]."""

    k: float = 0.6
    """Integral gain k of the followers' χ_I in Eq. 13 [1/s²]."""

    kp: float = 0.5
    """Proportional gain of the pace law Eq. 23 (stabilizing sign, see PacePI) [1/s]."""

    ki: float = 0.05
    """Integral gain of the pace law Eq. 23 [1/s²]."""

    gamma_dot_max: float = 0.3
    """γ̇_i,max of (4): 1 − γ̇_i,max ≤ γ̇_i ≤ 1 + γ̇_i,max, in (0, 1)."""

    gamma_ddot_max: float = 0.1
    """γ̈_i,max of (5) [1/s]."""

    gamma_dot_d_max: float = 0.25
    """γ̇_d,max of (17); PacePI saturates γ̇_d to 1 ± γ̇_d,max."""

    gamma_ddot_d_max: float = 0.1
    """γ̈_d,max of (18) [1/s]."""

    pace_law: str = "feedforward"
    """What the leaders fly (drake_mon.systems.pace): "feedforward" (the default) — a
    first-order filter, its rate clipped to γ̈_d,max, on r̂ + k_p e + k_i I: the target's
    estimated rate (through the warp) fed forward in place of Eq. 23's 1, so (17) and (18)
    hold by construction and a change of the target's rate is followed as soon as it is
    estimated; "rate_limited" — the same filter on Eq. 23's output; "paper" — Eq. 23's
    output as printed, which jumps at every sensor sample (so (18) fails). The paper's
    reproduction (diagrams/paper_3uav.yaml) names its law."""

    pace_bandwidth: float = 2.0
    """ω of the rate-limited pace law [1/s] (its filter's bandwidth; ignored by "paper")."""

    def validate(self, f: Fields) -> None:
        for name in ("a", "b", "k", "kp", "ki", "gamma_ddot_max", "gamma_ddot_d_max",
                     "pace_bandwidth"):
            f.number(name, gt=0, le=MAX_GAIN)
        f.one_of("pace_law", ("paper", "rate_limited", "feedforward"))
        f.number("gamma_dot_max", gt=0, lt=1)
        f.number("gamma_dot_d_max", gt=0, lt=1)


@dataclasses.dataclass
class TrackerConfig:
    """Virtual target tracking (Problem 2), Kanayama et al. (1990) gains."""

    k_x: float = 0.5
    """Along-track gain K_x [1/s]."""

    k_y: float = 0.05
    """Cross-track gain K_y [1/m²]."""

    k_theta: float = 0.6
    """Heading gain K_θ [1/m]."""

    def validate(self, f: Fields) -> None:
        for name in ("k_x", "k_y", "k_theta"):
            f.number(name, gt=0, le=MAX_GAIN)
