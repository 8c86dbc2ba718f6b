"""The cost of one design load case (``hgrbs dlc``): one DLC 1.2 case of Drivetrain.ssp through the SSP runner at
a 1 ms step, in this process (no dask), its real-time factor (simulated / wall of the runner's run: start,
transient, record) and the wall time in each component's doStep, then the reduction to the file's row.

    .venv/bin/python benchmarks/bench_dlc.py [--wind 14] [--record 60] [--transient 30]

Prints measured numbers only (no assertion: speed targets live here, not in the tests).  A worker of a
LocalCluster runs the same function; with every core busy the factor per case is what this prints divided by
the machine's contention.
"""
from __future__ import annotations

import argparse
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--wind", type=float, default=14.0, help="mean wind speed [m/s]")
    ap.add_argument("--record", type=float, default=60.0, help="record after the transient [s]")
    ap.add_argument("--transient", type=float, default=30.0, help="start-up transient [s]")
    a = ap.parse_args(argv)
    from hgrbs_tools.loads.dlc import DLCSpec, run_case, system_channels
    spec = DLCSpec(bins=[a.wind], record=a.record, transient=a.transient, extreme=False)
    ch = system_channels(spec.ssp)
    case = spec.cases()[0]
    t0 = time.perf_counter()
    r = run_case(case, spec, ch)
    wall = time.perf_counter() - t0
    print(f"case {case.name}: {spec.t_end:g} s simulated ({spec.transient:g} s transient + {spec.record:g} s record) "
          f"at {spec.step * 1e3:g} ms")
    print(f"  runner run {r['wall_run']:.1f} s wall: {spec.t_end / r['wall_run']:.2f}x real time; the whole case "
          f"(ssv, load, run, reduce) {wall:.1f} s")
    steps = spec.t_end / spec.step
    for name, s in r["timing"].items():
        print(f"  {name:10s} doStep {s:7.2f} s  ({s / steps * 1e6:6.1f} us a step, {100 * s / r['wall_run']:4.1f} %)")
    rest = r["wall_run"] - sum(r["timing"].values())
    print(f"  {'the rest':10s}        {rest:7.2f} s  (start, get/set, exchange, record; {100 * rest / r['wall_run']:4.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
