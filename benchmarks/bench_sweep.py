"""Sweep throughput on dask.distributed with 1 vs 2 workers (target: >= 1.7x on this 2-core machine), and
the wall time of the full speed waterfall (31 speeds x 2.5 s, the set behind Figs. 11-12).

    .venv/bin/python benchmarks/bench_sweep.py                 # throughput, 8 cases x 1.0 s
    .venv/bin/python benchmarks/bench_sweep.py --waterfall     # + the 31 x 2.5 s speed waterfall

Each cluster is started and warmed up (one short case per worker: imports, numba cache load, static
equilibrium code paths) before the clock starts, so the ratio measures the cases, not the start-up.
Prints measured numbers only; asserts nothing (speed targets live here, not in timed tests).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster, wait

from hgrbs.sweep import SweepSpec, run_case, run_sweep


def spec_dict(t_end: float) -> dict:
    return {"t_end": t_end, "t_skip": min(0.5, t_end / 2), "dt_out": 1e-4, "fmax": 1000.0, "h": None,
            "signals": ["gear1.x", "gear1.y", "gear1.theta", "gear2.y", "bearing3.x", "mesh.F"], "base": {}}


def throughput(n_workers: int, speeds, t_end: float) -> tuple[float, float]:
    """(wall time of the batch [s], sum of the per-case times in the workers [s])."""
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cl, \
            Client(cl) as client:
        warm = [client.submit(run_case, {"n_in": 500.0 + k}, spec_dict(0.05), pure=False) for k in range(n_workers)]
        wait(warm)
        t0 = time.perf_counter()
        futs = [client.submit(run_case, {"n_in": float(n)}, spec_dict(t_end), pure=False) for n in speeds]
        res = client.gather(futs)
        return time.perf_counter() - t0, float(sum(r["wall"] for r in res))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--waterfall", action="store_true", help="also time the 31 x 2.5 s speed waterfall")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}")
    speeds = np.linspace(300.0, 900.0, args.cases)
    t1, s1 = throughput(1, speeds, args.t_end)
    t2, s2 = throughput(2, speeds, args.t_end)
    sim = args.cases * args.t_end
    print(f"{args.cases} cases x {args.t_end:g} s simulated:")
    print(f"  1 worker : {t1:7.2f} s wall  ({sim / t1:5.2f} s simulated per s; case time sum {s1:.2f} s)")
    print(f"  2 workers: {t2:7.2f} s wall  ({sim / t2:5.2f} s simulated per s; case time sum {s2:.2f} s)")
    print(f"  speed-up 2 vs 1 workers: {t1 / t2:.2f}x   (target >= 1.7x)")
    if args.waterfall:
        with tempfile.TemporaryDirectory() as d:
            spec = SweepSpec({"n_in": list(np.arange(300.0, 901.0, 20.0))}, t_end=2.5, t_skip=0.5, fmax=1600.0)
            t0 = time.perf_counter()
            ds = run_sweep(spec, Path(d) / "speed.nc", n_workers=2, progress=False)
            tw = time.perf_counter() - t0
            print(f"speed waterfall 31 speeds x 2.5 s on 2 workers (cluster start-up included): {tw:.1f} s wall, "
                  f"case time sum {float(np.nansum(ds['wall_time'].values)):.1f} s, {int(ds.attrs['failed'])} failed")
    print(f"load average after: {os.getloadavg()[0]:.2f} (other jobs on the machine lower the 2-worker ratio)")


if __name__ == "__main__":
    main()
