"""Stability of the cut at the compliant low-speed shaft for each way a host evaluates its shaft damper, and what a
forgotten ``n_0`` does (docs/coupling.md records the tables this prints).

The host is the project's own drivetrain (hgrbs.turbine: Wind, Rotor with its shaft, Generator) around the
22-DOF drivetrain variant (hgrbs.GearStageDrivetrain, the same ``communication_step`` the FMU's doStep calls),
exchanged as the SSP runner and libcosim do (fixed-step Jacobi: every part steps from the same inputs, then
every output is handed over).  The three ways a host can evaluate its damper:

  a  speed, previous: the rotor's shaft torque after a step is computed with the n_in it stepped with (the
     runner's order: read every output, then set every input), the twist integrated from n_in
  b  speed, just read: the same, but the torque handed to the stage is computed with the n_in just read
  c  angle: the spring on the angle difference (rotor angle - phi_in / ratio_up, re-anchored at every step),
     the damper on the interval-mean speed omega_in_mean, both just read (Rotor shaft_coupling = 1)
  d  angle, point speed: as c, with the stage's point speed omega_in connected to the rotor's omega_in_mean
     input (the spring still on the angle difference; the damper and the extrapolation within the step on the
     speed at the step's start)
  c', d'  as c, d, the torque computed with the values the rotor stepped with (the order of the SSP runner and
     libcosim: set every input, step, read every output): what ssp/Drivetrain runs

The case is docs/ssp.md's sweep: 11 m/s steady wind, the rotor started 1 % fast (the stage at the undisturbed
speed), 2 s; the figure is the peak-to-peak of the shaft's twist rate (ratio_up n_rotor - n_in) in the last
0.5 s over the first 0.5 s (< 1: decays), or the time at which a state stopped being finite.

    .venv/bin/python benchmarks/bench_coupling.py            # both tables (~2-4 min on a loaded 2-core machine)
    .venv/bin/python benchmarks/bench_coupling.py --quick    # the 1 ms column only
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu_src"))

from hgrbs import GearStageDrivetrain, Parameters, SolverSettings  # noqa: E402
from hgrbs import turbine as tb  # noqa: E402
from hgrbs.dofs import DRIVETRAIN_OUTPUT as O, N_OUTPUT_DRIVETRAIN  # noqa: E402
from hgrbs.model import IntegrationError  # noqa: E402
from hgrbs.statistics import N_STAT  # noqa: E402

from hgrbs.units import RPM  # noqa: E402
V = 11.0
N_R = 8.1 * V / 35.0 / RPM          # the rotor at lambda_opt of 11 m/s (ssp/Drivetrain's start), 24.31 rpm
MODES = ("a", "b", "c", "d", "c'", "d'")
PREVIOUS = ("a", "c'", "d'")


def run(J: float, H: float, mode: str, T: float = 2.0, disturb: float = 1.01, n_0: float | None = None,
        record: bool = False):
    """One run; returns (figure, t_fail, record dict or None).  n_0: the stage's start speed (default the
    undisturbed rotor's N_R * ratio_up)."""
    rotor = {"n_rotor0": disturb * N_R, "shaft_coupling": 0 if mode in ("a", "b") else 1}
    w_port = O["omega_in"] if mode.startswith("d") else O["omega_in_mean"]
    W = tb.Wind({"v_mean": V, "TI": 0.0, "gust_V": 0.0})
    R = tb.Rotor(rotor)
    n0 = N_R * R.p["ratio_up"] if n_0 is None else float(n_0)
    G = tb.Generator({"k_opt": tb.k_optimal(), "n_gen0": n0 * 4.0})
    S = GearStageDrivetrain(Parameters({"input.J": J, "torque.T_r": 0.0}), SolverSettings(h=5e-5))
    v = W.speed(0.0)
    # the start as the runner's initialization propagates it: the stage at its n_0, the rotor's shaft twisted
    # to the aerodynamic torque, the generator at its filter's start
    R.initialize(v)
    T_in = R.outputs(v, n0, 0.0, n0 * RPM)["T_in"]
    T_load = G.outputs(n0 * 4.0)["T_gen"]
    u = S.inputs(T_in=T_in, T_load=T_load)
    y = S.start(n0, u)
    so = S.outputs(0.0, y, u)
    R.initialize(v, so[O["phi_in"]])
    out, stats = np.empty(N_OUTPUT_DRIVETRAIN), np.empty(N_STAT)

    def rotor_out(s):
        return R.outputs(v, s[O["n_in"]], s[O["phi_in"]], s[w_port])

    ro = rotor_out(so)
    go = G.outputs(so[O["n_out"]])
    n = int(round(T / H))
    rate = np.empty(n + 1)
    rec = {k: np.empty(n + 1) for k in ("t", "T_shaft", "n_in", "n_rotor")} if record else None
    rate[0] = R.p["ratio_up"] * ro["n_rotor"] - so[O["n_in"]]
    t = 0.0
    for k in range(n):
        u = S.inputs(T_in=ro["T_in"], T_load=go["T_gen"])
        try:
            R.advance(t, H, v, so[O["n_in"]], so[O["phi_in"]], so[w_port])
            G.advance(H, so[O["n_out"]])
            S.communication_step(y, t, t + H, u, out, stats)
        except (IntegrationError, FloatingPointError):
            return math.inf, t + H, rec
        t = (k + 1) * H
        v = W.speed(t)
        if mode in PREVIOUS:
            ro = rotor_out(so)            # the torque of the inputs the rotor stepped with
        so = out.copy()
        if mode not in PREVIOUS:
            ro = rotor_out(so)            # the torque of the values just read
        go = G.outputs(so[O["n_out"]])
        rate[k + 1] = R.p["ratio_up"] * ro["n_rotor"] - so[O["n_in"]]
        if record:
            rec["t"][k + 1], rec["T_shaft"][k + 1] = t, ro["T_shaft"]
            rec["n_in"][k + 1], rec["n_rotor"][k + 1] = so[O["n_in"]], ro["n_rotor"]
        if not all(math.isfinite(x) for x in (ro["T_in"], so[O["n_in"]])):
            return math.inf, t, rec
    m = int(round(0.5 / H))
    return float(np.ptp(rate[-m:]) / np.ptp(rate[1:m + 1])), None, rec


