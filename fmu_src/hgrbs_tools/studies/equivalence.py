"""The fast turbine system against the reference in the same wind (issue 23): ``DrivetrainRotorCut.ssp`` (the
turbine cut across the rotor's inertia: the rotor's inertia, the low-speed shaft and the upstream stages inside
the gear stage, every part at 10 ms; recorded here every 2 ms, FAST_STEPPING)
against ``Drivetrain.ssp`` (the five FMUs cut at the stiff low-speed shaft, every part at 1 ms: the reference).

One case is a mean wind and a turbulence seed (``hgrbs_tools.systems.ssp.turbine_case_values``, the DLCs'
start), a transient left out and a record compared.  What is compared (:func:`compare`), both recorded at the
DLCs' 2 ms history interval (the reference every second step):

- the mean, minimum and maximum of the rotor speed, the electrical power and the mesh force (its extremes from
  the stage's interval statistics ``mesh.F_max``/``mesh.F_min``, which see every internal step): the mean's
  difference relative to the mean, an extreme's relative to the larger of its value and the reference's
  range (max - min) in the record;
- the DEL (m = 3, 4, 10, rainflow of the 2 ms history, ``hgrbs_tools.loads.lifetime``) of the low-speed shaft
  torque, the stage's two shaft torques, the mesh force, each bearing's radial and axial load and the generator
  torque;
- each bearing's and gear's damage over the record from the stage's online sums (every internal step).

``benchmarks/bench_dlc.py --equivalence`` runs three 600 s cases (below, near and above rated) and prints the
table; ``tests/test_turbine_cut.py`` holds it on a short case.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from hgrbs_tools.common.paths import ROOT

REFERENCE = ROOT / "build" / "Drivetrain.ssp"
FAST = ROOT / "build" / "DrivetrainRotorCut.ssp"
DT_OUT = 2e-3                        # [s] the histories' interval (the reference's DLC dt_out)
# the fast system recorded every 2 ms: the stage at a 2 ms step beside the others' 10 ms (the package's own
# 10 ms trajectory: the stage's inputs change only every 10 ms; tests/test_turbine_cut.py holds it)
FAST_STEPPING = (2e-3, {"Wind": 5, "Rotor": 5, "Generator": 5, "Controller": 5})
DEL_M = (3.0, 4.0, 10.0)
# (name, unit, the reference's channel, the fast system's channel)
STATS = (
    ("rotor speed", "rpm", "Rotor.n_rotor", "GearStage.n_rotor"),
    ("electrical power", "W", "Generator.P_el", "Generator.P_el"),
    ("mesh force", "N", "GearStage.mesh.F", "GearStage.mesh.F"),
)
LOADS = (
    ("low-speed shaft torque", "N.m", "Rotor.T_shaft", "GearStage.lss.T"),
    ("stage input shaft torque", "N.m", "GearStage.shaft1.T", "GearStage.shaft1.T"),
    ("stage output shaft torque", "N.m", "GearStage.shaft2.T", "GearStage.shaft2.T"),
    ("mesh force", "N", "GearStage.mesh.F", "GearStage.mesh.F"),
    ("generator torque", "N.m", "Generator.T_gen", "Generator.T_gen"),
    *((f"bearing{j} F_{c}", "N", f"GearStage.bearing{j}.F_{c}", f"GearStage.bearing{j}.F_{c}")
      for j in range(1, 5) for c in "xyz"),
)
DAMAGE = tuple(f"GearStage.{n}" for n in (*(f"bearing{j}.{d}" for j in range(1, 5) for d in ("damage", "damage_balls")),
                                           *(f"gear{k}.damage_{x}" for k in (1, 2) for x in "FH")))
EXTREMES = ("GearStage.mesh.F_max", "GearStage.mesh.F_min")


def run_case(ssp: Path, v_mean: float, seed: int, t_end: float, dt_out: float = DT_OUT,
             step: float | None = None, multiples: dict | None = None, field: int | None = None) -> dict:
    """One run of ``ssp`` at the case's values (the Wind's ``field`` if given), recorded every ``dt_out``:
    {"t", "res", "wall", "timing", "timing_io", "step", "multiples"}.  ``step``, ``multiples``: the package's
    own by default (hgrbs_tools.hosts.ssp_runner.package_step); the fast system's FAST_STEPPING when it is
    ``FAST``."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunner, package_step
    from hgrbs_tools.systems.ssp import turbine_case_values
    if step is None and multiples is None and Path(ssp) == FAST:
        step, multiples = FAST_STEPPING
    step = package_step(ssp) if step is None else step
    every = int(round(dt_out / step))
    with SSPRunner(ssp, values=turbine_case_values(v_mean, seed=seed, field=field)) as r:
        names = {c.name: set(c.variables) for c in r.components}
        record = sorted({ch for row in (*STATS, *LOADS) for ch in row[2:]} | set(DAMAGE) | set(EXTREMES))
        record = [n for n in record if n.partition(".")[2] in names.get(n.partition(".")[0], ())]
        t0 = time.perf_counter()
        t, res = r.run(t_end, step, record=record, record_every=every, multiples=multiples)
        wall = time.perf_counter() - t0
        return {"t": t, "res": res, "wall": wall, "timing": dict(r.timing), "timing_io": dict(r.timing_io),
                "step": step, "multiples": dict(r.multiples_used)}


