"""The ``network`` section: a switching topology times independent packet dropouts, what a
link delivers, and the communication delay of every message. Units: seconds, hertz."""

import dataclasses
import typing

from drake_mon.scenario.validation import Fields
from drake_mon.scenario.limits import MAX_TIME, MIN_DURATION, MAX_RATE, MAX_DELAY


Optional = typing.Optional

DELAY_DISTRIBUTIONS = ("uniform", "exponential")
"""Distributions of a random delay per message (``network.delay.distribution``)."""

@dataclasses.dataclass
class GraphEpoch:
    """One graph of a switching schedule, in force for ``duration`` seconds."""

    duration: float = 1.0
    """How long the graph is in force [s], > 0."""

    edges: list[list[str]] = dataclasses.field(default_factory=list)
    """Undirected links as pairs of vehicle names."""

    def validate(self, f: Fields) -> None:
        f.number("duration", ge=MIN_DURATION, le=MAX_TIME, unit="s")
        for e, edge in enumerate(self.edges):
            f.require(len(edge) == 2 and edge[0] != edge[1], "edges", "an edge is a pair of "
                      f"two different vehicle names, got {edge}", index=e)


@dataclasses.dataclass
class DelayConfig:
    """The communication delay of every message (beyond the paper's assumption 2): a message
    sent at update t_k reaches its neighbour at t_k + τ_k and is used from then on.

    Either a constant delay, ``{seconds: τ}`` (τ_k = τ), or a bounded random one, ``{max:
    τ_max, distribution: uniform}``: each message (update k, receiver i, sender j) has its own
    τ_k,ij in [0, τ_max], drawn from the seeded stream ``default_rng([seed, 3, block])``
    (:data:`drake_mon.systems.delivery.DELAY_STREAM`; the network's links use stream 2, the
    sensors 10 + ℓ, so no other draw changes) and taken on the receive grid of period
    δ = h/q ≤ 10 ms (h the network period): τ_k,ij = δ·⌊τ̃/δ⌋, τ̃ from the distribution. A
    receiver uses the freshest message that has arrived from each sender (an older one
    arriving later is ignored). Sampled delivery: a message per update, dead-reckoned from
    its stamp t_k; continuous: a message per δ-sample s with its own delay τ_s, which gives
    γ_j(t − τ_s) (dead-reckoned from s) until a fresher sample arrives."""

    seconds: float = 0.0
    """The constant delay τ [s], ≥ 0 (0, the default, is the paper's network)."""

    max: Optional[float] = None
    """The bound τ_max [s] of a random delay per message (unset: the constant ``seconds``);
    0 ≤ τ_max ≤ 10 s, not together with ``seconds``."""

    distribution: Optional[str] = None
    """The distribution of a random delay on [0, τ_max]: "uniform" (the default when ``max``
    is given), or "exponential" (of mean ``mean`` before truncation, truncated at τ_max:
    most messages fast, a tail of slow ones); only with ``max``."""

    mean: Optional[float] = None
    """[s] The exponential distribution's mean 1/λ before truncation (> 0, ≤ 10 s); only, and
    required, with distribution "exponential"."""

    def validate(self, f: Fields) -> None:
        f.number("seconds", ge=0, le=MAX_DELAY, unit="s")
        f.number("max", ge=0, le=MAX_DELAY, unit="s")
        f.number("mean", gt=0, le=MAX_DELAY, unit="s")
        if self.max is None:
            f.require(self.distribution is None, "distribution",
                      "a distribution needs max (the bound of the random delay), got "
                      f"{self.distribution!r} without it")
            f.require(self.mean is None, "mean", "a mean needs max and distribution "
                      f"exponential, got {self.mean} without them")
            return
        f.require(self.seconds == 0, "max", "give either seconds (a constant delay) or max "
                  f"(a random one), not both: got seconds {self.seconds} and max {self.max}")
        if self.distribution is not None:
            f.one_of("distribution", DELAY_DISTRIBUTIONS)
        exponential = self.law == "exponential"
        f.require(exponential == (self.mean is not None), "mean",
                  "the exponential distribution needs its mean (and only it has one), got "
                  f"distribution {self.law!r} with mean {self.mean}")

    @property
    def random(self) -> bool:
        """A random delay per message (``max`` given)."""
        return self.max is not None

    @property
    def bound(self) -> float:
        """The largest delay of any message [s]."""
        return float(self.max if self.max is not None else self.seconds)

    @property
    def law(self) -> str:
        """The random delay's distribution ("uniform" unless given)."""
        return self.distribution or "uniform"


@dataclasses.dataclass
class NetworkConfig:
    """The communication network: a switching topology times independent packet dropouts."""

    rate: float = 10.0
    """Communication rate [Hz]: links are redrawn and messages exchanged at this rate."""

    topology: str = "schedule"
    """"schedule" (the graphs of ``schedule``, repeated periodically) or "random" (each pair
    linked independently with ``edge_probability`` at each update)."""

    schedule: list[GraphEpoch] = dataclasses.field(default_factory=list)
    """The graph schedule for topology "schedule"; empty means the complete graph."""

    edge_probability: float = 0.5
    """Link probability of the random graph process, in [0, 1]."""

    dropout_probability: float = 0.0
    """Probability that a link of the topology loses its message at an update, in [0, 1)."""

    delivery: str = "sampled"
    """What a working link delivers: "sampled" (default) — at each update the neighbour's
    (γ_j, γ̇_j) of that instant, dead-reckoned in between; "continuous" — the neighbour's
    current γ_j while the link is up (Eq. 13/14 exactly, L(t) constant between updates)."""

    delay: DelayConfig = dataclasses.field(default_factory=DelayConfig)
    """The communication delay (``{seconds: τ}``, or ``{max: τ_max, distribution: uniform}``
    for a random delay per message); none by default (the paper's assumption 2). Sampled:
    the message of t_k (stamped t_k) is used from t_k + τ on, dead-reckoned as without delay;
    continuous: the neighbour's γ_j(t − τ)."""

    def validate(self, f: Fields) -> None:
        f.number("rate", gt=0, le=MAX_RATE, unit="Hz")
        f.one_of("topology", ("schedule", "random"))
        f.number("edge_probability", ge=0, le=1)
        f.number("dropout_probability", ge=0, lt=1)
        f.one_of("delivery", ("sampled", "continuous"))
