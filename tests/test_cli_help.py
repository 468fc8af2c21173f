"""The command line explains itself: every subcommand's ``--help`` documents every argument,
``--version`` answers, a usage error names the program once, a YAML syntax error names the
line at fault, and an option that makes a derived number overflow is the option named."""

from __future__ import annotations

import argparse
import contextlib
import io
import re

import pytest

from drake_mon import cli

from cli_inputs import PAPER_TEXT


def _subparsers() -> dict:
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _help(argv) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main(argv) == 0
    return out.getvalue()


def _error(argv, capsys) -> str:
    status = cli.main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.strip().splitlines()) == 1, err
    return err.strip()


def test_every_subcommand_is_listed_in_the_top_help():
    text = _help(["--help"])
    assert set(cli._COMMANDS) == set(_subparsers())
    for name, parser in _subparsers().items():
        assert re.search(rf"^\s+{re.escape(name)}\s+\S", text, re.M), name


@pytest.mark.parametrize("name", sorted(_subparsers()))
def test_every_argument_of_every_subcommand_has_its_help(name):
    """Each positional and each option has a help text of its own, and ``--help`` prints it
    (with the option's name or the positional's metavar): nothing a user must give is left
    to guess."""
    parser = _subparsers()[name]
    text = _help([name, "--help"])
    flat = " ".join(text.split())
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help and len(action.help) > 8, (name, action.dest)
        shown = action.option_strings[-1] if action.option_strings else \
            (action.metavar or action.dest)
        assert shown in text, (name, shown)
        assert " ".join(action.help.split()).replace("%%", "%")[:40] in flat, (name, action.dest)


def test_required_options_are_shown_required():
    """Usage lines show what is required outside brackets: lmi32's --a/--k (unless
    --proof-gains), and every subcommand's -o where it is required."""
    usage = " ".join(_help(["lmi32", "--help"]).split())
    assert "(--a A --k K | --proof-gains)" in usage
    assert "[--a" not in usage.split("options:")[0]
    for name in ("plan", "run", "verify", "gain-map", "sweep"):
        head = " ".join(_help([name, "--help"]).split()).split("positional arguments")[0]
        assert "-o DIR" in head and "[-o DIR]" not in head, name


def test_version():
    from drake_mon import __version__

    text = _help(["--version"])
    assert text.startswith(f"drake-mon {__version__} (drake ")


def test_no_command_names_the_commands_once(capsys):
    line = _error([], capsys)
    assert line.count("drake-mon:") == 1
    assert line.startswith("drake-mon: error: give a command: plan, run, diagram, verify")
    line = _error(["run"], capsys)
    assert line.count("drake-mon") == 2  # the prefix and "see drake-mon run --help"
    assert line.startswith("drake-mon: error: run: the following arguments are required: "
                           "scenario, -o/--output")
    assert _error(["fly"], capsys).startswith(
        "drake-mon: error: argument COMMAND: invalid choice: 'fly'")


def test_workers_and_scheduler_exclude_each_other(capsys, tmp_path):
    line = _error(["sweep", "c.yaml", "-o", str(tmp_path / "o"), "--workers", "2",
                   "--scheduler", "tcp://x:1"], capsys)
    assert "not allowed with argument --workers" in line


@pytest.mark.parametrize("edit, line_no, found", [
    # a bracket opened on the `name:` line and never closed: found on the next line
    (lambda lines, k: lines.__setitem__(k, "name: [paper_3uav"), 0, 1),
    (lambda lines, k: lines.__setitem__(k, 'name: "paper_3uav'), 0, None),
])
def test_a_yaml_syntax_error_names_the_line_that_opened_it(edit, line_no, found, tmp_path,
                                                          capsys):
    lines = PAPER_TEXT.splitlines()
    k = next(i for i, text in enumerate(lines) if text.startswith("name:"))
    edit(lines, k)
    path = tmp_path / "s.yaml"
    path.write_text("\n".join(lines) + "\n")
    line = _error(["plan", str(path), "-o", str(tmp_path / "out")], capsys)
    assert f"is not valid YAML: line {k + 1}:" in line, line
    if found is not None:
        assert f"(at line {k + 1 + found}," in line
    assert not (tmp_path / "out").exists()


