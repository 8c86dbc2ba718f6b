"""Drivetrain co-simulation speed: real-time factor of build/Drivetrain.ssp at a 1 ms communication step
with the hgrbs Jacobi runner (target >= 10x faster than real time), with the share of each component.

    .venv/bin/python benchmarks/bench_ssp.py [--stop 5] [--step 1e-3] [--ssp build/Drivetrain.ssp]

Builds the packages into a temporary folder if build/Drivetrain.ssp does not exist.  Prints measured
numbers only (no assertion: speed targets live here, not in the tests).
"""
from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET = 10.0


def _packages(ssp: Path | None, tmp: Path) -> Path:
    if ssp is not None and ssp.exists():
        return ssp
    spec = importlib.util.spec_from_file_location("_bench_build_fmu", ROOT / "build_fmu.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(["--build-dir", str(tmp)])
    return tmp / "Drivetrain.ssp"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ssp", type=Path, default=ROOT / "build" / "Drivetrain.ssp")
    ap.add_argument("--stop", type=float, default=5.0, help="simulated time [s] (default 5)")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    ap.add_argument("--repeat", type=int, default=3, help="runs; the fastest is reported (shared machine)")
    ap.add_argument("--no-life", action="store_true",
                    help="the gear stage without its online damage sums (GearStage.life.online = 0)")
    args = ap.parse_args(argv)
    extra = []
    if args.no_life:
        from hgrbs.ssv import write_ssv
        extra = [write_ssv(Path(tempfile.mkdtemp()) / "nolife.ssv", {"GearStage.life.online": (0, "1", "Integer")},
                           name="nolife")]
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    with tempfile.TemporaryDirectory() as tmp:
        ssp = _packages(args.ssp, Path(tmp))
        with SSPRunner(ssp, extra) as r:               # warm-up: numba JIT and caches
            r.run(0.01, args.step)
        best = None
        for _ in range(max(1, args.repeat)):
            with SSPRunner(ssp, extra) as r:
                t0 = time.perf_counter()
                r.run(args.stop, args.step, record=["Rotor.n_rotor", "Generator.P_gen"])
                wall = time.perf_counter() - t0
                if best is None or wall < best[0]:
                    best = (wall, r.timing, r.timing_io)
        wall, timing, timing_io = best
        init = None
        for _ in range(max(1, args.repeat)):    # instantiation + initialisation alone (0 steps)
            with SSPRunner(ssp, extra) as r:
                t0 = time.perf_counter()
                r.run(0.0, args.step)
                w0 = time.perf_counter() - t0
                init = w0 if init is None else min(init, w0)
    rtf = args.stop / wall
    rtf_step = args.stop / max(wall - init, 1e-9)
    print(f"Drivetrain.ssp{' (GearStage.life.online = 0)' if args.no_life else ''}: {args.stop:g} s simulated at a {args.step:g} s step in {wall:.3f} s wall "
          f"(best of {args.repeat}; instantiation and initialisation {init:.3f} s of it)")
    print(f"real-time factor: {rtf:.1f}x overall, {rtf_step:.1f}x stepping only "
          f"(target >= {TARGET:g}x): {'met' if rtf >= TARGET else 'NOT met'}")
    n = args.stop / args.step
    for name, s in timing.items():
        io = timing_io[name]
        print(f"  {name:10s} doStep {1e6 * s / n:6.1f} us/step ({100 * s / wall:4.1f} %)   "
              f"setReal+getReal {1e6 * io / n:6.1f} us/step ({100 * io / wall:4.1f} %)")
    rest = wall - init - sum(timing.values()) - sum(timing_io.values())
    print(f"  master loop (transfer, record, timers) {1e6 * rest / n:6.1f} us/step ({100 * rest / wall:4.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
