"""Speed figures of the gear stage FMU (issue 3), measured in one run and printed as ratios.

    .venv/bin/python benchmarks/bench_fmu.py            # full: ~2-4 minutes on one free core
    .venv/bin/python benchmarks/bench_fmu.py --quick    # smaller counts, same figures (smoke test)

1. fmpy ``simulate_fmu``, 2 s of the reference case at a 1 ms and a 0.1 ms
   communication step, the 37 outputs of the target: real-time factor (simulated time / wall time; target >= 20 at 1 ms).
2. Host overhead per doStep with all outputs read: (doStep + getReal of the 38 outputs) minus the
   physics of the same step measured in-process; through the raw FMI calls with preallocated ctypes
   arrays (what a compiled host pays; the FMU's share) and through fmpy's FMU2Slave methods (which add
   their own per-call ctypes array building); with this FMU's vectorised getter and with pythonfmu's
   default per-variable getter (a variant FMU built from the same script with the override removed).
   Target < 10 us.
3. A fresh process: extract + instantiate + first doStep with a warm JIT cache (target <= 2 s), and
   that a new extraction folder reuses the cache; and the same for the gear stage loaded after the three
   drivetrain FMUs (whose scripts import hgrbs at module import: the shared loader, hgrbs_fmi.physics).
4. Memory: RSS (/proc/self/status) over 10^6 doSteps with all outputs read.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu_src"
REPEATS = 3          # timings are the best of REPEATS (the machine is shared; the minimum is the cost)
sys.path.insert(0, str(SRC))


def build(tmp: Path) -> tuple[Path, Path]:
    """The FMU as build_fmu.py makes it, and the default-getter variant for comparison."""
    from hgrbs_tools.build.fmus import MODELS, REQUIREMENTS, SHIPPED, build_fmu, build_model, model_script
    fmu = build_model("HelicalGearStage", tmp / "fast")
    # the variant: same slave, class and module renamed (unique module name), the base's vectorised get_real
    # replaced by pythonfmu's default (one getter call per variable); the committed value references are
    # the gear stage's (MODEL_ID in the script), so the variant's are the same
    text = model_script("HelicalGearStage").read_text()
    text, n = re.subn(r"\nclass HelicalGearStage\((\w+)\):\n",
                      "\nfrom pythonfmu import Fmi2Slave as _PythonfmuSlave  # noqa: E402\n\n\n"
                      "class HelicalGearStageDefaultGetter(\\1):\n"
                      "    get_real = _PythonfmuSlave.get_real\n", text)
    text, m = re.subn(r"module_variables\(HelicalGearStage\)", "module_variables(HelicalGearStageDefaultGetter)", text)
    assert n == 1 and m == 1, "the gear stage's script changed: update the variant's edit"
    script = tmp / "variant" / "HelicalGearStageDefaultGetter.py"
    script.parent.mkdir(parents=True)
    script.write_text(text)
    variant = build_fmu(script, tmp / "variant" / "HelicalGearStageDefaultGetter.fmu",
                        project_files=list(SHIPPED), requirements=list(REQUIREMENTS),
                        experiment=MODELS["HelicalGearStage"])
    return fmu, variant


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def bench_simulate_fmu(fmu: Path, t_end: float, step: float) -> dict:
    """Whole simulate_fmu calls (extract, instantiate, static equilibrium, run, record): best and median
    of REPEATS, as the machine is shared."""
    from fmpy import simulate_fmu
    from hgrbs import OUTPUT_NAMES
    # the 37 outputs of the speed target: 22 displacements, 12 bearing loads, mesh.F, mesh.delta, T_out
    names = list(OUTPUT_NAMES[:37])
    assert names[-1] == "T_out"
    walls = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        r = simulate_fmu(str(fmu), stop_time=t_end, output_interval=step, output=names)
        walls.append(time.perf_counter() - t0)
        assert abs(r["time"][-1] - t_end) < 1e-9 and np.all(np.isfinite(r["mesh.F"]))
    wall = min(walls)
    return {"t_end": t_end, "step": step, "wall_s": wall, "wall_median_s": float(np.median(walls)),
            "rtf": t_end / wall, "rtf_median": t_end / float(np.median(walls))}


def raw_calls(slave, vrs):
    """fmi2DoStep/fmi2GetReal called straight through ctypes with preallocated arrays: what a C host
    (libcosim, a compiled master) pays; fmpy's convenience wrappers build ctypes arrays on every call."""
    import ctypes
    from fmpy.fmi2 import fmi2Real, fmi2ValueReference
    n = len(vrs)
    vr_arr, val = (fmi2ValueReference * n)(*vrs), (fmi2Real * n)()
    get = slave.dll.fmi2GetReal
    get.argtypes = [ctypes.c_void_p, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t, ctypes.POINTER(fmi2Real)]
    get.restype = ctypes.c_int
    step = slave.dll.fmi2DoStep
    step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    step.restype = ctypes.c_int
    comp = slave.component

    def do_step(t, h):
        if step(comp, t, h, 1) != 0:
            raise RuntimeError("fmi2DoStep failed")

    def get_real():
        if get(comp, vr_arr, n, val) != 0:
            raise RuntimeError("fmi2GetReal failed")
        return val
    return do_step, get_real


