"""The ``hgrbs`` command line: the dispatcher here, a module a group of subcommands.

- ``run``: ``hgrbs run``: the main job;
- ``simulate``: ``hgrbs simulate``: the FMU through fmpy;
- ``ssp``: ``hgrbs ssp run``;
- ``studies``: ``hgrbs sweep | waterfall | campbell | figures | runup``;
- ``life``: ``hgrbs life``;
- ``dlc``: ``hgrbs dlc``.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# modules that contribute subcommands
SUBCOMMAND_MODULES = ("hgrbs_tools.cli.run", "hgrbs_tools.cli.simulate", "hgrbs_tools.cli.ssp", "hgrbs_tools.cli.studies",
                      "hgrbs_tools.cli.life", "hgrbs_tools.cli.dlc")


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
