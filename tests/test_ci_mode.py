"""CI mode (tests/conftest.py): under ``.ci/run`` (``DRAKE_MON_CI=1``) every skip fails the run,
saying what was skipped; outside CI the skips stay, with their reasons. Checked on a small
suite run in a subprocess with this very conftest, and on ``tests/install_chromium.sh``, which
on CI fails where it would otherwise leave the browser test to skip."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SMALL_SUITE = '''
import shutil
import pytest

def test_passes():
    assert 1 + 1 == 2

def test_skips_in_the_body():
    pytest.skip("the tool 'frobnicate' is missing")

@pytest.mark.skipif(shutil.which("surely-not-a-tool-xyz") is None,
                    reason="'surely-not-a-tool-xyz' is not installed")
def test_skipif_without_a_tool():
    pass

@pytest.fixture
def needs_a_package():
    return pytest.importorskip("surely_not_a_package_xyz")

def test_skips_in_a_fixture(needs_a_package):
    pass

@pytest.mark.xfail(reason="a known limitation", strict=True)
def test_expected_failure():
    assert False
'''

MODULE_SKIP = '''
import pytest
missing = pytest.importorskip("surely_not_a_package_abc")

def test_never_collected():
    pass
'''


@pytest.fixture(scope="module")
def small_suite(tmp_path_factory):
    root = tmp_path_factory.mktemp("ci_mode")
    (root / "tests").mkdir()
    shutil.copy(ROOT / "tests" / "conftest.py", root / "tests" / "conftest.py")
    (root / "tests" / "test_small.py").write_text(SMALL_SUITE)
    (root / "tests" / "test_module_skip.py").write_text(MODULE_SKIP)
    (root / "pytest.ini").write_text("[pytest]\naddopts = -ra -p no:cacheprovider\n")
    return root


def _run(root, ci):
    env = {k: v for k, v in os.environ.items() if k != "DRAKE_MON_CI"}
    if ci is not None:
        env["DRAKE_MON_CI"] = ci
    done = subprocess.run([sys.executable, "-m", "pytest", "tests"], cwd=root, env=env,
                          capture_output=True, text=True)
    summary = done.stdout.strip().splitlines()[-1]
    counts = {word: int(n) for n, word in re.findall(r"(\d+) (\w+)", summary)}
    return done.returncode, counts, done.stdout


def test_outside_ci_the_skips_stay_with_their_reasons(small_suite):
    for ci in (None, "0", ""):
        code, counts, out = _run(small_suite, ci)
        assert code == 0, out
        assert counts == {"passed": 1, "skipped": 4, "xfailed": 1}, out
        for reason in ("the tool 'frobnicate' is missing",
                       "'surely-not-a-tool-xyz' is not installed",
                       "could not import 'surely_not_a_package_xyz'",
                       "could not import 'surely_not_a_package_abc'"):
            assert reason in out, (reason, out)
        assert "CI mode" not in out


def test_on_ci_every_skip_is_a_failure_naming_its_reason(small_suite):
    code, counts, out = _run(small_suite, "1")
    assert code == 1, out
    # The skip in a test body fails the test; the skips in set-up (skipif, a fixture) are
    # errors of their tests; the module-level importorskip is a collection error (the other
    # modules still run); the passing test passes and the expected failure stays expected.
    assert counts == {"failed": 1, "passed": 1, "xfailed": 1, "errors": 3}, out
    assert "CI mode (DRAKE_MON_CI=1): skips are failures" in out
    for reason in ("the tool 'frobnicate' is missing",
                   "'surely-not-a-tool-xyz' is not installed",
                   "could not import 'surely_not_a_package_xyz'",
                   "could not import 'surely_not_a_package_abc'"):
        assert re.search(r"DRAKE_MON_CI is set: a skip is a failure on CI.*"
                         + re.escape(reason), out), (reason, out)
    assert "skipped" not in counts


def test_ci_run_sets_the_variable_before_make_test():
    lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert lines.index("export DRAKE_MON_CI=1") < lines.index("make test")


@pytest.mark.parametrize("ci, code", [(None, 0), ("1", 1)])
def test_install_chromium_fails_on_ci_where_it_cannot_install(tmp_path, ci, code):
    # A machine with neither Chromium nor apt-get on its PATH.
    env = {"PATH": str(tmp_path)}
    if ci is not None:
        env["DRAKE_MON_CI"] = ci
    done = subprocess.run(["/bin/bash", str(ROOT / "tests" / "install_chromium.sh")],
                          env=env, capture_output=True, text=True)
    assert done.returncode == code, done
    assert "no apt-get here; the browser test will be skipped" in done.stdout
    assert ("DRAKE_MON_CI is set: failing" in done.stderr) == (ci is not None)
