"""Time to render mission.gif and mission.html for the paper mission (goal: ≤ 20 s together,
GIF ≤ 5 MB).

    python benchmarks/bench_animate.py [DIR]

DIR holds mission.npz (+ mission.json, plan.npz), e.g. the output of
``drake-mon run diagrams/paper_3uav.yaml -o out/paper_3uav`` (the default DIR). Without one, it
simulates the paper mission (150 s) with the optimizer-free reference plan of the tests, which
has the same size of log, so the rendering work is the same. Prints one Markdown table row per
repeat, and the CPU time, which is what a loaded machine does not inflate.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def _mission_dir(arg):
    d = Path(arg) if arg else ROOT / "out" / "paper_3uav"
    if (d / "mission.npz").is_file():
        return d, "drake-mon run"
    from test_animate import write_mission
    d = Path(tempfile.mkdtemp(prefix="bench_animate_"))
    write_mission(d, t_final=150.0)
    return d, "reference plan (tests/reference_plan.py)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", nargs="?")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    from drake_mon.viz.animate import render_gif
    from drake_mon.viz.scene import load_mission
    from drake_mon.viz.replay import render_html

    directory, source = _mission_dir(args.dir)
    data = load_mission(directory)
    out = Path(tempfile.mkdtemp(prefix="bench_animate_out_"))
    print(f"mission: {directory} ({source}); {len(data.log.t)} log samples, "
          f"{data.log.t[-1]:.0f} s, {data.n} UAVs")
    print("| GIF [s] (CPU) | GIF [MB] | frames | HTML [s] (CPU) | HTML [MB] | total [s] |")
    print("|---|---|---|---|---|---|")
    for _ in range(args.repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        gif = render_gif(data, out / "mission.gif")
        w1, c1 = time.perf_counter(), time.process_time()
        html = render_html(data, out / "mission.html")
        w2, c2 = time.perf_counter(), time.process_time()
        from PIL import Image
        with Image.open(gif) as im:
            frames = im.n_frames
        print(f"| {w1 - w0:.1f} ({c1 - c0:.1f}) | {gif.stat().st_size / 1e6:.2f} | {frames} "
              f"| {w2 - w1:.1f} ({c2 - c1:.1f}) | {html.stat().st_size / 1e6:.2f} "
              f"| {w2 - w0:.1f} |")


if __name__ == "__main__":
    main()
