"""Value rules of the files drake_mon reads back: the arrays of an ``.npz`` and its JSON sidecar.

The counterpart of :mod:`drake_mon.scenario.validation` for files: a loader states each array's rule
next to the others through an :class:`ArrayFields` bound to the file::

    f = ArrayFields(arrays, "out/plan.npz")
    cp = f.array("control_points", ("n", "S", "N+1", 2), minimum={"n": 1, "S": 1, "N": 3})
    f.array("segment_breaks", ("S+1",))
    f.increasing("segment_breaks", start=0.0, end=t_f, unit="s")

Each rule checks presence, the kind of the dtype (numbers, integers, text), the number of
dimensions and each dimension against the others (a dimension named by a letter is bound
the first time it is seen, so that every later array must agree with it), finiteness, ranges
and monotone sequences. The first violation raises :class:`~drake_mon.util.errors.FileFormatError`
whose ``where`` is ``FILE: ARRAY`` and whose message ends with ``got …`` (a value is shown
in at most ~80 characters). :func:`sidecar` reads the JSON beside a file (UTF-8, a JSON
object) and :class:`JsonFields` checks its keys the same way.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from drake_mon.util.errors import FileFormatError
from drake_mon.scenario.typed_yaml import show
from drake_mon.scenario.validation import fmt, interval

_KINDS = {"f": ("fiu", "numbers"), "i": ("iu", "integers"), "b": ("biuf", "0/1 flags"),
          "U": ("U", "text")}

_DIM = re.compile(r"^(\d*)([A-Za-z_]\w*)([+-]\d+)?$")


def short(text, limit: int = 80) -> str:
    """``text`` on one line and at most ``limit`` characters (ending "…" when cut)."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _show_array(a: np.ndarray) -> str:
    if a.ndim == 0:
        return show(a.item())
    return short(np.array2string(a.ravel()[:6], precision=4, separator=", ")
                 + (" …" if a.size > 6 else ""))


