"""The notebooks run from top to bottom without error (their key cells assert the claims they
print), they are kept with their outputs stripped, and the README's commands are the Makefile's.

Each notebook runs in a fresh kernel of this interpreter, in notebooks/, with the Agg backend and
DRAKE_MON_NOTEBOOK_TEST=1 (``nbhelpers.QUICK``: shorter animations, a stored plan when one was
made for the very same scenario).
"""

import os
import re
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
NAMES = ["01_paper_reproduction", "02_verification", "03_your_own_mission"]
NEEDS = {"02_verification": ["drake_mon.analysis.graphs", "drake_mon.analysis.theorem1",
                             "drake_mon.analysis.certificates",
                             "drake_mon.analysis.error_dynamics", "drake_mon.analysis.verify"]}
"""Modules a notebook uses that are still being built; the notebook is skipped, saying so,
until they are all there."""


def _kernel_env():
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env["DRAKE_MON_NOTEBOOK_TEST"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(NOTEBOOKS), str(ROOT)]
                                        + env.get("PYTHONPATH", "").split(os.pathsep))
    return env


def test_the_three_notebooks_are_there():
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_notebook_is_stored_without_outputs(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, \
                f"{name}: strip the outputs before committing"


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs(name):
    import importlib.util

    from nbclient import NotebookClient

    missing = [m for m in NEEDS.get(name, []) if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"{name} needs {', '.join(missing)}, not in this checkout yet")

    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    client = NotebookClient(nb, kernel_name="python3", timeout=None, allow_errors=False,
                            resources={"metadata": {"path": str(NOTEBOOKS)}})
    # A kernel of this very interpreter, whatever kernels are installed elsewhere.
    client.kernel_manager_class = _this_python_kernel_manager()
    old = dict(os.environ)
    os.environ.update(_kernel_env())
    try:
        client.execute()
    finally:
        os.environ.clear()
        os.environ.update(old)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert errors == []


def _this_python_kernel_manager():
    from jupyter_client.manager import KernelManager

    class ThisPythonKernelManager(KernelManager):
        def format_kernel_cmd(self, extra_arguments=None):
            return [sys.executable, "-m", "ipykernel_launcher", "-f", self.connection_file]

    return ThisPythonKernelManager


def _recipe(makefile: str, target: str) -> list[str]:
    lines = makefile.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{target}:"))
    body = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        body.append(line.strip().lstrip("@"))
    return body


def test_readme_commands_are_the_makefiles():
    """`make demo` runs `drake-mon run diagrams/paper_3uav.yaml -o out/paper_3uav` and
    `make test` runs pytest: the README's two commands must be these."""
    makefile = (ROOT / "Makefile").read_text()
    out = re.search(r"^OUT \?= (\S+)", makefile, re.M).group(1)
    demo = [c.replace("$(BIN)/", "").replace("$(OUT)", out) for c in _recipe(makefile, "demo")]
    test = _recipe(makefile, "test")
    assert any(c.startswith("drake-mon run diagrams/paper_3uav.yaml -o") for c in demo), demo
    assert any("pytest" in c for c in test), test
    readme = ROOT / "README.md"
    if not readme.is_file() or "make demo" not in readme.read_text():
        pytest.skip("README.md has no 'make demo' section yet")
    text = readme.read_text()
    for command in demo:
        if command.startswith("drake-mon "):
            assert command in text, f"README does not show the demo's command {command!r}"
    assert "make test" in text
