"""Build the project's FMUs and SSP packages: ``python build_fmu.py`` -> build/*.fmu, build/*.ssp (paths printed).

Every model folder of ``fmu_src/models/`` becomes an FMU (``hgrbs_tools.build.fmus.MODELS``), each carrying the
physics package ``hgrbs``, the slave glue ``hgrbs_fmi`` and its own slave script; then the SSP systems of
``ssp/`` are packed with them (``hgrbs_tools.systems.ssp``); then every FMU runs once through fmpy in a fresh
process, so that the first use on this machine does not wait for numba's compile (``--no-warm`` skips it).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
SRC = ROOT / "fmu_src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))


def main(argv=None) -> int:
    from hgrbs_tools.build.fmus import build_all, warm, warm_systems
    from hgrbs_tools.systems.ssp import build_systems

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-dir", type=Path, default=ROOT / "build", help="output folder (default: build/)")
    ap.add_argument("--no-warm", action="store_true",
                    help="do not run each FMU once to compile its physics into this machine's cache")
    args = ap.parse_args(argv)
    build_dir = args.build_dir.resolve()
    fmus = build_all(build_dir)
    for path in fmus.values():
        print(path)
    for path in build_systems(build_dir, fmus):
        print(path)
    if not args.no_warm:
        warm(fmus)
        warm_systems(build_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
