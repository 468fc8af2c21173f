"""The package's import graph has no circle (issue 27).

Every module of ``drake_mon`` is parsed (``ast``, imports inside functions included, as
import-linter would) and each import becomes an edge: ``import a.b`` and ``from a import b`` go
to ``a.b`` when that is a module of the package, else to ``a``. A circle among these edges
means two modules can only be read (and tested) together; none is allowed.
"""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "drake_mon"


def _modules() -> dict[str, Path]:
    """Dotted module name → file, for every ``.py`` under the package."""
    found = {}
    for file in sorted(PACKAGE.rglob("*.py")):
        parts = list(file.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = file
    return found


def _resolve(module: str, level: int, current: str, is_package: bool) -> str:
    """The absolute name of a (possibly relative) ``from`` import's module."""
    if not level:
        return module
    base = current.split(".")
    base = base if is_package else base[:-1]
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def import_graph() -> dict[str, set[str]]:
    """Module → the package modules it imports (anywhere in its body)."""
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, file in modules.items():
        is_package = file.name == "__init__.py"
        for node in ast.walk(ast.parse(file.read_text(), str(file))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(node.module or "", node.level, name, is_package)
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                           for alias in node.names]
            for target in targets:
                while target and target not in modules:  # import a.b.c of a non-module c
                    target = target.rpartition(".")[0]
                if target and target != name:
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One circle of the graph as a path ``[a, b, …, a]``, or None (depth-first search)."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_the_walk_sees_the_package_and_its_imports():
    graph = import_graph()
    assert "drake_mon.cli" in graph and len(graph) > 40
    assert "drake_mon.planning" in graph  # packages are nodes too
    # an edge the package certainly has: the command line reaches the commands
    assert any(target.startswith("drake_mon.commands") for target in graph["drake_mon.cli"])


def test_find_cycle_finds_a_planted_circle_and_none_in_a_tree():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_no_import_circle_among_the_package_modules():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " → ".join(cycle)


def test_the_readme_import_examples_run():
    """Every ``from drake_mon… import …`` line of the README's Python examples imports (the
    public imports stay where a user looks after the move to stage folders)."""
    import importlib
    import re

    readme = (PACKAGE.parent / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    lines = [line.strip() for block in blocks for line in block.splitlines()
             if re.match(r"\s*(from drake_mon[\w.]* import|import drake_mon)", line)]
    assert any("evaluate_mission" in line for line in lines), lines
    for line in lines:
        exec(line, {})  # noqa: S102 — the README's own import line
    mission = importlib.import_module("drake_mon.mission")
    assert mission.simulate is importlib.import_module("drake_mon.mission.diagram").simulate
    assert "build_mission_diagram" in dir(mission)
