"""``drake-mon lmi32 --n N --leaders NL --mu MU --T T (--a A --k K | --proof-gains) --b B…
[--delta-fraction F…]``: Appendix B's (32) as an SDP (:mod:`drake_mon.analysis.lmi32`), one
block of lines per b."""

from __future__ import annotations

import math

import numpy as np

from drake_mon.analysis.lmi32 import (gamma_bar_lambda, k_lambda_of, lmi32,
                                      paper_choice_eigenvalues)
from drake_mon.util.errors import DrakeMonError


def _positive(name, value):
    if not (value > 0 and math.isfinite(value)):
        raise DrakeMonError(f"--{name}", f"must be a positive number, got {value:g}")


def _computed(name, value, what, gains) -> float:
    """A derived number (γ̄_λ, k of --proof-gains, the δ limit) must be a positive finite
    float: gains whose arithmetic overflows or underflows are refused naming ``name``."""
    if not (math.isfinite(value) and value > 1e-300):
        raise DrakeMonError(name, f"{what} = {value:g} is not a positive finite number "
                            f"for {gains} (choose values nearer 1)")
    return value


def _culprit(args, b: float) -> str:
    """The option to name when γ̄_λ = (a/b)nμ/(1 + (a/b)nT)² (and with --proof-gains
    k = γ̄_λ/(4bn)) is not a positive finite float: of --mu, --T, --b (and --a), the one
    farthest from 1 whose value 1 would make it one; --b when none alone would."""
    def ok(a_, b_, mu, T):
        a_ = b_ / args.n if args.proof_gains else a_
        g = gamma_bar_lambda(a_, b_, args.n, mu, T)
        k = g / (4 * b_ * args.n) if args.proof_gains else 1.0
        return all(math.isfinite(v) and v > 1e-300 for v in (g, k))

    a = args.a if args.a is not None else 1.0
    options = [("--mu", args.mu, lambda: ok(a, b, 1.0, args.T)),
               ("--T", args.T, lambda: ok(a, b, args.mu, 1.0)),
               ("--b", b, lambda: ok(a, 1.0, args.mu, args.T))]
    if not args.proof_gains:
        options.append(("--a", a, lambda: ok(1.0, b, args.mu, args.T)))
    for name, value, fixed in sorted(options, key=lambda o: -abs(math.log(o[1]))):
        if fixed():
            return name
    return "--b"


def lmi32_command(args):
    """The CLI: ``drake-mon lmi32 --n N --leaders NL --mu MU --T T (--a A --k K | --proof-gains)
    --b B [B …] [--delta-fraction F …]`` — one block of lines per b (see README)."""
    from drake_mon.util.errors import DrakeMonError

    n, n_l = args.n, args.leaders
    if not (n >= 2 and 1 <= n_l < n):
        raise DrakeMonError("--leaders", f"needs 1 ≤ n_l < n (Problem 3), got n = {n}, "
                            f"n_l = {n_l}")
    if not 0 < args.mu <= 1:
        raise DrakeMonError("--mu", f"must be in (0, 1] (condition (9)), got {args.mu:g}")
    _positive("T", args.T)
    if args.proof_gains == (args.a is not None or args.k is not None):
        raise DrakeMonError("--a/--k", "give --a and --k, or --proof-gains (a = b/n, "
                            "k = γ̄_λ/(4bn)), not both")
    if not args.proof_gains and (args.a is None or args.k is None):
        raise DrakeMonError("--a/--k", "both --a and --k are needed without --proof-gains")
    for f in args.delta_fraction or []:
        if not 0 < f:
            raise DrakeMonError("--delta-fraction", f"must be > 0, got {f:g}")
    for b in args.b:
        _positive("b", b)
        if args.proof_gains:
            a = b / n
            k = gamma_bar_lambda(a, b, n, args.mu, args.T) / (4 * b * n)
        else:
            a, k = args.a, args.k
            _positive("a", a)
            _positive("k", k)
        gains = f"a = {a:g}, b = {b:g}, k = {k:g}, μ = {args.mu:g}, T = {args.T:g} s"
        g = _computed(_culprit(args, b), gamma_bar_lambda(a, b, n, args.mu, args.T), "γ̄_λ",
                      gains)
        _computed(_culprit(args, b) if args.proof_gains else "--k", k, "k", gains)
        dmax = _computed("--b", n_l / n / (4 * b), "the δ limit", gains)
        print(f"n = {n}, n_l = {n_l}, μ = {args.mu:g}, T = {args.T:g} s, a = {a:.4g}, "
              f"b = {b:.4g}, k = {k:.4g}: γ̄_λ = {g:.4g} 1/s, k_λ = e^{{γ̄_λT}} = "
              f"{k_lambda_of(g, args.T):.4g} (the paper: 1), the paper's δ limit "
              f"(n_l/n)/(4b) = {dmax:.4g}")
        best = lmi32(n, n_l, a, b, k, args.mu, args.T)
        if best.feasible:
            print(f"  (32) FEASIBLE: largest λ_TC = {best.lambda_tc:.4g} 1/s at δ = "
                  f"{best.delta:.4g} = {best.delta_fraction:.4g} × limit, c̄₃ = {best.c3:.4g}, "
                  f"β = {best.beta:.4g}; eigenvalues of (32) there "
                  f"{np.array2string(best.eigenvalues, precision=3)} (the smallest is 0 to "
                  "rounding: the largest λ_TC is where the matrix becomes singular)"
                  + (f"; infeasible from λ = {best.lambda_infeasible:.4g} on (Farkas)"
                     if best.lambda_infeasible is not None else ""))
        else:
            print(f"  (32) INFEASIBLE: {best.reason}")
        for f in args.delta_fraction or []:
            at = lmi32(n, n_l, a, b, k, args.mu, args.T, delta=f * dmax)
            eig = paper_choice_eigenvalues(n, n_l, a, b, k, args.mu, args.T, f * dmax)
            print(f"  δ = {f:g} × limit: (32) {'feasible' if at.feasible else 'infeasible'} "
                  f"with c̄₃, β searched ({at.reason}); with the printed c̄₃ = k/a, "
                  f"β = 2c̄₃/γ̄_λ: smallest eigenvalue {eig[0]:.3g} "
                  f"({'holds' if eig[0] >= 0 else 'fails'})")
