"""One module per ``fwuav`` subcommand: HELP, DESCRIPTION, add_arguments(parser), run(args)."""
from __future__ import annotations
