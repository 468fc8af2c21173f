"""The fingerprint of a campaign: a hash of everything that determines its runs (a campaign
folder holds the runs of one fingerprint only; :mod:`.folder`)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path


def fingerprint(c, base: dict) -> str:
    """A hash of everything that determines the campaign's runs (its folder must match).

    Args:
        c: the Campaign (its plot, name and description do not count).
        base: the base scenario with the fixed overrides.

    Returns:
        str: 16 hexadecimal digits.
    """
    data = dataclasses.asdict(c)
    data.pop("plot")  # the figure does not change the runs
    data.pop("name")
    data.pop("description")
    data["base"] = base
    if c.plan:
        p = Path(c.plan)
        p = p / "plan.npz" if p.is_dir() else p
        data["plan"] = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else c.plan
    text = json.dumps(data, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
