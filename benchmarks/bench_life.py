"""The online damage sums' price on the FMU's doStep, side by side in ONE run (one core).

    PYTHONPATH=fmu_src python benchmarks/bench_life.py [--rounds 7] [--steps 500]

For the base ``GearStage`` and the drivetrain variant ``GearStageDrivetrain`` (the FMU's in-process
``communication_step`` at 1 ms, the automatic RK4 step, statistics and outputs), the cost of one doStep with
``life.online = 0`` (life=None) and ``= 1`` (the damage sums carried on), and their ratio (issue 23's target
<= 1.05).  The two are timed in interleaved rounds of ``--steps`` doSteps each, best of ``--rounds``: the
machine is shared, the best round is the least disturbed one.

Then the quadrature error of the sparse damage sums (life_online.SPARSE_EVERY: the ball-load and ISO 6336
sums take every N-th internal step): one run of a fluctuating case (the base stage, input torque and speed
held over each 1 ms communication step and following a turbulence-like series: Kaimal-like spectrum 0.02-5 Hz,
torque +-15 % rms, speed +-3 % rms) recorded at every internal step, and ``life.history_damage`` of all of
its samples against that of every N-th one (the samples the online sums take), for several N.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from hgrbs import GearStage, GearStageDrivetrain
from hgrbs.life_online import N_LACC
from hgrbs.statistics import N_STAT

H = 1e-3
T_OFF = 1.0      # [s] the in-process doSteps are timed from here, after the clean-start ramp (solver.ramp 0.2 s), as
                 # a long run spends its time: a ramped step makes one more evaluation a sample (a cheaper ratio)


def _base():
    m = GearStage()
    st = m.static_equilibrium()
    m.stability_limit(st)
    u = m.inputs()
    return m, st.y.copy(), u, np.empty(len(m.outputs(0.0, st.y, u))), m.step_size(u)


def _drivetrain():
    m = GearStageDrivetrain()
    u = m.inputs()
    y0 = m.start(None, u)
    m.check_step(u)
    return m, y0, u, np.empty(len(m.outputs(0.0, y0, u))), m.step_size(y0, u)


def measure(setup, rounds: int, steps: int):
    m, y0, u, out, h = setup()
    stats = np.empty(N_STAT)
    acc = np.zeros(N_LACC)

    def run(life):
        y = y0.copy()
        t = time.perf_counter()
        for k in range(steps):
            m.communication_step(y, T_OFF + k * H, T_OFF + (k + 1) * H, u, out, stats, life=life)
        return time.perf_counter() - t
    run(None)
    run(acc)                                      # compiled and warm
    off = on = math.inf
    for _ in range(rounds):
        off = min(off, run(None))
        acc[:] = 0.0
        on = min(on, run(acc))
    return off / steps * 1e6, on / steps * 1e6, h, acc


def turbulent_record(T: float, seed: int = 3, n0: float = 500.0, T0: float = 15000.0):
    """The base stage run through T seconds of a turbulence-like input (held over each 1 ms), recorded at the
    end of every internal step: (times, outputs, speed of each sample's interval [rpm], Parameters)."""
    from hgrbs import Parameters
    from hgrbs.dofs import OUTPUT_NAMES
    p = Parameters({"n_in": n0, "T_in": T0})
    m = GearStage(p)
    rng = np.random.default_rng(seed)
    f = np.geomspace(0.02, 5.0, 60)
    amp = f ** (-5 / 6) * np.sqrt(np.gradient(f))          # a -5/3 power spectrum
    ph = rng.uniform(0, 2 * np.pi, (2, f.size))
    tk = np.arange(0.0, T, H)
    s = np.array([np.sin(2 * np.pi * tk[:, None] * f + ph[i]) @ amp for i in range(2)])
    s /= s.std(axis=1, keepdims=True)
    Tin = T0 * (1 + 0.15 * s[0])
    nin = n0 * (1 + 0.03 * s[1])
    u = m.inputs()
    st = m.static_equilibrium(u)
    y = st.y.copy()
    m.stability_limit(st)
    h = m.step_size(u)
    per = int(round(H / h))
    out = np.empty(len(OUTPUT_NAMES))
    stats = np.empty(N_STAT)
    rows = [m.outputs(0.0, y, u)]
    ts = [0.0]
    ns = [nin[0]]
    for k in range(tk.size):
        uk = m.inputs(T_in=Tin[k], n_in=nin[k])
        for i in range(per):
            t0 = k * H + i * h
            m.communication_step(y, t0, t0 + h, uk, out, stats)
            rows.append(out.copy())
            ts.append(t0 + h)
            ns.append(nin[k])
    return np.array(ts), np.array(rows), np.array(ns), p


def quadrature(T: float, n0: float = 500.0, strides=(3, 7, 11, 14)):
    """history_damage of every N-th sample (N = SPARSE_EVERY: the online sums' samples, life_online.sparse_steps)
    against that of every sample, on one recording."""
    from hgrbs import life
    from hgrbs.dofs import OUTPUT_NAMES
    from hgrbs.life_online import SPARSE_EVERY, sparse_steps
    t, rec, n, p = turbulent_record(T, n0=n0)
    sig = {x: rec[:, i] for i, x in enumerate(OUTPUT_NAMES)}
    # history_damage takes each interval's speed from its start sample; n[i] is the speed held over the step
    # that ends at sample i (the online sums' speed of sample i): the interval (i - 1, i] gets n[i]
    ref = life.history_damage(p, t, sig, np.append(n[1:], n[-1]))
    print(f"\n== sparse damage sums against every internal step: {T:g} s at {n0:g} r/min mean, turbulence-like "
          f"input ({t.size - 1} internal steps, mesh period {60 / (n0 * p['gear1.teeth']) / (t[1] - t[0]):.2f} steps) ==")
    keys = [(f"bearing{j}", d) for d in ("damage", "damage_balls") for j in range(1, 5)] + [(f"gear{k}", d) for k in (1, 2)
                                                                   for d in ("damage_F", "damage_H")]
    print(f"{'rule':>19} " + " ".join(f"{c[0] + c[-1] + '.' + d:>16}" for c, d in keys) + "  max|rel err|")
    worst = {}
    rules = [(f"every {N}th" + (" (online)" if N == SPARSE_EVERY else ""),
              np.concatenate([[0], np.arange(N, t.size, N)] if N != SPARSE_EVERY else [[0], sparse_steps(t.size - 1)]))
             for N in strides]
    for name, ix in rules:
        # the interval closed by a sparse sample: the online sums take the sample's own (held) speed
        nn = np.append(n[ix[1:]], n[ix[-1]])
        d = life.history_damage(p, t[ix], {x: v[ix] for x, v in sig.items()}, nn)
        e = [d[c][k] / ref[c][k] - 1 for c, k in keys]
        worst[name] = max(abs(x) for x in e)
        print(f"{name:>19} " + " ".join(f"{x:16.2e}" for x in e) + f"  {worst[name]:.2e}")
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--quadrature", type=float, default=10.0, help="seconds of the fluctuating case (0: none)")
    a = ap.parse_args()
    print(f"== doStep at {H * 1e3:g} ms: life.online = 0 vs 1 (best of {a.rounds} interleaved rounds of "
          f"{a.steps} doSteps) ==")
    print(f"{'model':<22} {'h [s]':>9} {'online=0 [us]':>14} {'online=1 [us]':>14} {'ratio':>7}")
    for name, setup in (("GearStage", _base), ("GearStageDrivetrain", _drivetrain)):
        off, on, h, acc = measure(setup, a.rounds, a.steps)
        assert np.all(np.isfinite(acc)), "online damage not finite"
        print(f"{name:<22} {h:9.3g} {off:14.2f} {on:14.2f} {on / off:7.3f}   (target <= 1.05)")
    from pathlib import Path
    fmu = Path(__file__).resolve().parents[1] / "build" / "HelicalGearStageDrivetrain.fmu"
    if fmu.is_file():
        print(f"\n== the built {fmu.name}, doStep through fmpy's raw call (interleaved, best of 7) ==")
        for dt in (1e-3, 2e-3):
            off, on = fmu_dostep(fmu, steps=int(round(2.0 / dt)), dt=dt)
            print(f"  {dt * 1e3:g} ms: online=0 {off:.2f} us, online=1 {on:.2f} us, ratio {on / off:.3f} "
                  "(target <= 1.05)")
    if a.quadrature > 0:
        quadrature(a.quadrature)
        # 571.4 r/min: the mesh period is 21 internal steps, three times a stride of 7 (a lock of its 3rd harmonic)
        quadrature(a.quadrature, n0=60 / (100 * 21 * 5e-5))



def fmu_dostep(fmu_path, steps: int = 2000, rounds: int = 7, dt: float = 2e-3):
    """The built FMU's doStep through fmpy's raw call (what a host pays), life.online = 0 and 1 in two instances
    stepped in interleaved rounds, at the DLC system's 2 ms and at 1 ms: the price of the online sums on the
    FMU's doStep as a host sees it."""
    import shutil
    import tempfile
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    tmp = tempfile.mkdtemp()
    try:
        insts = []
        for k, online in enumerate((0, 1)):
            d = extract(str(fmu_path), unzipdir=f"{tmp}/{k}")
            f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"life{online}")
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            f.setInteger([vr["life.online"]], [online])
            f.enterInitializationMode()
            f.exitInitializationMode()
            insts.append([f, 0.0, 1e9])
        do = [f.fmi2DoStep for f, *_ in insts]
        for _ in range(rounds):
            for i, (f, t, best) in enumerate(insts):
                h = f.component
                t0 = time.perf_counter()
                for _k in range(steps):
                    do[i](h, t, dt, 1)
                    t += dt
                insts[i][1] = t
                insts[i][2] = min(best, (time.perf_counter() - t0) / steps)
        off, on = insts[0][2], insts[1][2]
        for f, *_ in insts:
            f.terminate()
            f.freeInstance()
        return off * 1e6, on * 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
