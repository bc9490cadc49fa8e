"""``fwuav replay``: read a log back: summary, plots, video, CSV."""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TextIO

from fwuav_mj.commands.common import bounded

HELP = "replay a run's MCAP log: summary, thesis-style plots, headless video, CSV"
DESCRIPTION = """\
Read an fwuav-mj MCAP log (also one whose run was killed: every chunk written
before the kill is read, and the log is reported incomplete). Prints the
run's status and summary; --plots writes PNG panels like thesis Figs 5.4,
5.11, 5.12 plus flap angle and power; --video renders the flight headless
(mujoco.Renderer, MUJOCO_GL=egl); --csv writes one CSV per topic."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG", help="MCAP log file")
    p.add_argument("--plots", metavar="DIR", help="write PNG plots into DIR")
    p.add_argument("--video", metavar="FILE.mp4", help="render a headless video")
    p.add_argument("--fps", type=bounded("fps", 1, 120, "frames/s", integer=True), default=30, metavar="N",
                   help="video frame rate, [1, 120] frames/s (default 30)")
    p.add_argument("--csv", metavar="DIR", help="write one CSV per topic into DIR")
    p.add_argument("--npz", metavar="FILE", help="write all topics into one .npz")


def video_progress(stream: TextIO) -> Callable[[int, int], None] | None:
    """A progress bar of rendered frames on a terminal, else None."""
    if not stream.isatty():
        return None
    from tqdm import tqdm
    bar = tqdm(unit="frame", desc="video", leave=False, file=stream)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)
        if done == total:
            bar.close()
    return update


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.commands.fly import format_summary
    from fwuav_mj.logs import load
    from fwuav_mj.outputs import check_outputs

    check_outputs([args.log], files={"--npz": args.npz, "--video": args.video},
                  dirs={"--plots": args.plots, "--csv": args.csv})
    run_ = load(args.log)
    n = {k: len(v) for k, v in run_.topics.items()}
    span = run_["/state"].t_s if "/state" in run_.topics else None
    print(f"log         {run_.path} ({'complete' if run_.complete else 'INCOMPLETE: ' + str(run_.end_error)})")
    print(f"run         case {run_.start.get('case')}, status {run_.status}, "
          f"{span[0]:.3f} ... {span[-1]:.3f} s" if span is not None and span.size else
          f"run         case {run_.start.get('case')}, status {run_.status}, no /state samples")
    print("messages    " + ", ".join(f"{k} {v}" for k, v in sorted(n.items())))
    if run_.summary:
        print(format_summary(run_.summary))
    elif run_.end:
        print(f"end         {run_.end.get('status')}: {run_.end.get('message')}")
    if "/state" not in run_.topics:
        return 3
    if args.plots:
        from fwuav_mj.logs.replay import plot_runs
        paths = plot_runs([run_], [run_.path.stem], args.plots)
        print(f"wrote {len(paths)} plots in {args.plots}")
    if args.csv:
        paths = run_.to_csv(args.csv)
        print(f"wrote {len(paths)} CSV files in {args.csv}")
    if args.npz:
        print(f"wrote {run_.to_npz(args.npz)}")
    if args.video:
        from fwuav_mj.logs.replay import render_video
        frames = render_video(run_, args.video, fps=args.fps, progress=video_progress(sys.stderr))
        print(f"wrote {args.video} ({frames} frames)")
    return 0 if run_.complete else 3