def bench_host_overhead(fmu: Path, n: int) -> dict:
    """Per doStep + getReal(all outputs), through fmpy's FMU2Slave methods and through the raw FMI calls,
    and the physics of that step alone (model.advance + outputs in-process)."""
    import hgrbs
    from hgrbs_tools.hosts.fmpy_host import GearStageInstance
    h = 2e-5                                        # exactly one internal RK4 step per doStep
    res = {}
    with GearStageInstance(fmu) as g:
        g.initialize()
        vrs = g.out_vrs
        slave = g.slave
        raw_step, raw_get = raw_calls(slave, vrs)
        t = 0.0
        for label, step, get in (("fmpy", slave.doStep, lambda: slave.getReal(vrs)), ("raw", raw_step, raw_get)):
            for k in range(200):                    # warm up
                step(t, h)
                get()
                t += h
            best = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                for k in range(n):
                    step(t, h)
                    get()
                    t += h
                best.append((time.perf_counter() - t0) / n)
            res[f"{label}_doStep_getReal_us"] = min(best) * 1e6
            best = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                for k in range(n):
                    get()
                best.append((time.perf_counter() - t0) / n)
            res[f"{label}_getReal_38_us"] = min(best) * 1e6
    from hgrbs.statistics import N_STAT
    model = hgrbs.GearStage()
    st = model.static_equilibrium()
    model.stability_limit(st)
    y = st.y.copy()
    u = model.inputs()
    out = np.empty(len(hgrbs.OUTPUT_NAMES))
    stats = np.empty(N_STAT)
    t = 0.0
    best = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for k in range(n):
            model.communication_step(y, t, t + h, u, out, stats)     # what the slave's doStep calls
            t += h
        best.append((time.perf_counter() - t0) / n)
    res["physics_us"] = min(best) * 1e6
    for label in ("fmpy", "raw"):
        res[f"{label}_overhead_us"] = res[f"{label}_doStep_getReal_us"] - res["physics_us"]
    return res


def bench_python_getters(n: int) -> dict:
    """The Python side of getReal in-process (what the C wrapper calls), both getters."""
    from pythonfmu.fmi2slave import Fmi2Slave
    from hgrbs_tools.build.fmus import model_dir
    if str(model_dir("HelicalGearStage")) not in sys.path:
        sys.path.insert(0, str(model_dir("HelicalGearStage")))    # the script lives in its model folder
    import HelicalGearStage as hs
    from hgrbs import OUTPUT_NAMES
    s = hs.HelicalGearStage(instance_name="bench", resources=str(SRC))
    vrs = [v.value_reference for v in s.vars.values() if v.name in OUTPUT_NAMES]
    res = {}
    for label, fn in (("vectorised", s.get_real), ("pythonfmu_default", lambda v: Fmi2Slave.get_real(s, v))):
        best = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            for _ in range(n):
                fn(vrs)
            best.append((time.perf_counter() - t0) / n)
        res[label + "_us"] = min(best) * 1e6
    return res