def cell(fig, tf):
    if tf is not None:
        return f"**grows**: not finite at {tf:.3g} s"
    return f"decays ({fig:.2f})" if fig < 1.0 else f"grows ({fig:.3g})"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the 1 ms column only")
    a = ap.parse_args(argv)
    Js = (2.0, 10.0, 30.0, 73.0)
    Hs = (1e-3,) if a.quick else (5e-4, 1e-3, 2e-3, 5e-3)
    t0 = time.perf_counter()
    print("## Stability of the cut (figure: p-p of the twist rate, last 0.5 s / first 0.5 s)\n")
    for mode in MODES:
        print(f"### damper evaluation {mode}\n")
        print("| input.J [kg.m2] | " + " | ".join(f"{h * 1e3:g} ms" for h in Hs) + " |")
        print("|---|" + "---|" * len(Hs))
        for J in Js:
            cells = [cell(*run(J, h, mode)[:2]) for h in Hs]
            print(f"| {J:g} | " + " | ".join(cells) + " |")
        print()
    print("## n_0 forgotten (input.J 73, 1 ms, 11 m/s steady, rotor at N_R, 5 s): shaft torque [kN.m]\n")
    print("| case | mode | T_shaft start | min | max | last 1 s mean |")
    print("|---|---|---|---|---|---|")
    for label, nr, n0 in (("n_0 = n_rotor0 * ratio_up (486.2)", N_R, None),
                          ("n_0 left at 500 (rotor 24.31 rpm)", N_R, 500.0),
                          ("n_0 left at 500, rotor at 20 rpm (400 r/min)", 20.0, 500.0)):
        for mode in ("a", "c'"):
            fig, tf, rec = run(73.0, 1e-3, mode, T=5.0, disturb=nr / N_R, n_0=n0 if n0 else nr * 20.0,
                               record=True)
            Ts = rec["T_shaft"][1:] / 1e3
            print(f"| {label} | {mode} | {Ts[0]:.0f} | {Ts.min():.0f} | {Ts.max():.0f} | "
                  f"{Ts[-1000:].mean():.0f} |" if tf is None else f"| {label} | {mode} | not finite at {tf} |")
    print(f"\n(wall {time.perf_counter() - t0:.0f} s, measured under load)")


if __name__ == "__main__":
    main()
