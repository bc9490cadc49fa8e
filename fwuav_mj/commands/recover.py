"""``fwuav recover``: make a killed run's log a valid indexed MCAP again."""
from __future__ import annotations

import argparse

HELP = "rewrite a log whose run was killed (no footer) as a valid indexed MCAP"
DESCRIPTION = """\
Read every complete record of IN (a run killed with SIGKILL leaves a file
without its index and footer) and write them to OUT as a valid, indexed
MCAP, with a run_end record saying the run is incomplete."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("src", metavar="IN")
    p.add_argument("dst", metavar="OUT")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.logs import recover
    from fwuav_mj.outputs import check_output_file

    check_output_file(args.dst, "OUT", inputs=[args.src], overwrite=args.force)
    kept = recover(args.src, args.dst)
    state = "was already complete" if kept["was_complete"] else "was incomplete"
    damaged = f", {kept['damaged_chunks']} damaged chunk(s) dropped" if kept["damaged_chunks"] else ""
    print(f"{args.src} {state}; wrote {args.dst}: {kept['messages']} messages, "
          f"{kept['metadata']} metadata, {kept['attachments']} attachments{damaged}")
    return 0
