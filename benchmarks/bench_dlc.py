"""The cost of the design load cases (``hgrbs dlc``), side by side in one run: the reference five-FMU system
(``build/Drivetrain.ssp``: cut at the low-speed shaft, every part at 1 ms) and the fast one
(``build/DrivetrainRotorCut.ssp``: cut across the rotor's inertia, every part at 10 ms).

    .venv/bin/python benchmarks/bench_dlc.py [--wind 14] [--record 60] [--transient 30]   # one case each
    .venv/bin/python benchmarks/bench_dlc.py --parallel           # also: both cores busy (2 cases at once)
    .venv/bin/python benchmarks/bench_dlc.py --equivalence        # three 600 s cases: the loads compared
    .venv/bin/python benchmarks/bench_dlc.py --equivalence --half-step   # and against the reference's zero step

For each system, one DLC 1.2 case through ``hgrbs_tools.loads.dlc.run_case`` in this process (no dask): its
real-time factor (simulated / wall of the runner's run), the wall time of each component's doStep and of its
setReal + getReal per simulated second, the rest (the master), and the full DLC 1.2 set's projected wall on
this machine: 67 cases (11 bins x 6 seeds + the EOG) of transient + 600 s on ``os.cpu_count()`` workers at
the factor measured with every core busy (``--parallel``: the same case run by one process per core at once;
else the one-process factor, marked as such).  ``--equivalence``: the three cases of issue 23 (6, 11 and 18 m/s,
seed 1, 600 s after 30 s) through both systems, two processes at a time, and the tables of
``hgrbs_tools.studies.equivalence`` (DEL, damage, means and extremes).

Prints measured numbers only (no assertion: speed targets live here, not in the tests).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))
FULL_CASES = 67                 # 11 bins x 6 seeds + the EOG (hgrbs dlc --full)
FULL_RECORD = 600.0
TARGET_WALL = 30 * 60.0         # [s] issue 23: the full set in half an hour on this machine
SYSTEMS = (("reference", "Drivetrain.ssp"), ("rotor cut", "DrivetrainRotorCut.ssp"))
EQUIVALENCE_WINDS = (6.0, 11.0, 18.0)   # below, near and above rated (11.97 m/s)


def one_case(ssp: str, wind: float, record: float, transient: float) -> dict:
    from hgrbs_tools.loads.dlc import DLCSpec, run_case, system_channels
    spec = DLCSpec(bins=[wind], record=record, transient=transient, extreme=False, ssp=ROOT / "build" / ssp)
    ch = system_channels(spec.ssp)
    case = spec.cases()[0]
    t0 = time.perf_counter()
    r = run_case(case, spec, ch)
    return {"ssp": ssp, "t_end": spec.t_end, "step": spec.step, "wall_run": r["wall_run"],
            "wall": time.perf_counter() - t0, "timing": r["timing"], "timing_io": r.get("timing_io", {})}


def _child(args) -> dict:
    """The case in a fresh process (its own JIT-cache load, as a dask worker), its result as JSON."""
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import bench_dlc as b; "
            f"print('RESULT ' + json.dumps(b.one_case(*{json.dumps(args)})))")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    return p


def _collect(p) -> dict:
    out, _ = p.communicate()
    line = [x for x in out.splitlines() if x.startswith("RESULT ")]
    if p.returncode != 0 or not line:
        raise RuntimeError(f"the benchmark's child failed (rc {p.returncode})")
    return json.loads(line[-1][7:])


def report(name: str, r: dict, busy: dict | None) -> float:
    rtf = r["t_end"] / r["wall_run"]
    print(f"\n{name} ({r['ssp']}, base step {r['step'] * 1e3:g} ms): {r['t_end']:g} s simulated, runner "
          f"{r['wall_run']:.1f} s wall: **{rtf:.2f}x real time** on one free core; the whole case (load, run, "
          f"reduce) {r['wall']:.1f} s")
    print("  | part | doStep [ms a simulated s] | setReal + getReal [ms a simulated s] |")
    print("  |---|---|---|")
    for c, s in r["timing"].items():
        io = r["timing_io"].get(c, 0.0)
        print(f"  | {c} | {1e3 * s / r['t_end']:.1f} | {1e3 * io / r['t_end']:.1f} |")
    rest = r["wall_run"] - sum(r["timing"].values()) - sum(r["timing_io"].values())
    print(f"  | the master (start, transfer, record) | {1e3 * rest / r['t_end']:.1f} | |")
    cores = os.cpu_count() or 1
    if busy is not None:
        rtf_busy = busy["t_end"] / busy["wall_run"]
        how = f"{rtf_busy:.2f}x a case with all {cores} cores busy (measured)"
    else:
        rtf_busy, how = rtf, f"{rtf:.2f}x a case (one free core: the factor with every core busy is lower)"
    wall = FULL_CASES * (FULL_RECORD + 30.0) / (rtf_busy * cores)
    print(f"  full DLC 1.2 set ({FULL_CASES} cases x 630 s on {cores} workers) at {how}: **{wall / 60:.1f} min** "
          f"(target {TARGET_WALL / 60:g} min: {'met' if wall <= TARGET_WALL else 'NOT met'})")
    return rtf_busy


def _zero_step_rows(ref: dict, half: dict, fast: dict, transient: float):
    """Per DEL: the reference at 1 ms and 0.5 ms, its zero-step limit 2 R(h/2) - R(h) (first order), the rotor
    cut, and both differences from the limit."""
    import numpy as np

    from hgrbs_tools.loads.lifetime import damage_equivalent_load as DEL
    from hgrbs_tools.studies import equivalence as E
    dur = float(ref["t"][-1] - transient)
    rows = []
    for name, _u, cr, cf in E.LOADS:
        xs = [np.asarray(d["res"][c])[d["t"] > transient - 1e-9] for d, c in ((ref, cr), (half, cr), (fast, cf))]
        for m in E.DEL_M:
            r1, r2, f = (DEL(x, m, dur) for x in xs)
            lim = 2 * r2 - r1
            d1, df = (r1 / lim - 1, f / lim - 1) if lim != 0 else (float("nan"), float("nan"))
            rows.append((f"{name} DEL m={m:g}", r1, r2, lim, f, d1, df))
    return rows


def equivalence(record: float = FULL_RECORD, transient: float = 30.0, half_step: bool = False) -> int:
    """The three cases through both systems (two processes at a time), and the tables; ``half_step``: the
    reference at 0.5 ms too, and every DEL against the reference's zero-step limit."""
    from concurrent.futures import ProcessPoolExecutor

    from hgrbs_tools.studies import equivalence as E
    jobs = [(v, ssp, None) for v in EQUIVALENCE_WINDS for ssp in (E.REFERENCE, E.FAST)]
    if half_step:
        jobs += [(v, E.REFERENCE, 5e-4) for v in EQUIVALENCE_WINDS]
    with ProcessPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as ex:
        futs = {job: ex.submit(E.run_case, job[1], job[0], 1, transient + record, step=job[2]) for job in jobs}
        res = {(v, ssp): f.result() for (v, ssp, h), f in futs.items() if h is None}
        halves = {v: f.result() for (v, ssp, h), f in futs.items() if h is not None}
    worst = 0.0
    for v in EQUIVALENCE_WINDS:
        ref, fast = res[(v, E.REFERENCE)], res[(v, E.FAST)]
        rows = E.compare(ref, fast, transient)
        print()
        print(E.format_rows(rows, f"{v:g} m/s, seed 1, {record:g} s after {transient:g} s: reference "
                                  f"{(transient + record) / ref['wall']:.2f}x, rotor cut {(transient + record) / fast['wall']:.2f}x "
                                  "real time (two processes at a time)"))
        worst = max(worst, max(abs(d) / E.limit(q) for q, _, _, _, d in rows))
        if v in halves:
            z = _zero_step_rows(ref, halves[v], fast, transient)
            print(f"\nDELs against the reference's zero-step limit 2 R(0.5 ms) - R(1 ms), {v:g} m/s:\n")
            print("| DEL | 1 ms | 0.5 ms | limit | rotor cut | 1 ms - limit | rotor cut - limit |")
            print("|---|---|---|---|---|---|---|")
            for q, r1, r2, lim, f, d1, df in z:
                print(f"| {q} | {r1:.6g} | {r2:.6g} | {lim:.6g} | {f:.6g} | {100 * d1:+.2f} % | {100 * df:+.2f} % |")
            print(f"\nover 1 % of the limit: the 1 ms reference {sum(abs(r[5]) > 0.01 for r in z)}, the rotor cut "
                  f"{sum(abs(r[6]) > 0.01 for r in z)} of {len(z)}")
    print(f"\nthe largest difference relative to its limit: {worst:.2f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wind", type=float, default=14.0, help="mean wind speed [m/s]")
    ap.add_argument("--record", type=float, default=60.0, help="record after the transient [s]")
    ap.add_argument("--transient", type=float, default=30.0, help="start-up transient [s]")
    ap.add_argument("--parallel", action="store_true", help="also run each case on every core at once")
    ap.add_argument("--equivalence", action="store_true", help="the three 600 s cases of issue 23, both systems")
    ap.add_argument("--half-step", action="store_true",
                    help="with --equivalence: the reference at 0.5 ms too, the DELs against its zero-step limit")
    ap.add_argument("--equivalence-record", type=float, default=FULL_RECORD, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.equivalence:
        return equivalence(record=a.equivalence_record, half_step=a.half_step)
    print(f"one DLC 1.2 case at {a.wind:g} m/s (seed 1), {a.transient:g} s transient + {a.record:g} s record, "
          f"{time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores")
    args = lambda ssp: [ssp, a.wind, a.record, a.transient]   # noqa: E731
    factors = {}
    for name, ssp in SYSTEMS:
        alone = _collect(_child(args(ssp)))             # the machine otherwise idle: one process
        busy = None
        if a.parallel:
            ps = [_child(args(ssp)) for _ in range(os.cpu_count() or 1)]
            runs = [_collect(p) for p in ps]
            busy = min(runs, key=lambda r: r["t_end"] / r["wall_run"])
        factors[name] = report(name, alone, busy)
    ref, fast = factors["reference"], factors["rotor cut"]
    print(f"\nrotor cut / reference: {fast / ref:.2f}x faster a case")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
