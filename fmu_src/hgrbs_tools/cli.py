"""``hgrbs`` command line: one dispatcher; each group of subcommands lives in its own module, which
exposes ``register(subparsers)`` and sets ``func`` on its parsers."""
from __future__ import annotations

import argparse
import importlib
import sys

# modules that contribute subcommands
SUBCOMMAND_MODULES = ("hgrbs_tools.cli_run", "hgrbs_tools.cli_simulate", "hgrbs_tools.cli_ssp", "hgrbs_tools.cli_study",
                      "hgrbs_tools.cli_life", "hgrbs_tools.cli_dlc")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hgrbs", description="Helical gear stage model, FMU and studies")
    sub = ap.add_subparsers(dest="command", required=True)
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return ap


def main(argv=None) -> int:
    from hgrbs.params import ParameterError
    from hgrbs.ssv import SSVError
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ParameterError, SSVError, FileNotFoundError) as exc:
        # bad input is the user's to fix: say what and where, without a traceback
        print(f"hgrbs {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
