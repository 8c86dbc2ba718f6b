"""The gear-stage FMU against its own kernel, side by side in ONE run (one core; issue 23).

    .venv/bin/python benchmarks/bench_kernel.py [--rounds 9]      # ~1-2 min, needs build/HelicalGearStage.fmu

The reference case (GearStage's defaults, 500 r/min, the automatic internal step h) timed layer by layer, each
layer interleaved with the others in every round, best of ``--rounds``:

1. the kernel: one right-hand-side evaluation in a compiled loop (the cage and mesh angles moving), times the
   evaluations a 1 ms doStep needs (4 a RK4 step, one more for the statistics' last sample and one for the
   outputs at t_end): **the kernel's cost of a doStep**;
2. the best-known kernel run: RK4 at the same h in one compiled call over 2 s (``rk4_advance``: no statistics,
   no damage sums, no per-step call): its real-time factor;
3. the layers of the FMU's doStep at 1 ms: RK4 alone per 1 ms call, with the interval statistics, the
   compiled communication step (statistics, outputs, online damage off / on), the physics package's
   ``communication_step`` (what the slave calls), the built FMU's fmi2DoStep through ctypes (the slave, the
   pythonfmu wrapper), and fmpy's ``simulate_fmu`` recording the 37 outputs of the speed target;
4. the ratios issue 23 names: the in-process doStep against the kernel's cost (target <= 1.2) and the FMU
   through fmpy against the best-known kernel run (target >= 0.9), at 1 ms and at the DLC system's 10 ms.
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))

from bench_model import rhs_loop  # noqa: E402  (this folder is the script's: on the path)
from hgrbs import GearStage, OUTPUT_NAMES  # noqa: E402
from hgrbs.integrators import (GEAR_STAGE, RK4_A, RK4_B, RK4_C, erk_fixed_run, rk4_advance,  # noqa: E402
                               rk4_communication_step, rk4_communication_step_life)
from hgrbs.life_online import N_LACC  # noqa: E402
from hgrbs.statistics import N_STAT  # noqa: E402

T_KERNEL = 2.0          # [s] simulated by the best-known kernel run
T_OFF = 1.0             # [s] the doSteps are timed from here, after the clean-start ramp (solver.ramp 0.2 s): its
                        # steps make one more evaluation each, and a long run spends its time after it
SLAVE_CALL = "communication_step, life on (the slave's call)"
EXTRA_EVALS = 2         # a doStep's evaluations besides RK4's four a step: the last sample's, the outputs'


def fmu_instance(fmu: Path, tmp: str, name: str):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(fmu))
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=f"{tmp}/{name}"),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--fmu", type=Path, default=ROOT / "build" / "HelicalGearStage.fmu")
    a = ap.parse_args(argv)
    if not a.fmu.is_file():
        raise SystemExit(f"{a.fmu} is missing: run build_fmu.py first")

    m = GearStage()
    st = m.static_equilibrium()
    m.stability_limit(st)
    u = m.inputs()
    h = m.step_size(u)
    cap = m.step_cap(u)
    y0 = st.y.copy()
    out = np.empty(len(m.outputs(0.0, y0, u)))
    stats, sbuf = np.empty(N_STAT), np.empty(N_STAT)
    LP, E, tr = m.life_pack, np.empty(0), np.empty((0, 1))
    acc = np.zeros(N_LACC)
    H = 1e-3
    K = 200                                   # doSteps of 1 ms a timing
    n_rk = round(H / h)
    evals = 4 * n_rk + EXTRA_EVALS
    loop = rhs_loop()
    N_RHS = 50_000

    def t_rhs():
        t = time.perf_counter()
        loop(N_RHS, y0, m.P, u)
        return (time.perf_counter() - t) / N_RHS

    def t_kernel_run():
        t = time.perf_counter()
        rk4_advance(GEAR_STAGE, y0, 0.0, T_KERNEL, h, m.P, u)
        return time.perf_counter() - t

    def per_step(fn):
        def run():
            y = y0.copy()
            t = time.perf_counter()
            for k in range(K):
                fn(y, T_OFF + k * H, T_OFF + (k + 1) * H)
            return (time.perf_counter() - t) / K
        return run

    def rk4_only(y, t0, t1):
        rk4_advance(GEAR_STAGE, y, t0, t1, h, m.P, u)

    def rk4_stats(y, t0, t1):
        erk_fixed_run(GEAR_STAGE, y, t0, t1, h, RK4_A, RK4_B, RK4_C, m.P, u, sbuf, True, 0.0, 0.0, tr, E, E)

    def comm_off(y, t0, t1):
        rk4_communication_step(GEAR_STAGE, y, t0, t1, 0.0, cap, m.P, u, out, stats, sbuf, 0.0, 0.0)

    def comm_on(y, t0, t1):
        rk4_communication_step_life(GEAR_STAGE, y, t0, t1, 0.0, cap, m.P, u, out, stats, sbuf, 0.0, 0.0, LP, acc)

    def method_off(y, t0, t1):
        m.communication_step(y, t0, t1, u, out, stats)

    def method_on(y, t0, t1):
        m.communication_step(y, t0, t1, u, out, stats, life=acc)

    tmp = tempfile.mkdtemp(prefix="hgrbs_bench_kernel_")
    try:
        fmus = {dt: fmu_instance(a.fmu, tmp, f"k{round(dt * 1e3)}") for dt in (1e-3, 1e-2)}
        clock = {dt: 0.0 for dt in fmus}    # the warm-up call below steps them past the ramp

        def fmu_step(dt, n):
            f = fmus[dt]
            do, comp = f.fmi2DoStep, f.component

            def run():
                t = clock[dt]
                t0 = time.perf_counter()
                for _ in range(n):
                    if do(comp, t, dt, 1) != 0:
                        raise RuntimeError("fmi2DoStep failed")
                    t += dt
                clock[dt] = t
                return (time.perf_counter() - t0) / n
            return run

        def simulate():
            from fmpy import simulate_fmu
            t0 = time.perf_counter()
            r = simulate_fmu(str(a.fmu), stop_time=2.0, output_interval=H, output=list(OUTPUT_NAMES[:37]))
            wall = time.perf_counter() - t0
            assert np.all(np.isfinite(r["mesh.F"]))
            return wall / 2000          # the start (extract, instantiate, static solve) included, as a user sees it

        layers = {
            "rhs": t_rhs, "kernel run": t_kernel_run,
            "RK4 alone, a 1 ms call": per_step(rk4_only),
            "RK4 + statistics": per_step(rk4_stats),
            "compiled doStep, life off": per_step(comm_off),
            "compiled doStep, life on": per_step(comm_on),
            "communication_step, life off": per_step(method_off),
            SLAVE_CALL: per_step(method_on),
            "FMU fmi2DoStep via ctypes, 1 ms": fmu_step(1e-3, K),
            "FMU fmi2DoStep via ctypes, 10 ms": fmu_step(1e-2, K // 10),
            "FMU simulate_fmu, 1 ms, 37 outputs": simulate,
        }
        for fn in layers.values():            # compiled, warm
            fn()
        best = {k: math.inf for k in layers}
        for _ in range(a.rounds):
            for k, fn in layers.items():
                best[k] = min(best[k], fn())
        for f in fmus.values():
            f.terminate()
            f.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    us = 1e6
    kernel_cost = evals * best["rhs"]
    rtf_kernel = T_KERNEL / best["kernel run"]
    print(f"== the gear-stage FMU against its kernel: GearStage defaults, h = {h:g} s, 1 ms doStep = {n_rk} RK4 "
          f"steps, best of {a.rounds} interleaved rounds ==")
    print(f"one right-hand side (compiled loop): {best['rhs'] * 1e9:.0f} ns; the kernel's cost of a 1 ms doStep "
          f"({evals} evaluations): {kernel_cost * us:.2f} us")
    per_ms = best["kernel run"] * H / T_KERNEL
    print(f"best-known kernel run (rk4_advance, one call, {T_KERNEL:g} s): {per_ms * us:.2f} us a simulated ms, "
          f"{rtf_kernel:.1f}x real time")
    print(f"\n{'layer (a 1 ms doStep unless said)':<50}{'us':>9}{'/ kernel cost':>15}{'x real time':>13}"
          f"{'/ kernel run':>14}")
    for k in list(layers)[2:]:
        v = best[k]
        sim = 1e-2 if "10 ms" in k else H
        cost = kernel_cost * sim / H
        rtf = sim / v
        print(f"{k:<50}{v * us:9.2f}{v / cost:15.3f}{rtf:13.1f}{rtf / rtf_kernel:14.3f}")
    print(f"\nissue 23: the in-process doStep (the slave's call, life on) / the kernel's cost = "
          f"{best[SLAVE_CALL] / kernel_cost:.3f} (target <= 1.2); "
          f"the FMU through fmpy at 1 ms / the best-known kernel run = "
          f"{H / best['FMU fmi2DoStep via ctypes, 1 ms'] / rtf_kernel:.3f} raw doStep, "
          f"{H / best['FMU simulate_fmu, 1 ms, 37 outputs'] / rtf_kernel:.3f} simulate_fmu (target >= 0.9); "
          f"at 10 ms {1e-2 / best['FMU fmi2DoStep via ctypes, 10 ms'] / rtf_kernel:.3f} raw doStep")
    return 0


if __name__ == "__main__":
    sys.exit(main())