FRESH = r"""
import sys, time, json
t0 = time.perf_counter()
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]
t1 = time.perf_counter()
d = extract(fmu)
md = read_model_description(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
s.instantiate()
t2 = time.perf_counter()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
s.doStep(0.0, 1e-4)
t3 = time.perf_counter()
print(json.dumps({"import_fmpy_s": t1 - t0, "extract_instantiate_s": t2 - t1, "init_first_step_s": t3 - t2,
                  "total_s": t3 - t1, "hgrbs": sys.modules["hgrbs"].__file__, "unzip": str(d)}))
s.terminate(); s.freeInstance()
"""


def bench_fresh_process(fmu: Path) -> dict:
    """Run twice (the first warms the per-user cache if it is cold); report both."""
    env = dict(os.environ)
    env["PYTHONPATH"] = ""                          # the FMU must bring its own physics
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", FRESH, str(fmu)], capture_output=True, text=True, env=env,
                           cwd=tempfile.gettempdir(), timeout=900)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(r.stderr[-2000:])
        d = json.loads(r.stdout.strip().splitlines()[-1])
        d["process_wall_s"] = wall
        runs.append(d)
    return {"first": runs[0], "warm": runs[1:], "same_cache_folder": len({r["hgrbs"] for r in runs}) == 1,
            "new_extraction_folders": len({r["unzip"] for r in runs}) == len(runs)}


AFTER_DRIVETRAIN = r"""
import sys, time, json
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
live, out = [], {}
for fmu in sys.argv[1:]:
    t0 = time.perf_counter()
    d = extract(fmu)
    md = read_model_description(fmu)
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=md.modelName)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 1e-4)
    out[md.modelName] = {"first_step_s": time.perf_counter() - t0, "hgrbs": sys.modules["hgrbs"].__file__,
                         "unzip": str(d)}
    live.append(s)
for s in live:
    s.terminate(); s.freeInstance()
print(json.dumps(out))
"""


def bench_after_drivetrain(fmus: list[Path]) -> dict:
    """The drivetrain FMUs, then the gear stage (last of ``fmus``), in one fresh process; run twice (the
    first may compile the drivetrain's functions).  Reports the second."""
    env = dict(os.environ)
    env["PYTHONPATH"] = ""
    runs = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", AFTER_DRIVETRAIN] + [str(f) for f in fmus], capture_output=True,
                           text=True, env=env, cwd=tempfile.gettempdir(), timeout=900)
        if r.returncode != 0:
            raise RuntimeError(r.stderr[-2000:])
        runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    last = runs[-1]
    gs = last["HelicalGearStage"]
    return {"runs": runs, "gear_stage_first_step_s": gs["first_step_s"],
            "one_hgrbs_outside_extraction_folders": len({v["hgrbs"] for v in last.values()}) == 1
            and not any(v["hgrbs"].startswith(v["unzip"]) for v in last.values())}


