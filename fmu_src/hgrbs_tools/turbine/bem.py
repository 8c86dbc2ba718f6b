"""The NREL 2.8-127 rotor's performance beyond its published table, by blade-element momentum (WISDEM's CCBlade).

NREL's table (``ssp/Drivetrain/rotor/NREL-2p8-127_Cp_Ct_Cq.txt``) ends at 30 deg of pitch and a tip-speed ratio of 2.
A class-A gust at 24 m/s mean reaches 35-37 m/s: holding rated power there needs 35-45 deg at a tip-speed ratio
near 2, so with the table's edge held the pitch loop pitches on without effect and the rotor overspeeds
(docs/turbine.md).  This computes the same rotor's Cp and Ct on a wider grid with the tool NREL's table comes
from (rosco.toolbox's ``Turbine.load_from_ccblade`` runs CCBlade the same way): the blade of NREL's OpenFAST
model (``NREL-2p8-127_AeroDyn15_blade.dat``: span, twist, chord, airfoil id), its 30 AeroDyn polars (-180..180
deg of angle of attack) and ElastoDyn's radii, precone and tilt, all from the ROSCO repository (Apache-2.0,
commit fc11f439), committed in ``ssp/Drivetrain/rotor/NREL-2p8-127/``.  CCBlade's settings are rosco.toolbox's
(8 azimuth sectors, shear exponent 0.2, Prandtl tip and hub losses, evaluated at the table's wind speed).

    # WISDEM (which holds CCBlade) is not a dependency of the project: its install pulls OpenMDAO, pandas, ...
    python -m venv .venv-bem && .venv-bem/bin/pip install wisdem pyyaml
    PYTHONPATH=fmu_src .venv-bem/bin/python -m hgrbs_tools.turbine.bem          # writes BEM_TABLE
    PYTHONPATH=fmu_src .venv-bem/bin/python -m hgrbs_tools.turbine.bem --check  # recompute and compare

The result is data (``BEM_TABLE``, tip-speed ratio x pitch, long format); ``hgrbs_tools.turbine.definition``
continues NREL's table with it (``extended_performance``), so NREL's own numbers stay wherever they exist.
This module imports only numpy and CCBlade (no project package), so it runs in that separate environment.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROTOR_DIR = Path(__file__).resolve().parents[3] / "ssp" / "Drivetrain" / "rotor"
MODEL_DIR = ROTOR_DIR / "NREL-2p8-127"
BLADE_FILE = "NREL-2p8-127_AeroDyn15_blade.dat"
ELASTODYN_FILE = "NREL-2p8-127_ElastoDyn.dat"
POLAR_FILE = "Airfoils/NREL-2p8-127_AeroDyn15_Polar_{:02d}.dat"
BEM_TABLE = ROTOR_DIR / "NREL-2p8-127_BEM_Cp_Ct.csv"

# rosco.toolbox's CCBlade settings (turbine.py load_blade_info / load_from_ccblade) and the model's air
AIR_DENSITY = 1.225          # kg/m3, NREL-2p8-127.fst AirDens
KINEMATIC_VISCOSITY = 1.464e-5   # m2/s, NREL-2p8-127.fst KinVisc
SHEAR_EXPONENT = 0.2         # rosco.toolbox hard-codes 0.2
N_SECTORS = 8                # rosco.toolbox's azimuthal discretisation
WIND_SPEED = 10.68           # m/s, the wind speed NREL's table was evaluated at (its "z axis")

# the grid: NREL's spacing (30 points over 2..12 and over -5..30 deg) continued down to a tip-speed ratio near 1
# and up to 90 deg of pitch (ROSCO's PC_MaxPit 1.57 rad): every point of NREL's grid is a point of this one
TSR_STEP = 10.0 / 29.0
PITCH_STEP_DEG = 35.0 / 29.0
N_TSR_BELOW = 3              # 0.966, 1.310, 1.655
N_PITCH_ABOVE = 49           # up to 30 + 49 x 1.2069 = 89.14 deg
TSR_GRID = 2.0 + TSR_STEP * np.arange(-N_TSR_BELOW, 30)
PITCH_GRID_DEG = -5.0 + PITCH_STEP_DEG * np.arange(0, 30 + N_PITCH_ABOVE)


def _keyword(lines, key):
    """The value of an OpenFAST input line ``value  key  - description``."""
    for line in lines:
        parts = line.split()
        if len(parts) > 1 and parts[1] == key:
            return float(parts[0])
    raise KeyError(key)


def read_polar(path: Path):
    """(Re, alpha [deg], Cl, Cd, Cm) of an AeroDyn 15 airfoil file with one table (all 30 of this rotor's)."""
    lines = Path(path).read_text().splitlines()
    if int(_keyword(lines, "NumTabs")) != 1:
        raise ValueError(f"{path}: one airfoil table expected")
    re = _keyword(lines, "Re") * 1e6
    start = next(i for i, l in enumerate(lines) if l.split()[1:2] == ["NumAlf"])
    n = int(lines[start].split()[0])
    rows = [l.split()[:4] for l in lines[start + 1:] if l.strip() and not l.lstrip().startswith("!")][:n]
    a = np.array(rows, dtype=float)
    if a.shape != (n, 4):
        raise ValueError(f"{path}: {n} rows of alpha, Cl, Cd, Cm expected")
    return re, a[:, 0], a[:, 1], a[:, 2], a[:, 3]


def rotor_geometry(model_dir: Path = MODEL_DIR) -> dict:
    """The blade (radius from the axis, chord, twist, airfoil index) and the rotor's radii, cone and tilt."""
    ed = (Path(model_dir) / ELASTODYN_FILE).read_text().splitlines()
    blade = np.loadtxt(Path(model_dir) / BLADE_FILE, skiprows=6)
    hub = _keyword(ed, "HubRad")
    return {"r": blade[:, 0] + hub, "twist": blade[:, 4], "chord": blade[:, 5], "af": blade[:, 6].astype(int) - 1,
            "Rhub": hub, "Rtip": _keyword(ed, "TipRad"), "B": int(_keyword(ed, "NumBl")),
            "precone": _keyword(ed, "PreCone(1)"), "tilt": _keyword(ed, "ShftTilt"),
            "hub_height": _keyword(ed, "TowerHt") + _keyword(ed, "Twr2Shft")}


def ccblade_rotor(model_dir: Path = MODEL_DIR):
    from wisdem.ccblade.ccblade import CCAirfoil, CCBlade
    g = rotor_geometry(model_dir)
    polars = []
    for i in range(int(g["af"].max()) + 1):
        re, alpha, cl, cd, cm = read_polar(Path(model_dir) / POLAR_FILE.format(i))
        polars.append(CCAirfoil(alpha, [re], cl, cd, cm))
    # the signs as rosco.toolbox passes ElastoDyn's angles to CCBlade
    return g, CCBlade(g["r"], g["chord"], g["twist"], [polars[i] for i in g["af"]], g["Rhub"], g["Rtip"], g["B"],
                      rho=AIR_DENSITY, mu=KINEMATIC_VISCOSITY, precone=-g["precone"], tilt=-g["tilt"], yaw=0.0,
                      shearExp=SHEAR_EXPONENT, hubHt=g["hub_height"], nSector=N_SECTORS)


def compute(tsr=TSR_GRID, pitch_deg=PITCH_GRID_DEG, model_dir: Path = MODEL_DIR):
    """Cp and Ct [len(tsr), len(pitch)] by CCBlade."""
    g, rotor = ccblade_rotor(model_dir)
    T, P = np.meshgrid(np.asarray(tsr, float), np.asarray(pitch_deg, float), indexing="ij")
    omega_rpm = T * WIND_SPEED / g["Rtip"] * 30.0 / np.pi
    out, _ = rotor.evaluate(np.full(T.size, WIND_SPEED), omega_rpm.ravel(), P.ravel(), coefficients=True)
    cp, ct = out["CP"].reshape(T.shape), out["CT"].reshape(T.shape)
    if not (np.isfinite(cp).all() and np.isfinite(ct).all()):
        raise RuntimeError("CCBlade returned a non-finite coefficient")
    return cp, ct


def write(path: Path = BEM_TABLE) -> Path:
    cp, ct = compute()
    head = ("# Cp and Ct of the NREL 2.8-127 rotor by blade-element momentum (WISDEM's CCBlade, rosco.toolbox's "
            f"settings: {N_SECTORS} sectors, shear {SHEAR_EXPONENT}, v {WIND_SPEED} m/s), "
            "written by python -m hgrbs_tools.turbine.bem\ntsr,pitch_deg,cp,ct\n")
    rows = [f"{float(t)!r},{float(p)!r},{cp[i, j]:.7f},{ct[i, j]:.7f}" for i, t in enumerate(TSR_GRID)
            for j, p in enumerate(PITCH_GRID_DEG)]
    Path(path).write_text(head + "\n".join(rows) + "\n")
    return Path(path)


def read(path: Path = BEM_TABLE):
    """(tsr [n], pitch [deg, m], cp [n, m], ct [n, m]) of the committed BEM table (numpy only: no CCBlade)."""
    d = np.loadtxt(path, delimiter=",", comments="#", skiprows=2)
    tsr, pitch = np.unique(d[:, 0]), np.unique(d[:, 1])
    shape = (len(tsr), len(pitch))
    return tsr, pitch, d[:, 2].reshape(shape), d[:, 3].reshape(shape)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hgrbs_tools.turbine.bem", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="recompute and compare with the committed table")
    a = ap.parse_args(argv)
    if a.check:
        _, _, cp0, ct0 = read()
        cp, ct = compute()
        worst = max(float(np.abs(cp - cp0).max()), float(np.abs(ct - ct0).max()))
        print(f"largest difference from {BEM_TABLE.name}: {worst:.2e}")
        return 0 if worst < 1e-6 else 1
    print(f"wrote {write()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
