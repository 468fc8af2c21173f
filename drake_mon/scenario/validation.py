"""Value rules of typed inputs: finite numbers, ranges, sizes and relations between fields.

Every dataclass of a scenario or campaign states its own rules in a ``validate(self, f)``
method next to its fields, with ``f`` a :class:`Fields` bound to the object and its path::

    def validate(self, f: Fields) -> None:
        f.number("v_min", gt=0, le=MAX_SPEED, unit="m/s")
        f.require(self.v_max > self.v_min, "v_max", f"must be > limits.v_min, got {self.v_max}")

so adding a field means adding its rule in one place. :func:`validate` walks a tree of such
objects: for each field, first the rules its type annotation implies (a ``float`` is a finite
number, an ``int`` an integer within int64, a ``str`` a string, lists and nested dataclasses
recursively — these hold for every field, including ones without a rule), then the object's
own ``validate``. The first violation raises :class:`~drake_mon.util.errors.ScenarioError` whose
``where`` is the full field path (``vehicles[2].initial_pose_offset[0]``) and whose message
ends with ``got VALUE``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import typing

from drake_mon.util.errors import ScenarioError
from drake_mon.scenario.typed_yaml import join_path, optional_inner, schema_fields, show, visit_items

INT64 = 2 ** 63


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def fmt(x) -> str:
    """A bound for a message: 10⁶ rather than 1000000.0, 2⁶³ - 1 rather than its digits."""
    sign = "-" if x < 0 else ""
    if isinstance(x, int) and not isinstance(x, bool):
        if abs(x) in (2 ** 63, 2 ** 63 - 1):
            return sign + ("2⁶³" if abs(x) == 2 ** 63 else "2⁶³ - 1")
        if abs(x) >= 10 ** 4 and str(abs(x)).rstrip("0") == "1":
            return sign + "10" + str(len(str(abs(x))) - 1).translate(_SUPERSCRIPT)
        return str(x)
    x = float(x)
    if x != 0 and math.isfinite(x):
        e = math.log10(abs(x))
        if abs(e) >= 4 and e == round(e):
            return sign + "10" + str(int(round(e))).translate(_SUPERSCRIPT)
    return f"{x:g}"


def interval(gt=None, ge=None, lt=None, le=None, unit: str = "") -> str:
    """'must be > 0 m', 'must lie in (0, 1)', 'must lie in [3, 20]', …"""
    u = f" {unit}" if unit else ""
    lo = (">", "(", gt) if gt is not None else ("≥", "[", ge) if ge is not None else None
    hi = ("<", ")", lt) if lt is not None else ("≤", "]", le) if le is not None else None
    if lo and hi:
        return f"must lie in {lo[1]}{fmt(lo[2])}, {fmt(hi[2])}{hi[1]}{u}"
    if lo or hi:
        sign, _, bound = lo or hi
        return f"must be {sign} {fmt(bound)}{u}"
    return "must be a number"


class Fields:
    """Rules about the fields of one object at ``path``; each check raises ScenarioError
    naming the field's full path."""

    def __init__(self, obj, path: str = "", _parent=None, _field=None, _index=None):
        self.obj = obj
        self._path = path
        self._parent, self._field, self._index = _parent, _field, _index

    @property
    def path(self) -> str:
        """The object's full field path (built only when a message needs it)."""
        if self._parent is not None:
            self._path = self._parent.name(self._field, self._index)
            self._parent = None
        return self._path

    def name(self, field: str | None = None, index: int | None = None) -> str:
        out = self.path if field is None else join_path(self.path, field)
        return out if index is None else join_path(out, index)

    def fail(self, field, message, index: int | None = None):
        """Raises ScenarioError naming the field; ``message`` is a string or a function
        returning it (built only when the rule fails)."""
        raise ScenarioError(self.name(field, index) or "the document",
                            message() if callable(message) else message)

    def require(self, ok: bool, field, message, index: int | None = None) -> None:
        if not ok:
            self.fail(field, message, index)

    def at(self, field: str, index: int | None = None) -> "Fields":
        """The rules of the nested object ``field`` (or of its item ``index``)."""
        obj = getattr(self.obj, field)
        return Fields(obj if index is None else obj[index], _parent=self, _field=field,
                      _index=index)

    def value(self, field: str):
        return getattr(self.obj, field)

    def number(self, field: str, *, gt=None, ge=None, lt=None, le=None, unit: str = "",
               index: int | None = None):
        """A number (the item ``index`` of a list field) within the bounds; None, the
        value of an unset Optional field, passes."""
        x = self.value(field)
        if index is not None:
            x = x[index]
        if x is None:
            return None
        ok = ((gt is None or x > gt) and (ge is None or x >= ge)
              and (lt is None or x < lt) and (le is None or x <= le))
        if not ok:  # the message only when it is needed (a campaign checks 10⁵ settings)
            self.fail(field, f"{interval(gt, ge, lt, le, unit)}, got {show(x)}", index)
        return x

    def integer(self, field: str, *, ge=None, le=None):
        return self.number(field, ge=ge, le=le)

    def one_of(self, field: str, choices) -> None:
        x = self.value(field)
        if x not in choices:
            self.fail(field, f"must be one of {', '.join(repr(c) for c in choices)}, got "
                      f"{show(x)}")

    def vector(self, field: str, size: int, *, bound: float, unit: str = "",
               names: str = "") -> None:
        """A list of ``size`` numbers of magnitude ≤ ``bound`` (None passes)."""
        x = self.value(field)
        if x is None:
            return
        if len(x) != size:
            self.fail(field, f"must be {names or f'{size} numbers'}, got {show(x)}")
        for i in range(size):
            self.number(field, ge=-bound, le=bound, unit=unit, index=i)

    def text(self, field: str, *, empty: bool = True) -> None:
        """A string on one line of printable characters."""
        x = self.value(field)
        self.require(empty or bool(x), field, "must not be empty")
        if not x.isprintable():
            self.fail(field, f"must be one line of printable text, got {show(x)}")


