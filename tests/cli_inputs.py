"""Inputs for the command-line tests and the bad-input probe: the paper scenario mutated,
small campaigns, plan files, and a snapshot of a folder (to assert that nothing changed)."""

import copy
import hashlib
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"
PAPER_TEXT = PAPER.read_text()
_PAPER = yaml.safe_load(PAPER_TEXT)


def paper() -> dict:
    """The paper scenario as plain data (a fresh copy)."""
    return copy.deepcopy(_PAPER)


def leaves(node, path=()):
    """(path, value) of every number, bool and string of plain scenario data (None left out),
    a path being the keys and list indices from the top."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from leaves(v, path + (i,))
    elif node is not None:
        yield path, node


def mutated(path, value, data=None) -> dict:
    """The paper scenario (or ``data``) with the field at ``path`` (keys and list indices)
    set to ``value``."""
    d = paper() if data is None else data
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return d


def field_name(path) -> str:
    """('vehicles', 0, 'initial_heading') -> 'vehicles[0].initial_heading'."""
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else ("." if out else "") + k
    return out


def campaign(**over) -> dict:
    """A two-run campaign over the scenario file s.yaml."""
    c = {"name": "c", "base": "s.yaml", "runs": 1, "master_seed": 1,
         "parameters": [{"field": "network.dropout_probability", "linspace": [0.0, 0.5, 2]}]}
    c.update(over)
    return c


def offset_plan() -> dict:
    """The arrays of the paper scenario's optimizer-free plan (plan.npz)."""
    from drake_mon.planning.reference import offset_path_plan
    from drake_mon.scenario import load_scenario
    return {k: np.asarray(v) for k, v in offset_path_plan(load_scenario(PAPER)).arrays().items()}


def nan_plan() -> dict:
    """The same plan with one NaN control point."""
    arrays = offset_plan()
    arrays["control_points"] = arrays["control_points"].copy()
    arrays["control_points"][1, 2, 3, 0] = np.nan
    return arrays


def write_files(d: Path, files: dict) -> None:
    """name -> content: a dict (written as YAML), bytes, str, a function returning the
    arrays of an .npz file, or an object whose ``make()`` returns the bytes."""
    for name, content in files.items():
        path = Path(d) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if hasattr(content, "make"):  # bytes computed when written
            path.write_bytes(content.make())
        elif callable(content):
            with open(path, "wb") as f:
                np.savez(f, **content())
        elif isinstance(content, dict):
            path.write_text(yaml.safe_dump(content, sort_keys=False, allow_unicode=True))
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)


def snapshot(d: Path) -> dict:
    """relative path -> SHA-256 of every file (None for a folder) under ``d``."""
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file()
            else None for p in sorted(Path(d).rglob("*"))}


_CACHE = {}


def _cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return {k: np.array(v, copy=True) for k, v in _CACHE[key].items()}


def good_plan() -> dict:
    """The arrays of a good plan.npz (the paper scenario's offset plan; a fresh copy)."""
    return _cached("plan", offset_plan)


def good_log() -> dict:
    """The arrays of a good mission.npz: 3 s of the paper mission flown on the offset plan
    (simulated once per process; a fresh copy)."""
    def make():
        from drake_mon.mission import simulate
        from drake_mon.planning.reference import offset_path_plan
        from drake_mon.scenario import load_scenario
        scenario = load_scenario(PAPER)
        scenario.t_final = 3.0
        return simulate(scenario, offset_path_plan(scenario)).arrays()
    return _cached("log", make)


def changed(base, **changes):
    """A function returning ``base()`` with each named array replaced: by ``value``, by
    ``value(arrays)`` when callable, or removed when None (one field broken at a time)."""
    def make():
        arrays = base()
        for name, value in changes.items():
            if value is None:
                arrays.pop(name)
            else:
                arrays[name] = np.asarray(value(arrays) if callable(value) else value)
        return arrays
    return make


def every_log_array(arrays, f) -> dict:
    """``arrays`` with ``f`` applied to every array of K samples (the first axis)."""
    K = arrays["t"].shape[0]
    return {k: (f(v) if v.ndim and v.shape[0] == K else v) for k, v in arrays.items()}


def npz_claiming(arrays: dict, name: str, shape) -> bytes:
    """An .npz of ``arrays`` whose array ``name`` has a header claiming ``shape`` (float64)
    and no data: a file that would take any amount of memory if it were loaded."""
    import io
    import zipfile
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        for key, value in arrays.items():
            member = io.BytesIO()
            if key == name:
                np.lib.format.write_array_header_2_0(
                    member, {"descr": "<f8", "fortran_order": False, "shape": tuple(shape)})
            else:
                np.lib.format.write_array(member, np.asarray(value), allow_pickle=False)
            z.writestr(key + ".npy", member.getvalue())
    return out.getvalue()
