"""Sweep throughput on dask.distributed with 1 vs 2 workers (target: >= 1.7x on this 2-core machine), and
the wall time of the full speed waterfall (31 speeds x 2.5 s, the set behind Figs. 11-12).

    .venv/bin/python benchmarks/bench_sweep.py                 # throughput, 8 cases x 1.5 s, best of 3
    .venv/bin/python benchmarks/bench_sweep.py --waterfall     # + the 31 x 2.5 s speed waterfall

Both clusters are started and warmed up (one short case per worker: imports, numba cache load) before
the clock starts, so the ratio measures the cases, not the start-up; 1- and 2-worker batches alternate.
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

from hgrbs_tools.studies.sweep import SweepSpec, run_case, run_sweep


def spec_dict(t_end: float) -> dict:
    return {"t_end": t_end, "t_skip": min(0.5, t_end / 2), "dt_out": 1e-4, "fmax": 1000.0, "h": None,
            "signals": ["gear1.x", "gear1.y", "gear1.theta", "gear2.y", "bearing3.x", "mesh.F"], "base": {}}


def batch(client, speeds, t_end: float) -> tuple[float, float]:
    """(wall time of one batch [s], sum of the per-case times in the workers [s])."""
    t0 = time.perf_counter()
    futs = [client.submit(run_case, {"n_in": float(n)}, spec_dict(t_end), pure=False) for n in speeds]
    res = client.gather(futs)
    return time.perf_counter() - t0, float(sum(r["wall"] for r in res))


def throughput(speeds, t_end: float, repeats: int) -> dict:
    """Both clusters up and warm (one short case per worker: imports, numba cache load) before any clock
    starts; the 1- and 2-worker batches then alternate ``repeats`` times, so a burst of load from other jobs
    on the machine hits both alike; the best (shortest) batch of each is reported, with the median."""
    out = {}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as c1, \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c2, \
            Client(c1) as k1, Client(c2) as k2:
        for k, n in ((k1, 1), (k2, 2)):
            wait([k.submit(run_case, {"n_in": 500.0 + i}, spec_dict(0.05), pure=False) for i in range(n)])
        runs = {1: [], 2: []}
        for _ in range(repeats):
            for k, n in ((k1, 1), (k2, 2)):
                runs[n].append(batch(k, speeds, t_end))
        for n, r in runs.items():
            walls = sorted(w for w, _ in r)
            best = min(r)
            out[n] = {"best": best[0], "median": float(np.median(walls)), "case_sum": best[1]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=1.5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--waterfall", action="store_true", help="also time the 31 x 2.5 s speed waterfall")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}")
    speeds = np.linspace(300.0, 900.0, args.cases)
    r = throughput(speeds, args.t_end, args.repeats)
    sim = args.cases * args.t_end
    print(f"{args.cases} cases x {args.t_end:g} s simulated, best of {args.repeats} alternating batches:")
    for n in (1, 2):
        print(f"  {n} worker{'s' if n > 1 else ' '}: {r[n]['best']:7.2f} s wall (median {r[n]['median']:.2f} s; "
              f"{sim / r[n]['best']:5.2f} s simulated per s; case time sum {r[n]['case_sum']:.2f} s)")
    print(f"  speed-up 2 vs 1 workers: {r[1]['best'] / r[2]['best']:.2f}x best, "
          f"{r[1]['median'] / r[2]['median']:.2f}x median   (target >= 1.7x)")
    print(f"  per-case slow-down with 2 workers busy: {r[2]['case_sum'] / r[1]['case_sum']:.2f}x "
          "(1.0 on two idle cores)")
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