def compare(ref: dict, fast: dict, transient: float) -> list[tuple[str, str, float, float, float]]:
    """Rows (quantity, unit, reference, fast, relative difference fast/reference - 1) of one case, over the
    record after ``transient``."""
    from hgrbs_tools.loads.lifetime import damage_equivalent_load
    rows = []
    sel = {k: d["t"] > transient - 1e-9 for k, d in (("r", ref), ("f", fast))}

    def x(d, key, ch):
        return np.asarray(d["res"][ch])[sel[key]]

    def row(q, unit, a, b, scale=None):
        """The difference relative to ``scale`` (default: the reference's value itself)."""
        sc = abs(a) if scale is None else scale
        rows.append((q, unit, float(a), float(b), float((b - a) / sc) if sc != 0 else math.nan))

    for name, unit, cr, cf in STATS:
        a, b = x(ref, "r", cr), x(fast, "f", cf)
        row(f"{name} mean", unit, a.mean(), b.mean())
        if name == "mesh force":           # every internal step's extremes (interval statistics)
            hi_a, hi_b = x(ref, "r", EXTREMES[0]).max(), x(fast, "f", EXTREMES[0]).max()
            lo_a, lo_b = x(ref, "r", EXTREMES[1]).min(), x(fast, "f", EXTREMES[1]).min()
        else:
            hi_a, hi_b, lo_a, lo_b = a.max(), b.max(), a.min(), b.min()
        # an extreme's difference relative to the larger of its value and the reference's range in the record
        # (a minimum near 0 in a lull, e.g. the power at 6 m/s, has no relative difference of its own)
        row(f"{name} max", unit, hi_a, hi_b, max(abs(hi_a), hi_a - lo_a))
        row(f"{name} min", unit, lo_a, lo_b, max(abs(lo_a), hi_a - lo_a))
    duration = float(ref["t"][-1] - transient)
    for name, unit, cr, cf in LOADS:
        a, b = x(ref, "r", cr), x(fast, "f", cf)
        for m in DEL_M:
            row(f"{name} DEL m={m:g}", unit, damage_equivalent_load(a, m, duration),
                damage_equivalent_load(b, m, duration))
    for ch in DAMAGE:
        a, b = x(ref, "r", ch), x(fast, "f", ch)
        row(f"{ch.partition('.')[2]} over the record", "1", a[-1] - a[0], b[-1] - b[0])
    return rows


# what issue 23 asks of a faster configuration: DELs and damage within 1 %, means and extremes within 0.5 %
def limit(quantity: str) -> float:
    return 0.01 if (" DEL " in quantity or "damage" in quantity) else 0.005


def format_rows(rows, title: str) -> str:
    out = [f"**{title}**", "", "| quantity | unit | reference (1 ms) | rotor cut | difference (extremes: of max(value, "
           "range)) | limit |",
           "|---|---|---|---|---|---|"]
    for q, u, a, b, d in rows:
        lim = limit(q)
        flag = "" if abs(d) <= lim else " **over**"
        out.append(f"| {q} | {u} | {a:.6g} | {b:.6g} | {100 * d:+.3f} %{flag} | {100 * lim:g} % |")
    return "\n".join(out)
