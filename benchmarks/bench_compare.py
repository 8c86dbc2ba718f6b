"""The old and the new commit side by side in one run: the three speed figures a change must keep.

    python benchmarks/bench_compare.py --old 75c9f82            # the working tree against that commit
    python benchmarks/bench_compare.py --old A --new B          # two commits

For each tree (the old one checked out as a temporary git worktree), fresh processes with that tree's
``fmu_src`` first on the path measure, interleaved old/new/old/new so that the shared machine's load hits both
alike, best of the rounds:

1. ns per right-hand-side evaluation of the compiled kernel (in a compiled loop, the cage and mesh angles
   moving as in a run);
2. real-time factor of 2 s of the reference case with RK4 at h = 2e-5 s (``GearStage.advance``, one call);
3. real-time factor of the built FMU through fmpy ``simulate_fmu``, 2 s at a 1 ms communication step,
   recording the 37 outputs of the speed target (22 displacements, 12 bearing loads, mesh.F, mesh.delta,
   T_out), each tree's FMU built by its own ``build_fmu.py``.

Prints each figure for both and the ratio new/old (>= 0.9 is the bar a restructuring must clear).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 3

PROBE_MODEL = r'''
import inspect, json, time
import numpy as np
from numba import njit
import hgrbs
from hgrbs import GearStage, SolverSettings
from hgrbs import kernel
from hgrbs.dofs import N_DOF

m = GearStage(solver=SolverSettings(h=2e-5))
st = m.static_equilibrium()
u = m.inputs()
y = st.y.copy()
y[N_DOF:2 * N_DOF] += 1e-3
# the kernel's scratch arguments differ between versions: build the call from its signature
names = list(inspect.signature(kernel.rhs_into.py_func).parameters)
scratch = {"f": "np.empty(N_DOF)", "fb": "np.empty(12)"}
extra = [n for n in names if n not in ("t", "y", "P", "U", "dy")]
src = ("def loop(n, y, P, U):\n    dy = np.empty_like(y)\n"
       + "".join(f"    {n} = {scratch.get(n, 'np.empty(64)')}\n" for n in extra)
       + "    yy = y.copy()\n    acc = 0.0\n    for i in range(n):\n        yy[-1] = y[-1] + 1e-3 * i\n"
       + f"        rhs_into(0.1, yy, P, U, dy{''.join(', ' + n for n in extra)})\n        acc += dy[30]\n    return acc\n")
ns = {"np": np, "N_DOF": N_DOF, "rhs_into": kernel.rhs_into}
exec(src, ns)
loop = njit(cache=False, fastmath=True)(ns["loop"])
loop(10, y, m.P, u)
n = 200_000
best = 1e9
for _ in range(5):
    t = time.perf_counter(); loop(n, y, m.P, u); best = min(best, (time.perf_counter() - t) / n)
m.advance(st.y, 0.0, 1e-3, u)
rt = 1e9
for _ in range(2):
    t = time.perf_counter(); m.advance(st.y, 0.0, 2.0, u); rt = min(rt, time.perf_counter() - t)
print(json.dumps({"ns_per_eval": best * 1e9, "rk4_realtime": 2.0 / rt, "hgrbs": hgrbs.__file__}))
'''

PROBE_FMU = r'''
import json, sys, time
from fmpy import simulate_fmu
fmu = sys.argv[1]
dofs = ["input.theta", "bearing1.x", "bearing1.y", "bearing1.z", "gear1.x", "gear1.y", "gear1.z", "gear1.theta",
        "bearing2.x", "bearing2.y", "bearing2.z", "bearing3.x", "bearing3.y", "bearing3.z", "gear2.x", "gear2.y",
        "gear2.z", "gear2.theta", "bearing4.x", "bearing4.y", "bearing4.z", "load.theta"]
loads = [f"bearing{j}.F_{c}" for j in range(1, 5) for c in "xyz"]
out = dofs + loads + ["mesh.F", "mesh.delta", "T_out"]
simulate_fmu(fmu, stop_time=0.01, output_interval=1e-3, output=out)       # warm the JIT cache
best = 1e9
for _ in range(2):
    t = time.perf_counter()
    r = simulate_fmu(fmu, stop_time=2.0, output_interval=1e-3, output=out)
    best = min(best, time.perf_counter() - t)
assert len(r) == 2001, len(r)
print(json.dumps({"fmu_realtime_1ms": 2.0 / best}))
'''


def run(tree: Path, code: str, *args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree / "fmu_src"), MPLBACKEND="Agg")
    env.pop("NUMBA_CACHE_DIR", None)
    r = subprocess.run([sys.executable, "-c", code, *map(str, args)], env=env, capture_output=True, text=True,
                       cwd=str(tree), timeout=1800)
    if r.returncode != 0:
        raise RuntimeError(f"probe failed in {tree}:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def build(tree: Path, out: Path) -> Path:
    env = dict(os.environ, PYTHONPATH=str(tree / "fmu_src"))
    subprocess.run([sys.executable, str(tree / "build_fmu.py"), "--build-dir", str(out)], env=env, check=True,
                   capture_output=True, cwd=str(tree), timeout=900)
    return out / "HelicalGearStage.fmu"


def worktree(rev: str, where: Path) -> Path:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), rev], check=True,
                   capture_output=True)
    return where


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="the commit to compare against")
    ap.add_argument("--new", default=None, help="the new commit (default: this working tree)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="hgrbs_compare_") as tmp:
        tmp = Path(tmp)
        trees = {"old": worktree(args.old, tmp / "old"),
                 "new": worktree(args.new, tmp / "new") if args.new else ROOT}
        try:
            fmus = {k: build(t, tmp / f"build-{k}") for k, t in trees.items()}
            res = {k: {} for k in trees}
            for _ in range(ROUNDS):
                for k, t in trees.items():
                    for key, val in {**run(t, PROBE_MODEL), **run(t, PROBE_FMU, fmus[k])}.items():
                        if key == "hgrbs":
                            res[k][key] = val
                        elif key == "ns_per_eval":
                            res[k][key] = min(res[k].get(key, 1e9), val)
                        else:
                            res[k][key] = max(res[k].get(key, 0.0), val)
        finally:
            for k, t in trees.items():
                if t != ROOT:
                    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(t)],
                                   capture_output=True)
    print(f"old: {args.old}   new: {args.new or 'working tree'}   (best of {ROUNDS} interleaved rounds)")
    print(f"{'figure':<44}{'old':>10}{'new':>10}{'new/old':>10}")
    rows = (("kernel, ns per evaluation (lower is better)", "ns_per_eval", True),
            ("RK4 h = 2e-5 s, x real time", "rk4_realtime", False),
            ("FMU via fmpy simulate_fmu, 1 ms, x real time", "fmu_realtime_1ms", False))
    for label, key, lower in rows:
        o, n = res["old"][key], res["new"][key]
        speed = o / n if lower else n / o
        print(f"{label:<44}{o:>10.1f}{n:>10.1f}{speed:>9.2f}x")
    print("(new/old is the speed ratio: > 1 means the new tree is faster)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