class ArrayFields:
    """Rules about the arrays of one file ``source``; each raises FileFormatError naming
    ``source: ARRAY``. ``dims`` holds the dimensions bound so far (``dims["n"]``)."""

    def __init__(self, arrays: dict, source):
        self.arrays = arrays
        self.source = str(source)
        self.dims: dict[str, int] = {}
        self._bound_by: dict[str, str] = {}

    def fail(self, name: str, message: str):
        raise FileFormatError(f"{self.source}: {name}", message)

    def require(self, ok: bool, name: str, message: str) -> None:
        if not ok:
            self.fail(name, message)

    def present(self, names) -> None:
        """Every array of ``names`` is in the file (all missing ones named at once)."""
        missing = [k for k in names if k not in self.arrays]
        if missing:
            raise FileFormatError(self.source, f"missing arrays {short(missing)} (not a "
                                  "complete file of its kind)")

    def _dim(self, name: str, spec, size: int, minimum: dict, maximum: dict,
             shape_text: str) -> None:
        if isinstance(spec, int):
            self.require(size == spec, name, f"must have shape {shape_text}, got {size} "
                         f"where {spec} belongs")
            return
        m = _DIM.match(spec)
        if m is None:
            raise ValueError(f"bad dimension {spec!r}")
        factor = int(m.group(1) or 1)
        symbol = m.group(2)
        offset = int(m.group(3) or 0)
        if symbol in self.dims:
            want = factor * self.dims[symbol] + offset
            self.require(size == want, name, f"must have shape {shape_text} with {symbol} = "
                         f"{self.dims[symbol]} ({self._bound_by[symbol]}), got {size} for "
                         f"{spec}")
            return
        value, rest = divmod(size - offset, factor)
        self.require(rest == 0, name, f"must have shape {shape_text}, got {size} for {spec}")
        lo, hi = minimum.get(symbol, 0), maximum.get(symbol)
        if not (value >= lo and (hi is None or value <= hi)):
            bound = f"≥ {lo}" if hi is None else f"in [{lo}, {hi}]"
            self.fail(name, f"must have shape {shape_text} with {symbol} {bound}, got "
                      f"{symbol} = {value} (shape {self.arrays[name].shape})")
        self.dims[symbol] = value
        self._bound_by[symbol] = f"from {name}"

    def array(self, name: str, shape: tuple, *, kind: str = "f", finite: bool = True,
              optional: bool = False, minimum: dict | None = None,
              maximum: dict | None = None, nan_ok: bool = False):
        """The array ``name``: present (or None when ``optional``), of dtype ``kind`` ("f"
        numbers, "i" integers, "b" 0/1 flags, "U" text), of ``shape`` (ints and dimension
        names such as "n", "N+1", "6n"; ``minimum``/``maximum`` bound a name the first time
        it is bound), and finite unless ``finite`` is false (``nan_ok``: NaN allowed, ±inf
        not)."""
        if name not in self.arrays:
            if optional:
                return None
            self.fail(name, "missing (the file is not complete)")
        a = self.arrays[name] = np.asarray(self.arrays[name])
        kinds, what = _KINDS[kind]
        self.require(a.dtype.kind in kinds, name, f"must hold {what}, got dtype {a.dtype}")
        shape_text = "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") \
            + ")"
        self.require(a.ndim == len(shape), name, f"must have shape {shape_text}, got shape "
                     f"{a.shape}")
        for spec, size in zip(shape, a.shape):
            self._dim(name, spec, size, minimum or {}, maximum or {}, shape_text)
        if kind in "fb" and a.dtype.kind == "f":
            bad = ~np.isfinite(a) if not nan_ok else np.isinf(a)
            if finite and bad.any():
                where = tuple(int(i) for i in np.argwhere(bad)[0])
                self.fail(name, f"must hold finite numbers{' or NaN' if nan_ok else ''}, got "
                          f"{short(a[where])} at index {where if len(where) != 1 else where[0]}"
                          f" ({int(bad.sum())} in all)")
        if kind == "b":
            self.require(bool(np.isin(a, (0, 1)).all()), name,
                         f"must hold 0 or 1, got {_show_array(a[~np.isin(a, (0, 1))])}")
        return a

    def scalar(self, name: str, *, gt=None, ge=None, lt=None, le=None, unit: str = "",
               kind: str = "f"):
        """A 0-dimensional number within the bounds, as a Python float (int for "i")."""
        a = self.array(name, (), kind=kind)
        x = a.item()
        x = float(x) if kind == "f" else int(x)
        ok = ((gt is None or x > gt) and (ge is None or x >= ge)
              and (lt is None or x < lt) and (le is None or x <= le))
        self.require(ok, name, f"{interval(gt, ge, lt, le, unit)}, got {show(x)}")
        return x

    def within(self, name: str, *, ge=None, le=None, lt=None, unit: str = "") -> None:
        """Every element of the (already checked) array ``name`` within the bounds."""
        a = self.arrays[name]
        bad = np.zeros(a.shape, bool)
        if ge is not None:
            bad |= a < ge
        if le is not None:
            bad |= a > le
        if lt is not None:
            bad |= a >= lt
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            self.fail(name, f"{interval(ge=ge, le=le, lt=lt, unit=unit)}, got "
                      f"{show(a[where].item())} at index {where[0] if len(where) == 1 else where}")

    def increasing(self, name: str, *, start=None, end=None, strict: bool = True,
                   unit: str = "s", tol: float = 1e-9) -> None:
        """The (already checked) 1-d array ``name`` increases (``strict``) or never
        decreases, from ``start`` and up to ``end`` (each within ``tol`` relative) when
        given."""
        x = self.arrays[name]
        span = f" from {fmt(start)}" if start is not None else ""
        span += f" to {fmt(end)} {unit}" if end is not None else ""
        rule = f"must {'increase' if strict else 'never decrease'}{span}"
        step = np.diff(x)
        bad = np.flatnonzero(step <= 0 if strict else step < 0)
        if bad.size:
            k = int(bad[0]) + 1
            self.fail(name, f"{rule}, got {show(float(x[k]))} after {show(float(x[k - 1]))} at "
                      f"index {k}")
        scale = max(1.0, abs(start or 0.0), abs(end or 0.0))
        if start is not None:
            self.require(x.size and abs(x[0] - start) <= tol * scale, name,
                         f"{rule}, got {show(float(x[0])) if x.size else 'none'} at index 0")
        if end is not None:
            self.require(x.size and abs(x[-1] - end) <= tol * scale, name,
                         f"{rule}, got {show(float(x[-1]))} at index {x.size - 1}")