def _generic(value, schema, path: str) -> None:
    """The rules implied by a field's type annotation."""
    inner = optional_inner(schema)
    if inner is not None:
        if value is None:
            return
        schema = inner
    where = path or "the document"
    if schema is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(where, f"must be a number, got {show(value)}")
        if not math.isfinite(value):
            raise ScenarioError(where, f"must be a finite number, got {show(value)}")
        return
    if schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(where, f"must be an integer, got {show(value)}")
        if not -INT64 <= value < INT64:
            raise ScenarioError(where, f"must fit in 64 bits, got {show(value)}")
        return
    if schema is str or schema is bool:
        if type(value) is not schema:
            kind = "a string" if schema is str else "true or false"
            raise ScenarioError(where, f"must be {kind}, got {show(value)}")
        return
    if visit_items(value, schema, path, _generic):
        return
    if schema_fields(schema) is not None:
        if not isinstance(value, schema):
            raise ScenarioError(where, f"must be a {schema.__name__}, got {show(value)}")
        validate(value, path)


def validate(obj, path: str = "") -> None:
    """Checks ``obj`` (a dataclass, or a pybind11 class with ``__fields__``) and everything
    below it: each field's annotation rules (children's rules included), then ``obj``'s own
    ``validate(Fields)`` if it has one."""
    for name, schema in schema_fields(type(obj)).items():
        _generic(getattr(obj, name), schema, join_path(path, name))
    own = getattr(obj, "validate", None)
    if callable(own):
        own(Fields(obj, path))


def _dataclass_types(obj, out=None) -> set:
    """The dataclass types of the objects of a tree."""
    out = set() if out is None else out
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out.add(type(obj))
        for f in dataclasses.fields(obj):
            _dataclass_types(getattr(obj, f.name), out)
    elif isinstance(obj, (list, tuple)):
        for item in obj:
            _dataclass_types(item, out)
    elif isinstance(obj, dict):
        for item in obj.values():
            _dataclass_types(item, out)
    return out


