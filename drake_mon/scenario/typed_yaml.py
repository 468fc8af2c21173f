"""Typed YAML input: a file read into a dataclass tree, every problem located by its field path.

``load_typed(schema, path=...)`` (or ``text=...``) checks, in this order, and raises a
:class:`~drake_mon.util.errors.DrakeMonError` on the first problem, before anything is computed:

1. the file: it exists, is a regular file of at most :data:`MAX_FILE_BYTES`, and is UTF-8
   text (a UTF-16 or Latin-1 file, random bytes and NUL bytes are named as such, with the
   line of the first bad byte); a UTF-8 byte-order mark is allowed;
2. the YAML: one document of PyYAML's safe schema (the schema ``yaml_load_typed`` itself
   uses), no duplicate keys (YAML 1.2 forbids them; PyYAML keeps the last silently), no
   nesting deeper than the parser's recursion allows, at most :data:`MAX_VALUES` values once
   aliases are expanded;
3. the structure against ``schema``: mappings where a dataclass (or a pybind11 class with
   ``__fields__``, such as Drake's ``SimulatorConfig``) is declared, lists where a list is,
   scalars convertible to the declared type exactly as ``yaml_load_typed`` converts them
   (``1e-3`` and ``"7"`` are numbers, ``"true"`` a bool), and no unknown keys — each error
   names the full path, list indices included: ``target.path.segments[2].twist``.

Only then is the document handed to ``pydrake.common.yaml.yaml_load_typed``, which builds the
objects (so the semantics, defaults and merge rules stay Drake's). Value rules (finite
numbers, ranges, relations between fields) are :mod:`drake_mon.scenario.validation`'s.

As in ``yaml_load_data``, root-level keys that begin with ``_`` are private (anchors and
templates) and ignored.
"""

from __future__ import annotations

import codecs
import dataclasses
import math
import reprlib
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_mon.util.errors import FileFormatError, ScenarioError, one_line

MAX_FILE_BYTES = 4 * 2 ** 20
"""Largest input file [bytes]: a 1000-vehicle scenario is about 200 kB; PyYAML reads about
1 MB/s, so the bound also bounds the time spent reading."""

MAX_VALUES = 10 ** 6
"""Most values (scalars, list items, mapping entries) a document may hold with its aliases
expanded (a "billion laughs" document would otherwise be walked forever)."""


# ----------------------------------------------------------------------------------------
# 1. the file
# ----------------------------------------------------------------------------------------
def read_text(path, what: str = "scenario") -> str:
    """The text of a YAML input file; raises FileFormatError naming the file."""
    path = Path(path)
    where = str(path)
    try:
        if not path.exists():
            raise FileFormatError(where, f"no such {what} file")
        if path.is_dir():
            raise FileFormatError(where, f"is a directory, not a {what} file")
        if not path.is_file():
            raise FileFormatError(where, f"is not a regular file (a {what} file is)")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise FileFormatError(where, f"is {size / 2 ** 20:.0f} MiB; a {what} file is at "
                                  f"most {MAX_FILE_BYTES // 2 ** 20} MiB")
        data = path.read_bytes()
    except OSError as e:
        raise FileFormatError(where, f"cannot be read ({e.strerror or one_line(e)})") from None
    return decode(data, where)


