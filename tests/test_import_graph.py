"""The package's import graph: no circle, and every import points down the stages.

Every module of ``drake_mon`` is parsed (``ast``, imports inside functions included, as
import-linter would; an import under ``if TYPE_CHECKING:`` is an annotation's, never run, and
left out) and each import becomes an edge: ``import a.b`` and ``from a import b`` go to ``a.b``
when that is a module of the package, else to ``a``. A circle among these edges means two
modules can only be read (and tested) together; none is allowed. The stages (:data:`STAGES`)
are the flow scenario → plan → replan → diagram → log → judgement → figures → commands: a
module imports only from its own stage or those below it.
"""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "drake_mon"

STAGES = (
    ("ground", ("drake_mon", "drake_mon.util", "drake_mon.bernstein", "drake_mon.path")),
    ("scenario", ("drake_mon.scenario",)),
    ("planning", ("drake_mon.planning",)),
    ("replanning", ("drake_mon.replanning",)),
    ("systems", ("drake_mon.systems",)),
    ("mission", ("drake_mon.mission",)),
    ("analysis", ("drake_mon.analysis",)),
    ("metrics", ("drake_mon.metrics",)),
    ("viz | campaign", ("drake_mon.viz", "drake_mon.campaign")),
    ("reports", ("drake_mon.reports",)),
    ("commands", ("drake_mon.commands",)),
    ("cli", ("drake_mon.cli",)),
)
"""The stages from the ground up, each with the packages (and their modules) it holds."""


def _modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name → file, for every ``.py`` under the package."""
    found = {}
    for file in sorted(package.rglob("*.py")):
        parts = list(file.relative_to(package.parent).with_suffix("").parts)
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


def _type_checking_only(tree: ast.AST) -> set[int]:
    """The ids of the import nodes under ``if TYPE_CHECKING:`` (never run)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(sub) for stmt in node.body for sub in ast.walk(stmt)}
    return skip


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Module → the package modules it imports (anywhere in its body that can run)."""
    modules = _modules(package)
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, file in modules.items():
        is_package = file.name == "__init__.py"
        tree = ast.parse(file.read_text(), str(file))
        skip = _type_checking_only(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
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


def stage_of(module: str) -> int:
    """The index in :data:`STAGES` of the stage that holds ``module`` (its deepest match)."""
    best, length = None, -1
    for index, (_, packages) in enumerate(STAGES):
        for package in packages:
            if (module == package or module.startswith(package + ".")) and len(package) > length:
                best, length = index, len(package)
    if best is None:
        raise AssertionError(f"{module} is in no stage of STAGES: give it one")
    return best


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import from a stage to a higher one, as ``a (stage) → b (stage)``."""
    found = []
    for source in sorted(graph):
        for target in sorted(graph[source]):
            s, t = stage_of(source), stage_of(target)
            if t > s:
                found.append(f"{source} ({STAGES[s][0]}) → {target} ({STAGES[t][0]})")
    return found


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


PENDING: set = set()
"""Upward imports not yet moved to their stage. The set only shrinks: a new upward import
fails, and so does one of these once it is gone (remove it here)."""


def test_every_import_points_down_the_stages():
    assert set(upward_imports(import_graph())) == PENDING


def test_the_stage_rule_catches_a_planted_upward_import(tmp_path):
    package = tmp_path / "drake_mon"
    for folder in ("scenario", "planning", "metrics"):
        (package / folder).mkdir(parents=True)
        (package / folder / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "planning" / "plan.py").write_text("from drake_mon.scenario import x\n")
    (package / "scenario" / "fields.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from drake_mon.planning.plan import Plan\n\n"
        "def judged():\n    from drake_mon.metrics import verdict\n")
    assert upward_imports(import_graph(package)) == [
        "drake_mon.scenario.fields (scenario) → drake_mon.metrics (metrics)"]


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
    assert mission.simulate is importlib.import_module("drake_mon.mission.run").simulate
    assert "build_mission_diagram" in dir(mission)
