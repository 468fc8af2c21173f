"""Progress bars on stderr for the commands that take more than a few seconds.

One switch for the whole process: :func:`configure` (the command line calls it with its
``--progress`` flag) turns the bars on when stderr is a terminal, or always when asked;
library code (notebooks, tests, campaign workers) stays quiet unless it calls
``configure(True)``. Every bar is a tqdm bar on stderr (tqdm is a core dependency), drawn at
most every :data:`MIN_INTERVAL` seconds; a disabled :class:`Bar` does nothing and costs a
method call.

What shows a bar: ``sweep`` (runs done, failed and errors, rate, ETA), a simulated run
(:class:`SimulationBar`: simulated time over the longest the run can last, replans so far in
a monitoring run), ``verify`` (its steps), ``gain-map`` (the (a, b) points), ``animate``
(the GIF's frames, then the replay). The planner reports on its own, in lines
(:class:`drake_mon.planning.planner.Progress`).
"""

from __future__ import annotations

import sys
import time

MIN_INTERVAL = 0.2
"""Seconds between two redraws of a bar at least."""

_enabled = False


def configure(flag: bool | None = None, stream=None) -> bool:
    """Turns the bars on (``flag`` True: always; False: never; None: when ``stream``, default
    stderr, is a terminal) and returns whether they are on."""
    global _enabled
    stream = sys.stderr if stream is None else stream
    if flag is None:
        try:
            flag = stream.isatty()
        except (AttributeError, ValueError):  # a closed or replaced stream
            flag = False
    _enabled = bool(flag)
    return _enabled


def enabled() -> bool:
    """Whether bars are shown (see :func:`configure`)."""
    return _enabled


def _width() -> int:
    import os

    try:
        return os.get_terminal_size(sys.stderr.fileno()).columns
    except (OSError, ValueError, AttributeError):
        return 0


class Bar:
    """A tqdm bar on stderr when bars are on (:func:`enabled`, or ``enabled=True``), else
    nothing. Usable as a context manager; ``leave=False`` erases it when it closes.

    Args:
        total: the count (or amount, e.g. seconds) at which it is full.
        desc: what it counts, shown before the bar.
        unit: the unit of ``total`` (shown in the rate).
        enabled: None follows :func:`enabled`.
        initial: where it starts (a resumed campaign).
        leave: keep the finished bar on the terminal.
        fmt: tqdm's ``bar_format`` (None: tqdm's default).
    """

    def __init__(self, total: float, desc: str, unit: str = "it", *, enabled: bool | None = None,
                 initial: float = 0, leave: bool = True, fmt: str | None = None):
        on = _enabled if enabled is None else enabled
        self.bar = None
        if on:
            from tqdm import tqdm
            # A terminal that reports no width (a fresh pseudo-terminal) gets 100 columns:
            # tqdm would draw nothing at all in 0.
            sized = _width() > 0
            self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit,
                            file=sys.stderr, dynamic_ncols=sized, ncols=None if sized else 100,
                            mininterval=MIN_INTERVAL, smoothing=0.1, leave=leave,
                            bar_format=fmt)

    @property
    def active(self) -> bool:
        return self.bar is not None

    def update(self, n: float = 1, **postfix) -> None:
        """Advances by ``n``; ``postfix`` (name=value) is shown after the bar."""
        if self.bar is not None:
            if postfix:
                self.bar.set_postfix(postfix, refresh=False)
            self.bar.update(n)

    def set(self, value: float, **postfix) -> None:
        """Moves to ``value`` (e.g. the simulated time)."""
        if self.bar is not None:
            self.update(value - self.bar.n, **postfix)

    def describe(self, desc: str) -> None:
        """Changes the text before the bar (e.g. the step now running)."""
        if self.bar is not None:
            self.bar.set_description_str(desc, refresh=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class SimulationBar(Bar):
    """A simulated run's bar: the simulated time [s] over ``t_max``, the longest the run can
    last (it may end earlier: the default horizon stops once every intercept is passed), and,
    with ``replanner`` (a :class:`~drake_mon.systems.replanner.Replanner`), the replans so far.

    :meth:`monitor` is a Simulator monitor body: it is called after every step, and costs
    one clock read between redraws (benchmarks/RESULTS.md, "Progress").
    """

    def __init__(self, t_max: float, desc: str = "simulating", replanner=None,
                 enabled: bool | None = None):
        super().__init__(round(float(t_max), 1), desc, unit="s", enabled=enabled, leave=False,
                         fmt="{desc}: {percentage:3.0f}%|{bar}| t = {n:.1f} of ≤ {total} s "
                             "[{elapsed}<{remaining}{postfix}]")
        self.replanner = replanner
        self.next = 0.0

    def monitor(self, context) -> None:
        """Updates the bar to ``context``'s time (at most every :data:`MIN_INTERVAL` s)."""
        now = time.perf_counter()
        if now < self.next:
            return
        self.next = now + MIN_INTERVAL
        t = context.get_time()
        if self.replanner is not None:
            self.set(t, replans=len(self.replanner.records))
        else:
            self.set(t)