def decode(data: bytes, where: str) -> str:
    """UTF-8 ``data`` as text; raises FileFormatError saying what the bytes are instead."""
    for bom, name in ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
                      (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16")):
        if data.startswith(bom):
            raise FileFormatError(where, f"is {name} text; save it as UTF-8")
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise FileFormatError(where, f"is not UTF-8 text: byte 0x{data[e.start]:02x} at line "
                              f"{line}, column {column} (save it as UTF-8)") from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise FileFormatError(where, f"is not YAML text: a NUL byte at line {line} (UTF-16 "
                              "without a byte-order mark? save it as UTF-8)")
    return text


# ----------------------------------------------------------------------------------------
# 2. the YAML
# ----------------------------------------------------------------------------------------
_Loader = yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader
"""PyYAML's safe schema, as ``yaml_load_typed`` reads it (without its variant tags: no
schema of drake_mon has a variant), parsed by libyaml when PyYAML has it (10× faster; it also
bounds the nesting depth)."""


def join_path(path: str, key) -> str:
    """'vehicles' + 0 -> 'vehicles[0]'; 'target' + 'path' -> 'target.path'."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def _place(node) -> str:
    return f"line {node.start_mark.line + 1}, column {node.start_mark.column + 1}"


def _check_duplicates(node, path: str, seen: set) -> None:
    """Raises ScenarioError at the first mapping key that appears twice."""
    if id(node) in seen:  # an alias: the anchored node was checked where it was defined
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                _check_duplicates(value_node, path, seen)
                continue
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            if key is not None and key in first:
                raise ScenarioError(join_path(path, key), f"appears twice in one mapping (at "
                                    f"{first[key]} and {_place(key_node)}); keep one")
            if key is not None:
                first[key] = _place(key_node)
            _check_duplicates(value_node, join_path(path, key), seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_duplicates(item, join_path(path, i), seen)


def _yaml_problem(e) -> str:
    """A YAML error in one line, naming the line at fault first. A bracket, brace or quote
    left open is found only where the parser expected it closed (often the next line): the
    line that opened it (the error's context mark) is named then, and the line it was found
    at after."""
    problem_mark = getattr(e, "problem_mark", None)
    context_mark = getattr(e, "context_mark", None)
    problem = one_line(getattr(e, "problem", None) or e)
    context = getattr(e, "context", None)

    def at(mark):
        return f"line {mark.line + 1}, column {mark.column + 1}"

    opens = context and ("flow" in context or "quoted" in context)  # [ { " ' left open
    if opens and context_mark and problem_mark and context_mark.line != problem_mark.line:
        opened = one_line(context).removeprefix("while parsing ").removeprefix("while scanning ")
        return (f"line {context_mark.line + 1}: {opened} that starts there (column "
                f"{context_mark.column + 1}) is not closed: {problem} (at {at(problem_mark)})")
    mark = problem_mark or context_mark
    what = f"{one_line(context)}: {problem}" if context and mark else problem
    return f"{what} ({at(mark)})" if mark else what


def parse(text: str, where: str):
    """The YAML document ``text`` as plain data (dicts, lists, scalars)."""
    try:
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            _check_duplicates(node, "", set())
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except yaml.YAMLError as e:
        raise FileFormatError(where, f"is not valid YAML: {_yaml_problem(e)}") from None
    except RecursionError:
        raise FileFormatError(where, "nests lists or mappings too deeply to be read") from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise FileFormatError(where, f"holds a value that cannot be read: "
                              f"{one_line(e).split(';')[0]}") from None


# ----------------------------------------------------------------------------------------
# 3. the structure against the schema
# ----------------------------------------------------------------------------------------
def schema_fields(schema) -> dict | None:
    """name -> type of a dataclass or a pybind11 class with ``__fields__`` (as
    ``yaml_load_typed`` enumerates them); None for any other type."""
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None and isinstance(schema, type):
        return {f.name: f.type for f in fields}
    return None


def optional_inner(schema):
    """T for Optional[T], else None."""
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        args = typing.get_args(schema)
        if len(args) == 2 and args[1] is type(None):
            return args[0]
    return None


def show(value, limit: int = 60) -> str:
    """VALUE of ``got VALUE``: short, on one line."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        if value.bit_length() > 100:  # str() of a 10⁵-digit integer raises
            return f"an integer of {int(value.bit_length() * math.log10(2)) + 1} digits"
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, dict):
        kind = "a mapping "
    elif isinstance(value, list):
        kind = "a list "
    else:
        kind = ""
    text = _REPR.repr(value)  # bounded: a value may be a list of 10⁹ aliased items
    return kind + (text if len(text) <= limit else text[:limit - 1] + "…")


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring = 2, 4, 4, 60


_EXPECTED = {float: "a number", int: "an integer", str: "a string (quote it)",
             bool: "true or false"}


def describe(schema) -> str:
    """What a value of ``schema`` is, for messages."""
    inner = optional_inner(schema)
    if inner is not None:
        return describe(inner) + " or null"
    if schema in _EXPECTED:
        return _EXPECTED[schema]
    origin = typing.get_origin(schema)
    if origin is list:
        return "a list"
    if origin is dict:
        return "a mapping"
    return f"a mapping of {schema.__name__} fields"


def _primitive_ok(value, schema) -> bool:
    """Whether ``yaml_load_typed`` converts the scalar ``value`` to ``schema`` (its rules:
    exact type, int -> float, integral float -> int, str parsed by float()/int(), the
    strings "true"/"false" -> bool) without raising."""
    if type(value) is schema:
        return True
    if schema is int and type(value) is float:
        return value.is_integer()
    if schema is bool and type(value) is str:
        return value in ("true", "false")
    if (schema is float and type(value) is int) or (schema in (float, int)
                                                    and type(value) is str):
        try:
            schema(value)  # an int too large for a float raises OverflowError
            return True
        except (OverflowError, ValueError):
            return False
    return False


def visit_items(value, schema, path: str, visit) -> bool:
    """For a ``list[T]`` or ``dict[str, T]`` schema: checks that ``value`` is a list (a
    mapping with string keys), calls ``visit(item, T, item_path)`` for each item and returns
    True; returns False for any other schema."""
    origin = typing.get_origin(schema)
    if origin not in (list, dict):
        return False
    kind = list if origin is list else dict
    if not isinstance(value, kind):
        raise ScenarioError(path or "the document", f"must be a "
                            f"{'list' if kind is list else 'mapping'}, got {show(value)}")
    item_schema = typing.get_args(schema)[-1]
    for key, item in (enumerate(value) if kind is list else value.items()):
        if kind is dict and not isinstance(key, str):
            raise ScenarioError(join_path(path, str(key)), f"a key must be a string, got "
                                f"{show(key)}")
        visit(item, item_schema, join_path(path, key))
    return True


class _Budget:
    def __init__(self, where: str):
        self.left = MAX_VALUES
        self.where = where

    def spend(self):
        self.left -= 1
        if self.left < 0:
            raise FileFormatError(self.where, f"holds more than {MAX_VALUES:,} values once its "
                                  "aliases are expanded")


def check_structure(value, schema, path: str = "", budget: _Budget | None = None) -> None:
    """Raises ScenarioError (with the full field path) where ``value`` (plain YAML data)
    does not fit ``schema`` as ``yaml_load_typed`` reads it."""
    budget = budget or _Budget(path or "document")
    budget.spend()
    where = path or "the document"
    inner = optional_inner(schema)
    if inner is not None:
        if value is None:
            return
        schema = inner
    if schema in _EXPECTED:
        if isinstance(value, (list, dict)) or value is None or not _primitive_ok(value, schema):
            kind = "a finite number" if schema is float and type(value) is int else \
                describe(schema)
            raise ScenarioError(where, f"must be {kind}, got {show(value)}")
        return
    if visit_items(value, schema, path,
                   lambda item, item_schema, item_path:
                   check_structure(item, item_schema, item_path, budget)):
        return
    fields = schema_fields(schema)
    if fields is None:  # pragma: no cover - a schema type this module does not know
        raise TypeError(f"unsupported schema type {schema!r} at {where}")
    if not isinstance(value, dict):
        raise ScenarioError(where, f"must be {describe(schema)} ({', '.join(fields)}), got "
                            f"{show(value)}")
    for key, item in value.items():
        if not isinstance(key, str) or key not in fields:
            raise ScenarioError(join_path(path, str(key)), f"unknown field (a {schema.__name__} "
                                f"has {', '.join(fields)})")
        check_structure(item, fields[key], join_path(path, key), budget)


# ----------------------------------------------------------------------------------------
# All three, then yaml_load_typed
# ----------------------------------------------------------------------------------------
def load_typed(schema, *, path=None, text: str | None = None, where: str = "<string>",
               what: str = "scenario"):
    """An instance of the dataclass ``schema`` read from the file ``path`` (or the YAML
    ``text``) with ``yaml_load_typed``, after the checks of the module docstring."""
    if path is not None:
        where = str(path)
        text = read_text(path, what)
    data = parse(text, where)
    if data is None:
        raise FileFormatError(where, f"is empty; a {what} file is a mapping of its fields")
    if not isinstance(data, dict):
        raise FileFormatError(where, f"must be a mapping of {what} fields, got {show(data)}")
    data = {k: v for k, v in data.items() if not (isinstance(k, str) and k.startswith("_"))}
    check_structure(data, schema, "", _Budget(where))
    try:
        return yaml_load_typed(schema=schema, data=text)
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError,
            yaml.YAMLError) as e:  # pragma: no cover - check_structure foresees these
        raise FileFormatError(where, f"cannot be read as a {what}: {one_line(e)}") from None
