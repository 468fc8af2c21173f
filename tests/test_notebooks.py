"""The notebooks run from top to bottom without error (their key cells assert the claims they
print), they are kept with their outputs stripped, running them leaves the checkout as it was,
and the README's commands are the Makefile's.

Each notebook runs in a fresh kernel of this interpreter, in notebooks/, with the Agg backend,
twice: in quick mode (DRAKE_MON_NOTEBOOK_TEST=1, ``nbhelpers.QUICK``: shorter animations, a
coarser gain map, a stored plan when one was made for the very same scenario) and in full mode,
as a user runs it (planning afresh into the untracked notebooks/out/). The last test checks
that ``git status`` is what it was before the notebooks ran.
"""

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
NAMES = ["01_paper_reproduction", "02_verification", "03_your_own_mission",
         "04_long_watch", "05_delay"]
NEEDS = {"02_verification": ["drake_mon.analysis.graphs", "drake_mon.analysis.theorem1",
                             "drake_mon.analysis.certificates",
                             "drake_mon.analysis.error_dynamics", "drake_mon.reports.verify"]}
"""Modules a notebook uses that are still being built; the notebook is skipped, saying so,
until they are all there."""


def _kernel_env(mode):
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env.pop("DRAKE_MON_STORE_PLANS", None)
    if mode == "quick":
        env["DRAKE_MON_NOTEBOOK_TEST"] = "1"
    else:
        env.pop("DRAKE_MON_NOTEBOOK_TEST", None)
    env["PYTHONPATH"] = os.pathsep.join([str(NOTEBOOKS), str(ROOT)]
                                        + env.get("PYTHONPATH", "").split(os.pathsep))
    return env


def _git_state():
    """``git status --porcelain`` and the content hash of every file it lists (None outside
    a git checkout)."""
    try:
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"],
                                cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    paths = [line[3:].split(" -> ")[-1] for line in status.splitlines()]
    hashes = {}
    for path in paths:
        full = ROOT / path
        hashes[path] = hashlib.sha256(full.read_bytes()).hexdigest() if full.is_file() else None
    return status, hashes


GIT_BEFORE = _git_state()
"""The checkout's state when this module was collected, before any notebook ran."""


def test_the_notebooks_are_there():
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
@pytest.mark.parametrize("mode", ["quick", "full"])
@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs(name, mode):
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
    env = _kernel_env(mode)
    os.environ.clear()
    os.environ.update(env)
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


def test_running_the_notebooks_left_the_checkout_as_it_was():
    """Runs after the notebook tests (pytest keeps the order of a module): no tracked file was
    rewritten, no untracked file appeared outside what git ignores (notebooks/out/)."""
    if GIT_BEFORE is None:
        pytest.skip("not a git checkout: git status is unavailable")
    after = _git_state()
    assert after == GIT_BEFORE, ("the test run (notebooks included) changed the checkout; "
                                 "git status now:\n" + after[0])
