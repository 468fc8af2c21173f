"""The mission log: every signal of a simulated mission, as the arrays of ``mission.npz``.

Arrays (K log samples, n vehicles, n_l leaders, M graph changes):

    t (K,) [s]; gamma, gamma_dot (K, n) [s, –]; chi_I (K, n), NaN for leaders [–];
    gamma_dot_d (K,) [–] (the mean over the leaders' PacePI outputs; 1 without coordination);
    gamma_t (K,) [s] (the leaders' estimate γ̂_t, mean over leaders; without coordination the
    true η_t of the target's position); uav_state (K, n, 3) [m, m, rad] x, y, ψ;
    uav_command (K, n, 2) [m/s, rad/s] v, ω as applied; target_position (K, 2) [m];
    graph_times (M,) [s] the times at which the set of working links changed, the first 0;
    graph_pairs (L, 2) int, the vehicle pairs (i < j, 0-based) linked at some time of the run;
    graph_links (M, L) bool, which of those pairs are linked from each of those times (the
    adjacency in force, A_ij = A_ji = 1 for a linked pair, is built from them on demand:
    :attr:`MissionLog.graph_adjacency`, :meth:`MissionLog.adjacency_at`; a log written
    before, with the dense ``graph_adjacency`` (M, n, n) instead, is still read);
    leaders (n_l,) int, 0-based; seed () the random seed; scenario () the scenario flown
    (every gain, bound and initial condition), as JSON text (``json.loads(str(a))``);
    pace_state (K, n_l, 2n_l or 2n_l + 1) the PacePI state (I [s²], then the rate-limited
    γ̇_d, then the feedforward law's follower offset o) when coordinated.

``mission.json`` beside it holds the scenario, the metrics and the verdict.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from drake_mon.scenario.file_fields import ArrayFields, json_kind, short
from drake_mon.util.files import read_npz

ARRAYS = ("t", "gamma", "gamma_dot", "chi_I", "gamma_dot_d", "gamma_t", "uav_state",
          "uav_command", "target_position", "graph_times", "graph_pairs", "graph_links",
          "leaders", "seed", "scenario")

OLD_GRAPH = "graph_adjacency"
"""The dense graph history (M, n, n) of logs written before the links per change."""


def links_of_adjacency(adjacency):
    """(graph_links (M, L) bool, graph_pairs (L, 2) int) of a dense history (M, n, n) of
    symmetric 0/1 adjacencies: the pairs i < j linked at some time, and when."""
    A = np.asarray(adjacency) != 0
    n = A.shape[1]
    i, j = np.triu_indices(n, 1)
    upper = A[:, i, j]
    used = np.flatnonzero(upper.any(axis=0))
    return upper[:, used], np.stack([i[used], j[used]], axis=1).astype(np.int64)


def adjacency_of_links(links, pairs, n: int) -> np.ndarray:
    """(M, n, n) float 0/1: the symmetric adjacencies of ``links`` (M, L) over ``pairs``
    (L, 2) (:func:`links_of_adjacency` inverted)."""
    links = np.asarray(links, bool)
    pairs = np.asarray(pairs, int).reshape(-1, 2)
    A = np.zeros((len(links), n, n))
    A[:, pairs[:, 0], pairs[:, 1]] = links
    A[:, pairs[:, 1], pairs[:, 0]] = links
    return A

FLIGHT_ARRAYS = ("wind", "wind_estimate", "air_state")
"""A flight mission's arrays (drake_mon.mission.flight), each (K, 2n): the wind each vehicle is
in and its estimate [m/s] (w_x, w_y per vehicle), and the fixed-wing model's φ [rad], v_a
[m/s] per vehicle."""

MONITORING_ARRAYS = ("target_time", "reference", "warp", "pace_state") + FLIGHT_ARRAYS
"""Arrays written and read when present: a monitoring mission's, and the PacePI state
``pace_state`` (K, n_l, 2n_l or 2n_l + 1) [s², –] (I, then the rate-limited law's γ̇_d,
then the feedforward law's follower offset o), which the
assumption checks (drake_mon.metrics.assumptions) evaluate the pace law on."""


@dataclasses.dataclass
class MissionLog:
    t: np.ndarray
    gamma: np.ndarray
    gamma_dot: np.ndarray
    chi_I: np.ndarray
    gamma_dot_d: np.ndarray
    gamma_t: np.ndarray
    uav_state: np.ndarray
    uav_command: np.ndarray
    target_position: np.ndarray
    graph_times: np.ndarray
    graph_links: np.ndarray
    """(M, L) bool: which of ``graph_pairs`` are linked from each of ``graph_times``."""
    graph_pairs: np.ndarray
    """(L, 2) int: the pairs (i < j) linked at some time of the run."""
    leaders: np.ndarray
    seed: int
    scenario: dict
    """The scenario flown, as plain data (:func:`~drake_mon.scenario.scenario_to_dict`)."""
    coordination: bool = True
    saturation: np.ndarray | None = None
    """(K, n_l) PacePI saturation flags (+1/−1/0); kept in memory and summarized in the JSON."""
    wall_seconds: float = 0.0
    target_time: np.ndarray | None = None
    """(K, n) τ_i, each vehicle's target virtual time under the warp in force [s]
    (monitoring missions, drake_mon.replanning); None otherwise."""
    reference: np.ndarray | None = None
    """(K, 6n) the trackers' reference p_i, p_i', p_i'' of the plan in force (monitoring)."""
    warp: np.ndarray | None = None
    """(K, 3) [γ_0, T_0, 1/r] of the plan in force (monitoring)."""
    pace_state: np.ndarray | None = None
    """(K, n_l or 2n_l) the PacePI state: I per leader [s²], then γ̇_d per leader when the
    pace law is rate-limited (None without coordination)."""
    replans: list | None = None
    """The replans of a monitoring run (drake_mon.systems.replanner records); in memory
    and in mission.json."""
    plans_flown: list | None = None
    """(plan, warp, switch time) of each plan flown (in memory only)."""
    faults: list | None = None
    """The faults the Replanner learned, {fault, vehicle, kind, at, until, learned, …}
    (drake_mon.systems.replanner; in memory and in mission.json's metrics["faults"])."""
    wind: np.ndarray | None = None
    """(K, 2n) the wind each vehicle is in [m/s] (flight missions with a wind section)."""
    wind_estimate: np.ndarray | None = None
    """(K, 2n) each vehicle's wind estimate ŵ_i [m/s] (flight missions with wind)."""
    air_state: np.ndarray | None = None
    """(K, 2n) the fixed-wing model's bank angle φ_i [rad] and airspeed v_a,i [m/s]."""
    ending: object = None
    """When and why the run ended (a :class:`drake_mon.mission.horizon.Ending`); kept in memory and
    summarized in the JSON's metrics["horizon"]; None for a log read from a file."""

    @property
    def n(self) -> int:
        return self.gamma.shape[1]

    @property
    def graph_adjacency(self) -> np.ndarray:
        """(M, n, n) float 0/1: the adjacency in force from each of ``graph_times``, built
        from the links on demand (the readers that need matrices: μ, Theorem 1's checks)."""
        return adjacency_of_links(self.graph_links, self.graph_pairs, self.n)

    def adjacency_at(self, index: int) -> np.ndarray:
        """(n, n) float 0/1: the adjacency in force from ``graph_times[index]``."""
        return adjacency_of_links(self.graph_links[index:index + 1], self.graph_pairs,
                                  self.n)[0]

    @staticmethod
    def graph_of_adjacency(adjacency) -> dict:
        """``graph_links`` and ``graph_pairs`` of a dense history (M, n, n), as keyword
        arguments of the constructor."""
        links, pairs = links_of_adjacency(adjacency)
        return {"graph_links": links, "graph_pairs": pairs}

    def arrays(self) -> dict:
        """The arrays of ``mission.npz`` (:data:`ARRAYS`), as written.

        Returns:
            dict: name -> array (the scenario as a 0-d JSON string).
        """
        out = {}
        for name in ARRAYS:
            value = getattr(self, name)
            if name in ("leaders", "seed", "graph_pairs"):
                out[name] = np.asarray(value, dtype=np.int64).reshape(
                    (-1, 2) if name == "graph_pairs" else np.shape(value))
            elif name == "graph_links":
                out[name] = np.asarray(value, dtype=bool)
            elif name == "scenario":
                out[name] = np.asarray(json.dumps(value, sort_keys=True))
            else:
                out[name] = np.asarray(value, dtype=float)
        for name in MONITORING_ARRAYS:
            if getattr(self, name) is not None:
                out[name] = np.asarray(getattr(self, name), dtype=float)
        return out

    @staticmethod
    def load(path) -> "MissionLog":
        """Reads a mission log from ``mission.npz``.

        Args:
            path: the file.

        Returns:
            MissionLog: the log (``ending`` None, ``saturation`` None).

        Raises:
            FileFormatError: naming the file and the array at fault (:func:`check_log_arrays`).
        """
        a = read_npz(path, max_bytes=MAX_LOG_BYTES)
        scenario = check_log_arrays(a, path)
        if OLD_GRAPH in a:  # written before the links per change
            a["graph_links"], a["graph_pairs"] = links_of_adjacency(a[OLD_GRAPH])
        return MissionLog(t=a["t"], gamma=a["gamma"], gamma_dot=a["gamma_dot"],
                          chi_I=a["chi_I"], gamma_dot_d=a["gamma_dot_d"],
                          gamma_t=a["gamma_t"], uav_state=a["uav_state"],
                          uav_command=a["uav_command"],
                          target_position=a["target_position"],
                          graph_times=a["graph_times"],
                          graph_links=np.asarray(a["graph_links"], bool),
                          graph_pairs=np.asarray(a["graph_pairs"], np.int64).reshape(-1, 2),
                          leaders=a["leaders"].astype(int), seed=int(a["seed"]),
                          coordination=bool(np.any(a["graph_links"])
                                            or not np.allclose(a["gamma_dot_d"], 1.0)),
                          scenario=scenario,
                          **{k: a[k] for k in MONITORING_ARRAYS if k in a})


def check_log_arrays(a: dict, source) -> dict:
    """Checks the arrays of a ``mission.npz`` (the module's table: every array present with
    its dtype and a shape consistent in K ≥ 2, n ≥ 2, 1 ≤ n_l < n, M ≥ 1; t increasing and finite,
    every signal finite except chi_I, gamma_t and the monitoring arrays (NaN allowed, never
    ±inf); graph_times never decreasing from t[0] within the log; the adjacency 0/1 and
    symmetric (or, in a log written before, the dense adjacency 0/1 and symmetric); the graph
    pairs distinct, i < j, within [0, n), the links 0/1; leaders distinct indices in [0, n); seed in [0, 2⁶³ − 1]; scenario the JSON
    text of an object, at most :data:`MAX_SCENARIO_TEXT` characters; K·n at most
    ``MAX_LOG_VALUES``). Returns the scenario as plain data.

    Raises:
        FileFormatError: naming ``source: ARRAY``.
    """
    from drake_mon.scenario import MAX_LOG_VALUES, MAX_TIME

    f = ArrayFields(a, source)
    old = OLD_GRAPH in a and "graph_links" not in a and "graph_pairs" not in a
    f.present([k for k in ARRAYS if not (old and k in ("graph_links", "graph_pairs"))])
    f.array("t", ("K",), minimum={"K": 2})
    f.increasing("t")
    f.within("t", ge=0, le=MAX_TIME)
    f.array("gamma", ("K", "n"), minimum={"n": 2})
    f.require(f.dims["K"] * f.dims["n"] <= MAX_LOG_VALUES, "gamma",
              f"holds {f.dims['K']} samples × {f.dims['n']} vehicles (at most "
              f"{MAX_LOG_VALUES:,}), got shape {a['gamma'].shape}")
    for name, shape, nan_ok in (("gamma_dot", ("K", "n"), False), ("chi_I", ("K", "n"), True),
                                ("gamma_dot_d", ("K",), False), ("gamma_t", ("K",), True),
                                ("uav_state", ("K", "n", 3), False),
                                ("uav_command", ("K", "n", 2), False),
                                ("target_position", ("K", 2), False)):
        f.array(name, shape, nan_ok=nan_ok)
    f.array("graph_times", ("M",), minimum={"M": 1})
    f.increasing("graph_times", strict=False)
    f.within("graph_times", ge=float(a["t"][0]), le=float(a["t"][-1]))
    if old:
        adj = f.array(OLD_GRAPH, ("M", "n", "n"), kind="b")
        asymmetric = np.flatnonzero((adj != np.swapaxes(adj, 1, 2)).any(axis=(1, 2)))
        f.require(not asymmetric.size, OLD_GRAPH, "must be symmetric (links work both "
                  f"ways), got an asymmetric matrix at index {asymmetric[:1].tolist()}")
    else:
        _check_links(f)
    leaders = f.array("leaders", ("n_l",), kind="i", minimum={"n_l": 1},
                      maximum={"n_l": f.dims["n"] - 1})
    f.within("leaders", ge=0, lt=f.dims["n"])
    f.require(len(set(leaders.tolist())) == leaders.size, "leaders",
              f"must be distinct vehicle indices, got {short(leaders.tolist())}")
    f.scalar("seed", ge=0, le=2 ** 63 - 1, kind="i")
    f.array("target_time", ("K", "n"), optional=True, nan_ok=True)
    f.array("reference", ("K", "6n"), optional=True, nan_ok=True)
    f.array("warp", ("K", 3), optional=True, nan_ok=True)
    pace = f.array("pace_state", ("K", "P"), optional=True)  # the PacePI state
    n_l = int(leaders.size)
    f.require(pace is None or pace.shape[1] in (n_l, 2 * n_l, 2 * n_l + 1), "pace_state",
              f"must have n_l, 2n_l or 2n_l + 1 columns (I, then the rate-limited γ̇_d, then "
              f"the feedforward law's follower offset; n_l = {n_l}), "
              f"got shape {None if pace is None else pace.shape}")
    for name in FLIGHT_ARRAYS:
        f.array(name, ("K", "2n"), optional=True)
    text = f.array("scenario", (), kind="U").item()
    f.require(len(text) <= MAX_SCENARIO_TEXT, "scenario", f"holds {len(text):,} characters "
              f"(at most {MAX_SCENARIO_TEXT:,}), got more")
    try:
        scenario = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as e:
        f.fail("scenario", f"must be the JSON text of the scenario flown, got {short(text)} "
               f"({short(e, 60)})")
    f.require(isinstance(scenario, dict), "scenario", "must be the JSON text of the scenario "
              f"flown (an object), got {json_kind(scenario)}")
    return scenario


def _check_links(f) -> None:
    """graph_pairs (L, 2): distinct pairs i < j of vehicles; graph_links (M, L) 0/1."""
    pairs = f.array("graph_pairs", ("L", 2), kind="i")
    f.within("graph_pairs", ge=0, lt=f.dims["n"])
    bad = np.flatnonzero(pairs[:, 0] >= pairs[:, 1])
    f.require(not bad.size, "graph_pairs", "must hold pairs i < j (each link once), got "
              f"{short(pairs[bad[:1]].tolist())} at index {bad[:1].tolist()}")
    f.require(len(np.unique(pairs, axis=0)) == len(pairs), "graph_pairs",
              "must hold distinct pairs, got a pair twice")
    f.array("graph_links", ("M", "L"), kind="b")


MAX_SCENARIO_TEXT = 10 ** 7
"""Most characters of the scenario stored in a mission log."""

MAX_LOG_BYTES = 2 * 10 ** 9
"""Most bytes of the arrays of a mission log, checked from its headers before loading: the
largest log the scenario's bounds allow (10⁷ samples × vehicles, ~17 float64 each with the
monitoring arrays) takes ~1.4 GB."""
