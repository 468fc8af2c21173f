"""The field-path language of campaigns: ``network.dropout_probability``,
``target.speed_changes[0].time``, ``vehicles[*].initial_gamma``,
``vehicles[uav1].initial_pose_offset[2]`` — list items by index or, for ``vehicles``, by name or
``*`` (every vehicle). :func:`expand_field` turns a path into the concrete paths of a scenario,
:func:`set_field` sets one; :func:`base_scenario_dict` applies a campaign's ``fixed``
overrides to its base scenario.
"""

from __future__ import annotations

import re

from drake_mon.util.errors import DrakeMonError, ScenarioError
from drake_mon.scenario.file_fields import short
from drake_mon.scenario import load_scenario, scenario_to_dict


def base_scenario_dict(campaign) -> dict:
    """The base scenario with the campaign's ``fixed`` overrides, as plain data.

    Args:
        campaign: the Campaign.

    Returns:
        dict: the scenario (:func:`~drake_mon.scenario.scenario_to_dict`).

    Raises:
        ScenarioError: naming ``base`` (an unreadable base) or ``fixed.FIELD``.
    """
    try:
        data = scenario_to_dict(load_scenario(campaign.base))
    except DrakeMonError as e:
        where = "" if e.where == campaign.base else f"{e.where}: "
        raise ScenarioError("base", f"{campaign.base}: {where}{e.message}") from None
    for name in ("fixed", "fixed_choices"):
        for field, value in getattr(campaign, name).items():
            for concrete in expand_field(data, field, f"{name}.{field}",
                                         text=name == "fixed_choices"):
                set_field(data, concrete, value, where=f"{name}.{field}")
    return data


_TOKEN = re.compile(r"^([A-Za-z_]\w*)((?:\[[^\]]+\])*)$")


def _tokens(field: str, where: str):
    out = []
    for part in field.split("."):
        m = _TOKEN.match(part)
        if not m:
            raise ScenarioError(where, f"{short(field)!r} is not a field path (e.g. coordination.a, "
                                "vehicles[*].initial_gamma)")
        out.append(m.group(1))
        out.extend(re.findall(r"\[([^\]]+)\]", m.group(2)))
    return out


def expand_field(data: dict, field: str, where: str, text: bool = False) -> list:
    """The concrete paths of ``field`` in the scenario ``data``.

    Args:
        data: the scenario as plain data.
        field: a field path (``[*]`` and vehicle names allowed).
        where: the name of the field for errors.

    Returns:
        list: the concrete paths (``[*]`` and names replaced by indices).

    Raises:
        ScenarioError: if the field does not exist or is not a number.
    """
    paths = [[]]
    node_sets = [[data]]
    for tok in _tokens(field, where):
        new_paths, new_nodes = [], []
        for path, (node,) in zip(paths, node_sets):
            if isinstance(node, dict):
                if tok not in node:
                    raise ScenarioError(where, f"the scenario has no field {short(field)!r} "
                                        f"({short(tok)!r} unknown)")
                new_paths.append(path + [tok])
                new_nodes.append([node[tok]])
            elif isinstance(node, list):
                if tok == "*":
                    idx = list(range(len(node)))
                elif re.fullmatch(r"-?\d+", tok):
                    idx = [int(tok)]
                else:
                    idx = [k for k, item in enumerate(node)
                           if isinstance(item, dict) and item.get("name") == tok]
                    if not idx:
                        raise ScenarioError(where, f"no item named {short(tok)!r} in {short(field)!r}")
                for k in idx:
                    if not -len(node) <= k < len(node):
                        raise ScenarioError(where, f"index {k} out of range in {short(field)!r} "
                                            f"({len(node)} items)")
                    k = k % len(node)
                    new_paths.append(path + [k])
                    new_nodes.append([node[k]])
            elif node is None:
                raise ScenarioError(where, f"the base scenario has no {path_name(path)} "
                                    f"section (it is null), so {short(field)} cannot be set; "
                                    f"add the section to the base or to fixed")
            else:
                raise ScenarioError(where, f"{short(field)}: {short(tok)} is below a number")
        paths, node_sets = new_paths, new_nodes
    for path, (node,) in zip(paths, node_sets):
        if text:  # a text field (fixed_choices), or one unset in the base (null)
            if not (isinstance(node, str) or (node is None and _declared_text(path))):
                raise ScenarioError(where, f"{short(field)!r} is not a text field")
        elif isinstance(node, (dict, list, str)) or isinstance(node, bool):
            raise ScenarioError(where, f"{short(field)!r} is not a number field")
    return [path_name(p) for p in paths]


