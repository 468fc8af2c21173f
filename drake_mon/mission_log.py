"""The mission log: every signal of a simulated mission, as the arrays of ``mission.npz``.

Arrays (K log samples, n vehicles, n_l leaders, M graph changes):

    t (K,) [s]; gamma, gamma_dot (K, n) [s, –]; chi_I (K, n), NaN for leaders [–];
    gamma_dot_d (K,) [–] (the mean over the leaders' PacePI outputs; 1 without coordination);
    gamma_t (K,) [s] (the leaders' estimate γ̂_t, mean over leaders; without coordination the
    true η_t of the target's position); uav_state (K, n, 3) [m, m, rad] x, y, ψ;
    uav_command (K, n, 2) [m/s, rad/s] v, ω as applied; target_position (K, 2) [m];
    graph_times (M,) [s] the times at which the set of working links changed, the first 0;
    graph_adjacency (M, n, n) the 0/1 symmetric adjacency in force from each of those times;
    leaders (n_l,) int, 0-based; seed () the random seed; scenario () the scenario flown
    (every gain, bound and initial condition), as JSON text (``json.loads(str(a))``);
    pace_state (K, n_l or 2n_l) the PacePI state (I [s²], then the rate-limited γ̇_d) when
    coordinated.

``mission.json`` beside it holds the scenario, the metrics and the verdict.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from drake_mon.errors import FileFormatError
from drake_mon.files import read_npz

ARRAYS = ("t", "gamma", "gamma_dot", "chi_I", "gamma_dot_d", "gamma_t", "uav_state",
          "uav_command", "target_position", "graph_times", "graph_adjacency", "leaders",
          "seed", "scenario")

MONITORING_ARRAYS = ("target_time", "reference", "warp", "pace_state")
"""Arrays written and read when present: a monitoring mission's, and the PacePI state
``pace_state`` (K, n_l or 2n_l) [s², –] (I, then the rate-limited law's γ̇_d), which the
assumption checks (drake_mon.assumptions) evaluate the pace law on."""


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
    graph_adjacency: np.ndarray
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
    ending: object = None
    """When and why the run ended (a :class:`drake_mon.horizon.Ending`); kept in memory and
    summarized in the JSON's metrics["horizon"]; None for a log read from a file."""

    @property
    def n(self) -> int:
        return self.gamma.shape[1]

    def arrays(self) -> dict:
        """The arrays of ``mission.npz`` (:data:`ARRAYS`), as written.

        Returns:
            dict: name -> array (the scenario as a 0-d JSON string).
        """
        out = {}
        for name in ARRAYS:
            value = getattr(self, name)
            if name in ("leaders", "seed"):
                out[name] = np.asarray(value, dtype=np.int64)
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
            FileFormatError: for a file that is not a mission log.
        """
        a = read_npz(path, required=ARRAYS)
        try:
            scenario = json.loads(str(a["scenario"]))
            return MissionLog(t=a["t"], gamma=a["gamma"], gamma_dot=a["gamma_dot"],
                              chi_I=a["chi_I"], gamma_dot_d=a["gamma_dot_d"],
                              gamma_t=a["gamma_t"], uav_state=a["uav_state"],
                              uav_command=a["uav_command"],
                              target_position=a["target_position"],
                              graph_times=a["graph_times"],
                              graph_adjacency=a["graph_adjacency"],
                              leaders=a["leaders"].astype(int), seed=int(a["seed"]),
                              coordination=bool(np.any(a["graph_adjacency"])
                                                or not np.allclose(a["gamma_dot_d"], 1.0)),
                              scenario=scenario,
                              **{k: a[k] for k in MONITORING_ARRAYS if k in a})
        except (KeyError, ValueError, TypeError) as e:
            raise FileFormatError(str(path), f"not a mission log ({e})") from None
