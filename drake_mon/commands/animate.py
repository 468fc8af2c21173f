"""``drake-mon animate DIR/mission.npz [-o OUT]``: OUT/mission.gif and OUT/mission.html from
:func:`drake_mon.viz.animate.animate`."""

from __future__ import annotations

from pathlib import Path

from drake_mon.viz.animate import animate
from drake_mon.util.errors import FileFormatError
from drake_mon.util.files import OutputDir
from drake_mon.viz.scene import load_mission


def animate_command(args):
    """Animates the log ``args.log`` into ``args.output`` (default: the log's folder).

    Args:
        args: the parsed command line (log, output).
    """
    log_path = Path(args.log)
    if not log_path.exists():
        raise FileFormatError(str(log_path), "no such file")
    data = load_mission(log_path)
    out = Path(args.output) if getattr(args, "output", None) else data.directory
    with OutputDir(out) as stage:  # both files or neither (an interrupt between them)
        result = animate(data, stage)
    gif, html = out / result.gif.name, out / result.html.name
    for note in result.notes:
        print(f"note: {note}")
    print(f"wrote {gif} ({result.frames} frames, "
          f"{gif.stat().st_size / 1e6:.2f} MB, {result.gif_seconds:.1f} s) and "
          f"{html} ({html.stat().st_size / 1e6:.2f} MB, "
          f"{result.html_seconds:.1f} s)")