def _declared_text(path: list) -> bool:
    """Whether the scenario field at the concrete ``path`` is declared text (``str`` or
    ``Optional[str]``: a text field the base leaves null)."""
    import dataclasses
    import typing

    from drake_mon import scenario as module

    cls = module.Scenario
    for tok in path:
        if isinstance(tok, int):
            continue  # a list item: its type is the list's
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            return False
        hint = typing.get_type_hints(cls).get(tok)
        if hint is None:
            return False
        cls = hint
        for _ in range(2):  # Optional[X], list[X], Optional[list[X]]
            args = [a for a in typing.get_args(cls) if a is not type(None)]
            if len(args) == 1:
                cls = args[0]
    return cls is str


def path_name(path: list) -> str:
    """['vehicles', 0, 'initial_gamma'] -> 'vehicles[0].initial_gamma'."""
    out = ""
    for tok in path:
        out += f"[{tok}]" if isinstance(tok, int) else (("." if out else "") + tok)
    return out


def field_tokens(concrete: str) -> list:
    """'vehicles[0].initial_gamma' -> ['vehicles', 0, 'initial_gamma'] (a concrete path)."""
    return [int(t) if re.fullmatch(r"-?\d+", t) else t for t in _tokens(concrete, concrete)]


def _walk(data, toks):
    node = data
    for tok in toks:
        node = node[tok] if isinstance(node, (dict, list)) else getattr(node, tok)
    return node


def get_field(data, tokens: list):
    """The value at ``tokens`` (:func:`field_tokens`) of plain data or a Scenario."""
    return _walk(data, tokens)


def short_setting(setting: dict, limit: int = 80) -> str:
    """A grid setting {field: value} for a message, at most ``limit`` characters."""
    text = "{" + ", ".join(f"{k}: {v:g}" if isinstance(v, float) else f"{k}: {v}"
                           for k, v in setting.items()) + "}"
    return text if len(text) <= limit else text[:limit - 1] + "…"


def set_field(data, concrete, value, where: str | None = None, exact: bool = False) -> None:
    """Sets a concrete path in the scenario ``data``; an integer field takes an integral value
    only.

    Args:
        data: the scenario, plain data or a Scenario.
        concrete: a path as returned by :func:`expand_field` (or its :func:`field_tokens`).
        value: the number (text for a text field).
        where: the name of the field for errors (default ``concrete``).
        exact: store ``value`` as it is (to undo a change).
    """
    toks = field_tokens(concrete) if isinstance(concrete, str) else concrete
    node = _walk(data, toks[:-1])
    last = toks[-1]
    by_key = isinstance(node, (dict, list))
    if not exact:
        old = node[last] if by_key else getattr(node, last)
        text = isinstance(old, str) or (old is None and isinstance(value, str))
        value = str(value) if text else float(value)
        if isinstance(old, int) and not isinstance(old, bool):
            if not value.is_integer():
                raise ScenarioError(where or path_name(toks), f"is an integer field, got "
                                    f"{value}")
            value = int(value)
    if by_key:
        node[last] = value
    else:
        setattr(node, last, value)


def field_unit(field: str) -> str:
    """The unit of a scenario field path, from its docstring in :mod:`drake_mon.scenario`
    (the first ``[...]``: ``network.rate`` -> "Hz"); "–" for a field whose docstring gives
    none (a probability, a count) or that is not a dataclass field.

    Args:
        field: a dotted path of the campaign language (list indices allowed).

    Returns:
        str: the unit, for an axis label.
    """
    import dataclasses
    import typing

    from drake_mon import scenario as module

    cls, doc = module.Scenario, ""
    for name in re.sub(r"\[[^\]]*\]", "", field).split("."):
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            return "–"
        hints = typing.get_type_hints(cls)
        if name not in hints:
            return "–"
        doc = _attribute_docs(cls).get(name, "")
        cls = hints[name]
        for arg in typing.get_args(cls) or ():  # Optional[X], list[X]
            if dataclasses.is_dataclass(arg):
                cls = arg
    m = re.search(r"\[([^\]\s][^\]]*)\]", doc)
    return m.group(1) if m else "–"


def _attribute_docs(cls) -> dict:
    """{field: the string literal that follows it} in the class body of ``cls``."""
    import ast
    import inspect
    import textwrap

    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    out = {}
    for a, b in zip(body, body[1:]):
        if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name)
                and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)
                and isinstance(b.value.value, str)):
            out[a.target.id] = b.value.value
    return out
