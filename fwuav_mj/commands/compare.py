"""``fwuav compare``: two logged runs side by side."""
from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fwuav_mj.logs.reader import Run

HELP = "compare two MCAP logs: summary metrics side by side with differences, overlaid plots"
DESCRIPTION = """\
Print the summary metrics of two runs side by side with their differences
(B - A) and, with --plots, write overlaid state plots (A solid, B dashed)."""

METRICS = [("mean_airspeed_mps", "m/s"), ("mean_pitch_deg", "deg"), ("mean_aoa_deg", "deg"),
           ("mean_flight_path_deg", "deg"), ("mean_tail_angle_deg", "deg"), ("mean_climb_rate_mps", "m/s"),
           ("mean_pitch_rate_degps", "deg/s"), ("altitude_change_m", "m"), ("duration_s", "s"),
           ("final_airspeed_mps", "m/s"), ("final_pitch_deg", "deg")]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("a", metavar="A.mcap")
    p.add_argument("b", metavar="B.mcap")
    p.add_argument("--plots", metavar="DIR", help="write overlaid plots into DIR")
    p.add_argument("--json", metavar="PATH", help="write the comparison as JSON")


def compare_summaries(sa: dict, sb: dict) -> list[dict]:
    rows = []
    for key, unit in METRICS:
        a, b = sa.get(key), sb.get(key)
        rows.append(dict(metric=key, unit=unit, a=a, b=b,
                         difference=(b - a) if isinstance(a, (int, float)) and isinstance(b, (int, float)) else None))
    return rows


def run(args: argparse.Namespace) -> int:
    import sys

    from fwuav_mj.commands.common import write_json
    from fwuav_mj.logs import load
    from fwuav_mj.outputs import check_outputs

    check_outputs([args.a, args.b], files={"--json": args.json}, dirs={"--plots": args.plots})
    ra, rb = load(args.a), load(args.b)
    sa, sb = ra.summary or {}, rb.summary or {}
    print(f"A  {ra.path}  (case {ra.start.get('case')}, status {ra.status})")
    print(f"B  {rb.path}  (case {rb.start.get('case')}, status {rb.status})")
    rows = compare_summaries(sa, sb)
    fmt = lambda x: "n/a" if x is None else f"{x:.4f}"
    print(f"{'metric':<24} {'A':>11} {'B':>11} {'B - A':>11}  unit")
    for r in rows:
        print(f"{r['metric']:<24} {fmt(r['a']):>11} {fmt(r['b']):>11} {fmt(r['difference']):>11}  {r['unit']}")
    if args.plots:
        from fwuav_mj.logs.replay import plot_runs
        paths = plot_runs([ra, rb], [_label("A", ra), _label("B", rb)], args.plots)
        print(f"wrote {len(paths)} overlaid plots in {args.plots}")
    if args.json:
        write_json(args.json, dict(a=str(ra.path), b=str(rb.path), metrics=rows))
    incomplete = [f"{name} ({r.path})" for name, r in (("A", ra), ("B", rb)) if not r.complete or not r.summary]
    if incomplete:
        print(f"fwuav compare: {' and '.join(incomplete)} incomplete: no summary to compare "
              "(`fwuav recover` rewrites what was flushed)", file=sys.stderr)
        return 3
    return 0


def _label(name: str, run: Run) -> str:
    """A legend label that names the run: A: trim-3hz (multibody)."""
    cfg = run.config
    return f"{name}: {run.start.get('case')} ({cfg.get('inertia', '?')}, {cfg.get('freq_hz', '?')} Hz)"
