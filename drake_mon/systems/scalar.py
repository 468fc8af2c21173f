"""The elementary functions the laws are written with, for every scalar type a law meets.

A law of the mission (``kanayama_law``, ``dubins_dynamics``, ``coordination_law``) is one
Python function of its arguments' scalar type, evaluated three ways from the same source:

* symbolic (``pydrake.symbolic.Expression``/``Variable``): the SymbolicVectorSystem blocks
  and the analysis (``drake_mon.analysis``) read the law's expressions;
* AutoDiffXd and float: linearizations and hand checks;
* numpy float arrays, one entry per vehicle: the vectorized blocks
  (:mod:`drake_mon.systems.vectorized`), one Python call per evaluation for the whole fleet.

These wrappers pick numpy's ufunc for a float array and ``pydrake.math``'s overload (float,
AutoDiffXd, Expression) otherwise, so that a law written with them is the same function in
all three uses.
"""

from __future__ import annotations

import numpy as np
import pydrake.math as _dm


def _is_array(x) -> bool:
    return isinstance(x, np.ndarray) and x.dtype != object


def cos(x):
    return np.cos(x) if _is_array(x) else _dm.cos(x)


def sin(x):
    return np.sin(x) if _is_array(x) else _dm.sin(x)


def sqrt(x):
    return np.sqrt(x) if _is_array(x) else _dm.sqrt(x)


def minimum(x, bound):
    """min(x, bound) (``bound`` a float)."""
    return np.minimum(x, bound) if _is_array(x) else _dm.min(x, bound)


def maximum(x, bound):
    """max(x, bound) (``bound`` a float)."""
    return np.maximum(x, bound) if _is_array(x) else _dm.max(x, bound)


def tan(x):
    return np.tan(x) if _is_array(x) else _dm.tan(x)


def atan(x):
    return np.arctan(x) if _is_array(x) else _dm.atan(x)
