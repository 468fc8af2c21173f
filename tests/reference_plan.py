"""Tests import the optimizer-free plan from here (it lives in drake_mon.planning.reference)."""

from drake_mon.planning.reference import offset_path_plan  # noqa: F401