def test_a_misindented_yaml_line_is_named_itself(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\nlimits:\n  v_min: 1\n   v_max: 2\n")
    line = _error(["plan", str(path), "-o", str(tmp_path / "out")], capsys)
    assert "(line 4, column" in line


@pytest.mark.parametrize("argv, option", [
    (["--mu", "1e-300", "--T", "1", "--b", "1", "--proof-gains"], "--mu"),
    (["--mu", "1e-300", "--T", "1", "--b", "1", "--a", "1", "--k", "1"], "--mu"),
])
def test_lmi32_names_the_option_that_makes_gamma_bar_underflow(argv, option, capsys):
    line = _error(["lmi32", "--n", "3", "--leaders", "1", *argv], capsys)
    assert line.startswith(f"drake-mon: error: {option}: γ̄_λ"), line


def test_run_says_its_headline_first():
    """``run``'s line starts with the intercepts made of those scheduled, then the worst miss
    (only when one was reached: never "None m") and the least separation."""
    from types import SimpleNamespace

    def result(counts, worst):
        return SimpleNamespace(intercept_counts=counts, worst_miss_distance=worst,
                               min_separation=2.99123)

    assert cli.headline(result({"intercepted": 12, "missed": 0, "not reached": 0}, 0.2281)) \
        == "12/12 intercepted, worst miss 0.228 m, min separation 2.991 m"
    assert cli.headline(result({"intercepted": 3, "missed": 9, "not reached": 0}, 906.5)) \
        == "3/12 intercepted, 9 missed, worst miss 906.500 m, min separation 2.991 m"
    none = cli.headline(result({"intercepted": 0, "missed": 0, "not reached": 3}, None))
    assert none == "0/3 intercepted, 3 not reached, min separation 2.991 m"
    assert "None" not in none


def test_a_verdict_with_many_failed_intercepts_counts_them():
    """Up to three failed intercepts are named one by one; beyond, the verdict counts them
    and names the first and the worst (all are in mission.json)."""
    from drake_mon.metrics import _listed

    inter = [{"outcome": "intercepted"}] + [
        {"outcome": "missed", "miss_distance": d} for d in (5.0, 50.0, 2.0)] + [
        {"outcome": "not reached"}]
    parts = ["a by 5", "b by 50", "c by 2", "d not reached"]
    counts = {"intercepted": 1, "missed": 3, "not reached": 1}
    text = _listed(parts, inter, counts)
    assert text == ("3 missed, 1 not reached of 5 intercepts; the first a by 5, the worst "
                    "b by 50 (each in metrics.intercepts)")
    assert _listed(parts[:3], inter[:4], {"missed": 3}) == "a by 5, b by 50, c by 2"


def test_verify_prints_what_it_certified():
    """No "none" where verify.json holds a number: a mean-square rate is printed as such, an
    infeasible (32) says there is no λ_TC instead of "λ_TC = none"."""
    from types import SimpleNamespace

    from drake_mon.commands.verify import summary_line

    report = SimpleNamespace(verdict="stable", mu=0.36, T=0.8, lmi_32_feasible=False,
                             lambda_tc=None, certified_rate=0.3379,
                             certified_rate_kind="mean_square", exact_rate=None,
                             exact_mean_square_rate=0.34003)
    line = summary_line(report)
    assert "none" not in line.lower()
    assert line == ("stable; PE (9) μ = 0.36 (T = 0.8 s); (32) infeasible for these gains (no "
                    "λ_TC); certified mean square rate 0.3379 1/s; exact mean square rate "
                    "0.34 1/s")
    feasible = SimpleNamespace(**{**vars(report), "lmi_32_feasible": True, "lambda_tc": 0.01,
                                  "exact_rate": 0.5, "certified_rate": None})
    assert summary_line(feasible).endswith("(32) feasible, λ_TC = 0.01 1/s; no rate "
                                           "certified; exact rate 0.5 1/s")
