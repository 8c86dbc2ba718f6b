"""ROSCO in the drivetrain: the cost of one DISCON call through the wrapper (hgrbs_fmi.discon), of the
DrivetrainController FMU's doStep at a 1 ms communication step (ROSCO sampled every 10 ms), and the real-time
factor of the plain turbine closed by ROSCO (hgrbs_tools.studies.turbine_sim, parts exchanged every 1 ms), measured
side by side in one run.

    .venv/bin/python benchmarks/bench_controller.py [--seconds 10]

Prints measured numbers only (no assertion: speed targets live here, not in the tests).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time of each measurement")
    a = ap.parse_args(argv)
    from hgrbs_fmi.discon import Discon
    from hgrbs_tools.turbine import definition as tu
    from hgrbs_tools.build.fmus import build_model
    from hgrbs_tools.studies.turbine_sim import simulate_turbine
    from hgrbs_tools.turbine.definition import steady_start

    Ng = 24.4347 * 4.0
    inp = {"pitch": 0.0, "P_gen": 0.95 * 6000 * 1.9 * Ng, "w_gen": 1.9 * Ng, "w_rotor": 1.9, "T_gen": 6000.0,
           "v": 9.0}
    with tempfile.TemporaryDirectory() as d:
        ctl = Discon(tu.ROSCO_DIR / tu.DISCON_IN, Path(d) / "bench", 0.01)
        ctl.start(0.0, inp)
        n = int(a.seconds / 0.01)
        t0 = time.perf_counter()
        for k in range(1, n + 1):
            ctl.sample(k * 0.01, inp)
        per_call = (time.perf_counter() - t0) / n
        ctl.close(a.seconds, inp)

        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        fmu = build_model("DrivetrainController", Path(d))
        md = read_model_description(str(fmu))
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        n = int(a.seconds / 1e-3)
        t0 = time.perf_counter()
        for k in range(n):
            s.doStep(k * 1e-3, 1e-3)
        per_step = (time.perf_counter() - t0) / n
        s.terminate()
        s.freeInstance()

    n0, b0 = steady_start(15.0)
    t0 = time.perf_counter()
    simulate_turbine(lambda t: 15.0, a.seconds, n0, b0)
    rt = a.seconds / (time.perf_counter() - t0)
    print(f"DISCON call through the wrapper: {per_call * 1e6:.1f} us")
    print(f"DrivetrainController doStep at 1 ms (DISCON every 10th): {per_step * 1e6:.1f} us "
          f"({1e-3 / per_step:.0f}x real time for the controller alone)")
    print(f"plain turbine with ROSCO (rotor, rigid stage, generator; 1 ms exchange): {rt:.1f}x real time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
