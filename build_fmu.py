"""Build the gear stage FMU: ``python build_fmu.py`` -> build/HelicalGearStage.fmu (path printed).

The FMU carries the physics package ``hgrbs`` and the FMI helpers ``hgrbs_fmi`` in its resources, with
a requirements.txt (numpy, scipy, numba).  After the gear stage, the SSP systems are built if their
module (hgrbs_fmi.systems, owned by the SSP work) exists.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
SRC = ROOT / "fmu_src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))

GEAR_STAGE_SCRIPT = SRC / "HelicalGearStage.py"
REQUIREMENTS = ["numpy>=1.26", "scipy>=1.11", "numba>=0.59"]
EXPERIMENT = {"startTime": 0.0, "stopTime": 2.0, "stepSize": 1e-4}


def build_gear_stage(build_dir: Path) -> Path:
    from hgrbs_fmi.build import build_fmu
    from hgrbs_tools.native import install_loader
    fmu = build_fmu(GEAR_STAGE_SCRIPT, build_dir / "HelicalGearStage.fmu",
                    project_files=[SRC / "hgrbs", SRC / "hgrbs_fmi"], requirements=REQUIREMENTS,
                    experiment=EXPERIMENT)
    install_loader(fmu)   # C loader in front of pythonfmu's binary, so C hosts without Python load it
    return fmu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-dir", type=Path, default=ROOT / "build", help="output folder (default: build/)")
    args = ap.parse_args(argv)
    build_dir = args.build_dir.resolve()
    gear_stage = build_gear_stage(build_dir)
    print(gear_stage)
    try:
        systems = importlib.import_module("hgrbs_fmi.systems")
    except ModuleNotFoundError as exc:
        if exc.name != "hgrbs_fmi.systems":
            raise
        systems = None
    if systems is not None:
        for path in systems.build_systems(build_dir, gear_stage) or []:
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
