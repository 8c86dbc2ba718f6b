"""The project's folders, defined once: every tool module that needs a path of the tree takes it from here."""
from __future__ import annotations

from pathlib import Path

SRC = Path(__file__).resolve().parents[2]      # fmu_src/
ROOT = SRC.parent                              # the project's root (pyproject.toml, ssp/, docs/, build/)
MODELS_DIR = SRC / "models"                    # one folder a model
SSP_SOURCES = ROOT / "ssp"                     # the SSP systems' readable sources
TURBINE_DIR = SSP_SOURCES / "Drivetrain"       # the reference turbine's system (turbine.yaml, rosco/)
BUILD_DIR = ROOT / "build"                     # build_fmu.py's output (FMUs, SSP packages)
