"""Stability of the reference turbine's cut at the low-speed shaft (build/Drivetrain.ssp: the WindPACT shaft,
4.8e8 N.m/rad, the angle coupling) against the stage's input inertia and the communication step, through the
project's runner (docs/ssp.md records the table this prints).

The case: 11 m/s steady wind, the rotor started 1 % fast (the stage at the undisturbed speed), 2 s; the figure
is the peak-to-peak of the shaft's twist rate (ratio_up n_rotor - n_in) in the last 0.5 s over the first 0.5 s
(< 1: decays), or where the run failed.  ROSCO samples every 10 ms, so steps up to 10 ms are possible.

    .venv/bin/python benchmarks/bench_turbine_cut.py [--J 2 10 30 73] [--steps 1e-3 2e-3 5e-3]
    .venv/bin/python benchmarks/bench_turbine_cut.py --rotor-cut     # the cut across the rotor's inertia
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))


def run(ssp: Path, J: float, h: float, tmp: Path) -> str:
    from hgrbs.ssv import write_ssv
    from hgrbs_tools.turbine import definition as tu
    from hgrbs_tools.hosts.ssp_runner import SSPRunError, run_ssp
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(11.0, i_ref=0.0)
    vals["Rotor.n_rotor0"] = (1.01 * vals["Rotor.n_rotor0"][0], "rpm", "Real")
    vals["GearStage.input.J"] = (J, "kg.m2", "Real")
    vals["GearStage.life.online"] = (0, "1", "Integer")
    ssv = write_ssv(tmp / f"cut_{J:g}_{h:g}.ssv", vals, name="cut")
    try:
        t, r = run_ssp(ssp, 2.0, h, ssv=[ssv], record=["Rotor.n_rotor", "GearStage.n_in"])
    except SSPRunError as exc:
        return f"**fails**: {str(exc)[:60]}"
    d = tu.read_turbine()["ratio_up"] * r["Rotor.n_rotor"] - r["GearStage.n_in"]
    if not np.all(np.isfinite(d)):
        return "**not finite**"
    q = np.ptp(d[t > 1.5]) / np.ptp(d[(t > 0) & (t <= 0.5)])
    return f"decays ({q:.2f})" if q < 1 else f"**grows** ({q:.3g})"


# the cut across the rotor's inertia (build/DrivetrainRotorCut.ssp): base step and step multiples tried; ROSCO
# refuses steps above its DT (10 ms), so it stays at 10 ms
ROTOR_CUT_STEPPING = (
    (2e-3, {"Wind": 5, "Rotor": 5, "Generator": 5, "Controller": 5}),
    (1e-2, {}),                                                            # the package's own
    (1e-2, {"Wind": 2, "Rotor": 2, "Generator": 2, "GearStage": 2}),
    (1e-2, {"Wind": 5, "Rotor": 5, "Generator": 5, "GearStage": 5}),
    (2e-3, {"Wind": 5, "Rotor": 10, "Generator": 10, "Controller": 5}),
    (2e-3, {"Wind": 5, "Rotor": 25, "Generator": 25, "Controller": 5}),
)


def run_rotor_cut(ssp: Path, base: float, multiples: dict) -> str:
    """11 m/s steady wind, the generator started 10 % over the torque that holds the rotor (T_gen0 x 1.1): the
    drivetrain mode rings; the figure is the peak-to-peak of the low-speed shaft torque about its 0.5 s moving
    mean in 3.0-3.7 s over 0.3-1.0 s (< 1: decays), or where the run failed."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunError, SSPRunner
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(11.0, i_ref=0.0)
    vals["Generator.T_gen0"] = (1.1 * vals["Generator.T_gen0"][0], "N.m", "Real")
    try:
        with SSPRunner(ssp, values=vals) as r:
            t, res = r.run(4.0, base, record=["GearStage.lss.T"], multiples=multiples)
    except SSPRunError as exc:
        return f"**fails**: {str(exc)[:60]}"
    x = res["GearStage.lss.T"]
    if not np.all(np.isfinite(x)):
        return "**not finite**"
    k = max(1, int(round(0.5 / base)))
    d = x - np.convolve(x, np.ones(k) / k, mode="same")
    q = np.ptp(d[(t > 3.0) & (t < 3.7)]) / np.ptp(d[(t > 0.3) & (t < 1.0)])
    return f"decays ({q:.2f})" if q < 1 else f"**grows** ({q:.3g})"


def main_rotor_cut(ssp: Path) -> int:
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    with SSPRunner(ssp) as r:
        names = [c.name for c in r.components]
    print("| base step | " + " | ".join(f"{n} [ms]" for n in names) + " | ringing of the shaft torque |")
    print("|---|" + "---|" * len(names) + "---|")
    for base, m in ROTOR_CUT_STEPPING:
        steps = " | ".join(f"{base * m.get(n, 1) * 1e3:g}" for n in names)
        print(f"| {base * 1e3:g} ms | {steps} | {run_rotor_cut(ssp, base, m)} |", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ssp", type=Path, default=ROOT / "build" / "Drivetrain.ssp")
    ap.add_argument("--J", type=float, nargs="+", default=[2.0, 10.0, 30.0, 73.0])
    ap.add_argument("--steps", type=float, nargs="+", default=[1e-3, 2e-3, 5e-3])
    ap.add_argument("--rotor-cut", action="store_true",
                    help="the cut across the rotor's inertia (build/DrivetrainRotorCut.ssp) at larger steps")
    a = ap.parse_args(argv)
    if a.rotor_cut:
        return main_rotor_cut(ROOT / "build" / "DrivetrainRotorCut.ssp")
    print("| `input.J` [kg·m²] | " + " | ".join(f"{h * 1e3:g} ms" for h in a.steps) + " |")
    print("|---|" + "---|" * len(a.steps))
    with tempfile.TemporaryDirectory() as tmp:
        for J in a.J:
            print(f"| {J:g} | " + " | ".join(run(a.ssp, J, h, Path(tmp)) for h in a.steps) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