@contextlib.contextmanager
def _recording_reads(types, reads: set):
    """Records (id(object), attribute) of every attribute read on instances of ``types``."""
    saved = {t: t.__dict__.get("__getattribute__") for t in types}

    def getattribute(self, name, _get=object.__getattribute__):
        reads.add((id(self), name))
        return _get(self, name)

    for t in types:
        t.__getattribute__ = getattribute
    try:
        yield
    finally:
        for t, old in saved.items():
            if old is None:
                del t.__getattribute__
            else:
                t.__getattribute__ = old


class ChangeValidator:
    """Checks a valid tree ``obj`` after some of its fields change, by the rules that can
    see the change — the same verdict as :func:`validate` of the whole tree, at a fraction
    of the cost (a campaign checks its 10⁵ grid settings this way).

    :meth:`check` takes the changed fields (each a list of attribute names and list indices
    from the top, e.g. ``["vehicles", 0, "initial_gamma"]``) and a function that sets them,
    and runs (1) each field's annotation rules, then (2) the own ``validate`` of every object
    on the way to a field, innermost first — an object's rules read only the fields below
    it, so no other object's verdict can change — skipping an object whose rules did not
    read any of the changed fields when they ran on the valid tree (its run would repeat
    that run read for read, hence pass). The reads are recorded once per set of changed
    fields, by attribute access on the tree's dataclasses; an object whose rules reach a
    changed field through a non-dataclass (Drake's SimulatorConfig) is never skipped.
    """

    def __init__(self, obj):
        self.obj = obj
        self._readers = {}  # frozenset of changed keys -> [(path, object, needed)]

    def _path_objects(self, tokens):
        """(owners [(path, object)] on the way, the changed key (None through a
        non-dataclass), and the leaf: its holder, token, schema and path)."""
        node, schema, path = self.obj, type(self.obj), ""
        owners = [(path, node)]
        key = None
        for depth, tok in enumerate(tokens):
            holder = node
            inner = optional_inner(schema)
            schema = inner if inner is not None else schema
            fields = schema_fields(schema)
            if fields is not None:
                key = (id(node), tok) if dataclasses.is_dataclass(node) else None
                schema = fields[tok]
                node = getattr(node, tok)
            else:  # list[T] or dict[str, T]
                schema = typing.get_args(schema)[-1]
                node = node[tok]
            path = join_path(path, tok)
            if depth < len(tokens) - 1 and node is not None and \
                    schema_fields(optional_inner(schema) or schema) is not None:
                owners.append((path, node))
        return owners, key, (holder, tok, schema, path)

    def check(self, changes, apply) -> None:
        """Sets the fields ``changes`` by calling ``apply()`` (the caller undoes it
        afterwards) and checks the tree."""
        signature = tuple(tuple(t) for t in changes)
        known = self._readers.get(signature)
        if known is None:  # recorded on the valid tree, before the change
            plan, keys, leaves = [], [], []
            for tokens in changes:
                owners, key, leaf = self._path_objects(tokens)
                plan.extend(owners)
                keys.append(key)
                leaves.append(leaf)
            known = self._readers[signature] = (leaves, self._who_reads(plan, keys))
        leaves, readers = known
        apply()
        for holder, tok, schema, path in leaves:
            value = holder[tok] if isinstance(holder, (list, dict)) else getattr(holder, tok)
            _generic(value, schema, path)
        for path, owner in readers:
            owner.validate(Fields(owner, path))

    def _who_reads(self, plan, keys):
        """The owners (innermost first, each once) whose rules read one of ``keys`` (or
        must run regardless: a key None) as they run on the tree now."""
        seen, order = set(), []
        for path, owner in sorted(plan, key=lambda po: -len(po[0])):
            if path not in seen and callable(getattr(owner, "validate", None)):
                seen.add(path)
                order.append((path, owner))
        if None in keys:
            return order
        types = _dataclass_types(self.obj)
        out = []
        for path, owner in order:
            reads = set()
            with _recording_reads(types, reads):
                owner.validate(Fields(owner, path))
            if reads.intersection(keys):
                out.append((path, owner))
        return out


