"""The reference turbine's rotor performance table for the rotor (cp_model 1): read from the packaged CSV
(written by hgrbs_tools.turbine.definition from the turbine's table with rosco.toolbox's reader) and refined for the
compiled bilinear lookup (rotor.cp_table).  Imports nothing of the package: layout.pack_rotor and rotor.py both
use it without a cycle."""
from __future__ import annotations

ROTOR_TABLE = "rotor_performance.csv"     # written by hgrbs_tools.turbine.definition from the turbine's table (rosco's reader)
REFINE = 8                                # the compiled lookup is bilinear on the spline refined REFINE times


def read_table(path=None):
    """(pitch [rad], tsr, Cp[tsr, pitch]) of the packaged table (CSV: first row pitch, then tsr and a Cp row)."""
    import numpy as np
    from pathlib import Path
    path = Path(path) if path is not None else Path(__file__).with_name(ROTOR_TABLE)
    a = np.loadtxt(path, delimiter=",", comments="#")
    return a[0, 1:], a[1:, 0], a[1:, 1:]


def cp_grid(path=None):
    """The table on a uniform grid REFINE times finer, from scipy's bicubic ``RectBivariateSpline`` of the
    published points (what ``rosco.toolbox.turbine.RotorPerformance.interp_surface`` evaluates, so that the
    compiled bilinear lookup on it equals rosco's interpolation to ~1e-4 of Cp)."""
    import numpy as np
    from scipy.interpolate import RectBivariateSpline
    pitch, tsr, cp = read_table(path)
    fp = np.linspace(pitch[0], pitch[-1], (len(pitch) - 1) * REFINE + 1)
    ft = np.linspace(tsr[0], tsr[-1], (len(tsr) - 1) * REFINE + 1)
    spl = RectBivariateSpline(pitch, tsr, cp.T)
    return fp, ft, np.ascontiguousarray(spl(fp, ft).T)


