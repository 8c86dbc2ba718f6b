"""Speed of the model package, measured side by side in one run (one core).

    python benchmarks/bench_model.py [--quick]

Prints: ns per right-hand-side evaluation of the compiled kernel and of the numpy reference (and their ratio);
the convergence study that picks the default RK4 step (mesh force and bearing-load peak-to-peak within 1 % of a
run at a quarter of the step, at 500 and 700 r/min); the real-time factor of 2 s of the reference case at that
step; JIT compile time on a cold cache and load time on a warm one (fresh processes).
Timings are the best of several repeats: the machine is shared.
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from hgrbs import GearStage, Parameters, SolverSettings
from hgrbs.dofs import BEARING_LOAD_NAMES, N_DOF
from hgrbs.reference import rhs_ref


def best(fn, repeats=5):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts)


def rhs_loop():
    """loop(n, y, P, u): n right-hand-side evaluations at y in one compiled loop, the cage and mesh angles
    moving as in a run (the kernel's cost of one evaluation; bench_kernel.py times it too)."""
    from numba import njit
    from hgrbs.kernel import JIT, rhs_into

    @njit(**{**JIT, "cache": False})
    def loop(n, y, P, u):
        dy = np.empty_like(y)
        f = np.empty(N_DOF)
        fb = np.empty(12)
        yy = y.copy()
        acc = 0.0
        for i in range(n):
            yy[-1] = y[-1] + 1e-3 * i          # the cage and mesh angles move, as in a run
            rhs_into(0.1, yy, P, u, dy, f, fb)
            acc += dy[30]
        return acc
    return loop


def bench_rhs():
    m = GearStage()
    st = m.static_equilibrium()
    u = m.inputs()
    y = st.y.copy()
    y[N_DOF:2 * N_DOF] += 1e-3
    loop = rhs_loop()
    loop(10, y, m.P, u)
    n = 200_000
    t_kernel = best(lambda: loop(n, y, m.P, u)) / n
    t_call = best(lambda: [m.rhs(0.1, y, u) for _ in range(20_000)]) / 20_000
    n_ref = 300
    t_ref = best(lambda: [rhs_ref(m.params, 0.1, y, u) for _ in range(n_ref)], 3) / n_ref
    print("== right-hand side, one evaluation ==")
    print(f"compiled kernel (in a compiled loop): {t_kernel * 1e9:9.0f} ns")
    print(f"compiled kernel called from Python:   {t_call * 1e9:9.0f} ns")
    print(f"numpy reference:                      {t_ref * 1e9:9.0f} ns")
    print(f"ratio numpy / kernel:                 {t_ref / t_kernel:9.0f} x   (target >= 1000 x)")
    return t_kernel


def pp(h, n_in, T):
    m = GearStage(Parameters({"n_in": n_in}), SolverSettings(h=h))
    w = m.simulate(T, 1e-4).window(0.5)
    return {k: np.ptp(w[k]) for k in ("mesh.F",) + BEARING_LOAD_NAMES}


def bench_convergence(T):
    print("\n== convergence study: RK4 step (peak-to-peak vs a run at h/4, after 0.5 s) ==")
    chosen = None
    for h in (8e-5, 5e-5, 4e-5, 2e-5, 1e-5):
        devs = []
        for n_in in (500.0, 700.0):
            a, b = pp(h, n_in, T), pp(h / 4, n_in, T)
            devs.append(max(abs(a[k] - b[k]) / b[k] for k in a))
        ok = max(devs) <= 0.01
        print(f"h = {h:7.1e} s: largest p-p deviation {devs[0]:.2e} (500 r/min), {devs[1]:.2e} (700 r/min)"
              f"  {'pass' if ok else 'FAIL'}")
    print("default: solver.h = 0, the automatic step (below)")
    return chosen


def bench_auto_step(T):
    """The automatic step (solver.h = 0) per speed and its 1 % check against a quarter-step run; the cost of
    the interval statistics side by side with the plain loop."""
    from hgrbs.integrators import GEAR_STAGE, rk4_run
    from hgrbs.statistics import N_STAT
    print("\n== automatic step (solver.h = 0): min(0.6 h_stab, T_mesh/10, 1/(6 f_mesh_mode)), 1e-4 s / k ==")
    m0 = GearStage()
    print(f"h_stab = {m0.stability_limit():.4g} s (fastest mode {m0._f_max:.0f} Hz), mesh mode "
          f"{m0._f_mesh_mode:.0f} Hz")
    for n_in in (300.0, 500.0, 700.0, 1500.0, 3000.0):
        p = Parameters({"n_in": n_in})
        h = GearStage(p).step_size()
        a, b = pp(h, n_in, T), pp(h / 4, n_in, T)
        dev = max(abs(a[k] - b[k]) / b[k] for k in a)
        print(f"{n_in:6.0f} r/min: h = {h:.4g} s ({1e-3 / h:.0f} steps per 1 ms), largest p-p deviation vs h/4 "
              f"{dev:.2e}  {'pass' if dev <= 0.01 else 'FAIL'}")
    st = m0.static_equilibrium()
    u = m0.inputs()
    s = np.empty(N_STAT)
    tr = np.empty((0, 1))

    def once(want):
        t = time.perf_counter()
        rk4_run(GEAR_STAGE, st.y, 0.0, 0.1, 5e-5, m0.P, u, s, want, 0.0, 0.0, tr)
        return time.perf_counter() - t
    once(False), once(True)
    runs = [(once(False), once(True)) for _ in range(15)]
    a, b = min(r[0] for r in runs) / 2000, min(r[1] for r in runs) / 2000
    print(f"RK4 step {a * 1e9:.0f} ns, with interval statistics {b * 1e9:.0f} ns ({(b / a - 1) * 100:+.1f} %, "
          "target <= 10 %)")


def bench_realtime():
    from hgrbs.integrators import GEAR_STAGE, rk4_advance
    print("\n== real-time factor, 2 s of the reference case ==")
    for h in (2e-5, 5e-5):             # the former default and the automatic step at 500 r/min
        m = GearStage(solver=SolverSettings(h=h))
        st = m.static_equilibrium()
        u = m.inputs()
        rk4_advance(GEAR_STAGE, st.y, 0.0, 1e-3, h, m.P, u)
        t1 = best(lambda: rk4_advance(GEAR_STAGE, st.y, 0.0, 2.0, h, m.P, u), 3)
        t2 = best(lambda: m.simulate(2.0, 1e-4), 2)
        print(f"RK4 h = {h:g} s: one advance call {2.0 / t1:6.1f} x real time; "
              f"simulate() recording every output each 1e-4 s {2.0 / t2:6.1f} x real time")
    # what the FMU's doStep runs: 2000 communication steps of 1 ms (automatic step, statistics, outputs)
    m, st, u, out, stats = _do_step_setup()

    def comm(n):
        y = st.y.copy()
        for k in range(n):
            m.communication_step(y, k * 1e-3, (k + 1) * 1e-3, u, out, stats)
    comm(5)
    t3 = best(lambda: comm(2000), 3)
    print(f"communication_step (the FMU's doStep), 1 ms, automatic step h = {m.step_size(u):g} s, statistics and "
          f"outputs: {t3 / 2000 * 1e6:.1f} us per step, {2.0 / t3:6.1f} x real time")


def _do_step_setup():
    """The reference stage as the FMU's doStep runs it: model, static state, inputs, output and statistics
    arrays (the stability limit computed, as at exitInitializationMode)."""
    from hgrbs.statistics import N_STAT
    m = GearStage()
    st = m.static_equilibrium()
    m.stability_limit(st)
    u = m.inputs()
    return m, st, u, np.empty(len(m.outputs(0.0, st.y, u))), np.empty(N_STAT)


def bench_life(rounds: int = 5):
    """The online damage (life_online, ISO 281 + ball loads + ISO 6336 at every internal step) against the
    same doStep without it, interleaved rounds side by side (beside the statistics' figure above)."""
    from hgrbs.life_online import N_LACC
    print("\n== online damage: the FMU's doStep (1 ms) with and without the damage sums ==")
    m, st, u, out, stats = _do_step_setup()
    acc = np.zeros(N_LACC)

    def comm(n, life):
        y = st.y.copy()
        for k in range(n):
            m.communication_step(y, k * 1e-3, (k + 1) * 1e-3, u, out, stats, life=life)
    comm(5, None)
    comm(5, acc)
    a = b = math.inf
    for _ in range(rounds):
        a = min(a, best(lambda: comm(500, None), 1))
        b = min(b, best(lambda: comm(500, acc), 1))
    print(f"doStep {a / 500 * 1e6:.2f} us, with the damage sums {b / 500 * 1e6:.2f} us "
          f"({(b / a - 1) * 100:+.1f} %, target <= +5 %)")


def bench_jit():
    print("\n== JIT: cold cache compile, warm cache load (fresh processes) ==")
    code = ("import time; t=time.perf_counter(); from hgrbs import GearStage; m=GearStage(); "
            "st=m.static_equilibrium(); m.advance(st.y,0.0,1e-3); print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        # numba caches next to the source unless NUMBA_CACHE_DIR is set: this points it at an empty folder
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout.split()[-1])
        warm = min(float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                        check=True).stdout.split()[-1]) for _ in range(3))
    print(f"import + static equilibrium + first step, cold cache: {cold:6.2f} s")
    print(f"same, warm cache:                                     {warm:6.2f} s   (target <= 1 s)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter convergence runs")
    args = ap.parse_args()
    bench_rhs()
    bench_convergence(1.0 if args.quick else 2.0)
    bench_auto_step(1.0)
    bench_realtime()
    bench_life()
    bench_jit()


if __name__ == "__main__":
    main()