def bench_memory(fmu: Path, n: int) -> dict:
    from hgrbs_tools.hosts.fmpy_host import GearStageInstance
    h = 2e-5
    samples = []
    with GearStageInstance(fmu) as g:
        g.initialize({"n_in": 500.0})
        slave, vrs = g.slave, g.out_vrs
        t = 0.0
        every = max(1, n // 20)
        t0 = time.perf_counter()
        for k in range(n):
            slave.doStep(t, h)
            slave.getReal(vrs)
            t = (k + 1) * h
            if k % every == 0:
                samples.append((k, rss_mb()))
        samples.append((n, rss_mb()))
        wall = time.perf_counter() - t0
    rss = np.array([s[1] for s in samples])
    # growth after the first tenth (allocator warm-up), per 10^6 steps
    k0 = len(rss) // 10
    return {"steps": n, "wall_s": wall, "rss_start_mb": rss[0], "rss_end_mb": rss[-1], "rss_max_mb": rss.max(),
            "growth_after_warmup_mb": rss[-1] - rss[k0], "samples": samples}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller counts (smoke run)")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    args = ap.parse_args(argv)
    n_over = 3_000 if args.quick else 20_000
    n_mem = 100_000 if args.quick else 1_000_000
    t_end = 0.2 if args.quick else 2.0
    out = {}
    with tempfile.TemporaryDirectory(prefix="bench_fmu_") as tmp:
        fmu, variant = build(Path(tmp))
        print(f"FMU {fmu}")
        out["fresh_process"] = fr = bench_fresh_process(fmu)
        w = fr["warm"][-1]
        print(f"[fresh process] extract+instantiate+first doStep: first {fr['first']['total_s']:.2f} s, "
              f"warm {w['total_s']:.2f} s (extract+instantiate {w['extract_instantiate_s']:.2f} s, "
              f"init+first doStep {w['init_first_step_s']:.2f} s; process incl. interpreter start "
              f"{w['process_wall_s']:.2f} s); target <= 2 s -> {'OK' if w['total_s'] <= 2 else 'MISSED'}; "
              f"same cache folder across {len(fr['warm']) + 1} extractions: {fr['same_cache_folder']}")
        from hgrbs_tools.build.fmus import build_model
        dt = {c: build_model(f"Drivetrain{c}", Path(tmp) / "drivetrain") for c in ("Wind", "Rotor", "Generator")}
        out["after_drivetrain"] = ad = bench_after_drivetrain([dt["Wind"], dt["Rotor"], dt["Generator"], fmu])
        print(f"[fresh process, drivetrain FMUs loaded first] gear stage extract+instantiate+first doStep "
              f"{ad['gear_stage_first_step_s']:.2f} s (warm cache; target <= 2 s -> "
              f"{'OK' if ad['gear_stage_first_step_s'] <= 2 else 'MISSED'}); one hgrbs for all four, from the "
              f"stable cache: {ad['one_hgrbs_outside_extraction_folders']}")
        out["simulate_fmu"] = []
        for step in (1e-3, 1e-4):
            r = bench_simulate_fmu(fmu, t_end, step)
            out["simulate_fmu"].append(r)
            tgt = " (target >= 20)" if step == 1e-3 else ""
            print(f"[simulate_fmu] {t_end:g} s at {step * 1e3:g} ms, 37 outputs: wall {r['wall_s']:.2f} s, "
                  f"real-time factor {r['rtf']:.2f}{tgt} (median of {REPEATS}: {r['rtf_median']:.2f})")
        out["python_getters"] = pg = bench_python_getters(n_over)
        print(f"[getReal, Python side, 38 outputs] vectorised {pg['vectorised_us']:.2f} us, pythonfmu default "
              f"{pg['pythonfmu_default_us']:.2f} us (ratio {pg['pythonfmu_default_us'] / pg['vectorised_us']:.1f}x)")
        out["host_overhead"] = {}
        for label, f in (("vectorised", fmu), ("pythonfmu_default", variant)):
            r = bench_host_overhead(f, n_over)
            out["host_overhead"][label] = r
            for how, what in (("raw", "raw FMI calls, preallocated arrays"), ("fmpy", "fmpy FMU2Slave methods")):
                ok = r[f"{how}_overhead_us"] < 10
                print(f"[host overhead, {label} getter, {what}] doStep+getReal(38) "
                      f"{r[f'{how}_doStep_getReal_us']:.1f} us - physics {r['physics_us']:.1f} us = "
                      f"{r[f'{how}_overhead_us']:.1f} us per doStep (getReal alone {r[f'{how}_getReal_38_us']:.1f} us)"
                      + (f"; target < 10 us: {'OK' if ok else 'MISSED'}" if label == "vectorised" else ""))
        out["memory"] = m = bench_memory(fmu, n_mem)
        print(f"[memory] {m['steps']:.0e} doSteps with getReal in {m['wall_s']:.1f} s: RSS {m['rss_start_mb']:.1f} "
              f"-> {m['rss_end_mb']:.1f} MB (max {m['rss_max_mb']:.1f}); growth after warm-up "
              f"{m['growth_after_warmup_mb']:+.2f} MB")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