def sidecar(path, what: str = "sidecar") -> dict:
    """The JSON object in ``path``: UTF-8 text holding one JSON object.

    Raises:
        FileFormatError: naming ``path`` when it is missing, not UTF-8, not JSON or not an
            object.
    """
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(str(path), "no such file")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FileFormatError(str(path), f"must be UTF-8 text (a JSON {what}), got byte "
                              f"0x{raw[e.start]:02x} at offset {e.start}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise FileFormatError(str(path), f"not valid JSON ({short(e)})") from None
    except RecursionError:
        raise FileFormatError(str(path), "not valid JSON (nested too deeply)") from None
    if not isinstance(data, dict):
        raise FileFormatError(str(path), f"must be a JSON object (a {what}), got "
                              f"{json_kind(data)}")
    return data


def json_kind(value) -> str:
    """'a list', 'a string', … for a message."""
    return {dict: "an object", list: "a list", str: "a string", bool: "true or false",
            type(None): "null", int: "a number", float: "a number"}.get(type(value),
                                                                       type(value).__name__)


class JsonFields:
    """Rules about the keys of a JSON object read from ``source``; each raises
    FileFormatError naming ``source: KEY``."""

    _TYPES = {"object": dict, "list": list, "string": str, "bool": bool}

    def __init__(self, data: dict, source, prefix: str = ""):
        self.data = data
        self.source = str(source)
        self.prefix = prefix

    def name(self, key) -> str:
        if isinstance(key, int):
            return f"{self.prefix}[{key}]"
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key, message: str):
        raise FileFormatError(f"{self.source}: {self.name(key)}", message)

    def get(self, key, kind: str, default=None):
        """data[key] (``default`` when missing or null) of JSON kind ``kind`` ("object",
        "list", "string", "bool", "number")."""
        value = self.data.get(key) if isinstance(self.data, dict) else self.data[key]
        if value is None:
            return default
        if kind == "number":
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
                  and math.isfinite(value)) or value in ("inf", "-inf")
        else:
            ok = isinstance(value, self._TYPES[kind])
        if not ok:
            self.fail(key, f"must be {'an' if kind[0] in 'o' else 'a'} {kind}, got "
                      f"{json_kind(value)} {short(json.dumps(value)[:200], 40)}")
        return value

    def need(self, key, kind: str, why: str = ""):
        """data[key] as :meth:`get`, which must be present (and not null)."""
        value = self.get(key, kind)
        if value is None:
            self.fail(key, f"must be {'an' if kind[0] in 'o' else 'a'} {kind}{why}, got "
                      f"{'null' if isinstance(self.data, dict) and key in self.data else 'none'}")
        return value

    def time(self, key, upper: float, need: bool = False, why: str = ""):
        """data[key], a time in [0, ``upper``] [s] (or missing/null unless ``need``)."""
        value = self.need(key, "number", why) if need else self.get(key, "number")
        if value is not None and not (isinstance(value, (int, float)) and 0 <= value <= upper):
            self.fail(key, f"must lie in [0, {fmt(upper)}] s, got {short(json.dumps(value), 40)}")
        return value

    def at(self, key, data) -> "JsonFields":
        return JsonFields(data, self.source, self.name(key))
