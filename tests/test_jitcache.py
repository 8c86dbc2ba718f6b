"""numba keys each cache on its own file; the package drops its caches when any of its files changes."""
import os
import re
import shutil
import subprocess
import sys
import textwrap

import pytest
from pathlib import Path

import hgrbs
from hgrbs._jitcache import STAMP, invalidate_stale, sources

_PKG = Path(hgrbs.__file__).parent
_FILES = sorted(p.relative_to(_PKG).as_posix() for p in sources(_PKG))


def _copy_package(dst: Path) -> Path:
    pkg = dst / "hgrbs"
    shutil.copytree(_PKG, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    return pkg


def test_stale_caches_are_dropped_when_a_source_changes(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = _copy_package(tmp_path)
    cache = pkg / "__pycache__"
    cache.mkdir()
    (cache / "integrators.rk4_advance-1.py311.nbi").write_text("x")
    (cache / "integrators.rk4_advance-1.py311.1.nbc").write_text("x")
    (cache / "model.cpython-311.pyc").write_text("x")
    (cache / "HelicalGearStage.warm").write_text("x")            # hgrbs_fmi's first-compile marker
    assert invalidate_stale(pkg)                  # no stamp yet: caches of unknown origin go
    assert sorted(p.name for p in cache.iterdir()) == sorted([STAMP, "model.cpython-311.pyc"])
    (cache / "kernel.rhs-1.py311.nbi").write_text("x")
    assert not invalidate_stale(pkg)              # unchanged sources: the cache is kept
    assert (cache / "kernel.rhs-1.py311.nbi").exists()
    with open(pkg / "kernel.py", "a") as f:       # an edit of the kernel alone
        f.write("\n# edited\n")
    assert invalidate_stale(pkg)
    assert not (cache / "kernel.rhs-1.py311.nbi").exists()


def test_every_module_and_table_is_hashed():
    """The hash covers every module and data table of the package (no hand-kept list to go stale)."""
    on_disk = sorted(p.relative_to(_PKG).as_posix() for p in _PKG.rglob("*")
                     if p.suffix in (".py", ".csv") and "__pycache__" not in p.parts)
    assert _FILES == on_disk
    assert "statistics.py" in _FILES and "rules.csv" in _FILES
    assert "turbine/rotor_model.py" in _FILES and "turbine/rotor_performance.csv" in _FILES   # sub-packages too


def test_a_sub_package_cache_is_dropped_too(tmp_path, monkeypatch):
    """The turbine's compiled rotor caches in turbine/__pycache__; an edit anywhere drops it as well (it reads
    the package's compile-time constants, and the integrators inline it)."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = _copy_package(tmp_path)
    sub = pkg / "turbine" / "__pycache__"
    sub.mkdir(parents=True)
    invalidate_stale(pkg)
    (sub / "rotor_model.rotor_rhs_into-1.py311.nbi").write_text("x")
    assert not invalidate_stale(pkg)
    with open(pkg / "numerics.py", "a") as f:
        f.write("\n# edited\n")
    assert invalidate_stale(pkg)
    assert not (sub / "rotor_model.rotor_rhs_into-1.py311.nbi").exists()


@pytest.mark.parametrize("name", _FILES)
def test_editing_any_file_drops_the_cache(tmp_path, monkeypatch, name):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = _copy_package(tmp_path)
    cache = pkg / "__pycache__"
    cache.mkdir()
    invalidate_stale(pkg)
    (cache / "kernel.rhs-1.py311.nbi").write_text("x")
    assert not invalidate_stale(pkg)
    with open(pkg / name, "a") as f:
        f.write("\n# edited\n" if name.endswith(".py") else "\n")
    assert invalidate_stale(pkg)
    assert not (cache / "kernel.rhs-1.py311.nbi").exists()


# a module-level float constant: ``NAME = 1.5e-3`` (the compile-time constants a compiled function reads)
_FLOAT_CONST = re.compile(r"^([A-Z][A-Z0-9_]*) = (-?(?:\d+\.\d*|\d*\.\d+|\d+)(?:[eE][-+]?\d+)?)[ \t]*(#.*)?$", re.M)


def _float_constants():
    """The first float constant of every module that a compiled module imports from (and holds one)."""
    compiled = [p for p in _PKG.rglob("*.py") if "@njit" in p.read_text() and "__pycache__" not in p.parts]
    deps = set()
    for p in compiled:
        if p.parent == _PKG:
            deps.add(p.stem)
        for dots, mod in re.findall(r"^from (\.+)(\w+) import", p.read_text(), re.M):
            if (p.parent == _PKG and dots == ".") or (p.parent.parent == _PKG and dots == ".."):
                deps.add(mod)                     # a top-level module of the package
    out = {}
    for m in sorted(deps):
        for name, value, _ in _FLOAT_CONST.findall((_PKG / f"{m}.py").read_text()):
            if "." in value or "e" in value.lower():
                out[m] = (name, value)
                break
    return out


def _run(root: Path, code: str) -> str:
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("NUMBA_CACHE_DIR", None)
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True,
                       timeout=300, cwd=root)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout.strip()


def test_a_changed_constant_is_compiled_in_without_deleting_a_cache(tmp_path):
    """In a copy of the package: compile (cached on disk), change one compiled-in constant of each module a
    compiled module depends on, one after the other, and see every new value at the next start, the caches
    never deleted by hand.  The guard's bound (statistics.MAX_DISPLACEMENT, read by integrators.model_check)
    is the case that once stayed stale."""
    consts = _float_constants()
    assert {"statistics", "numerics"} <= set(consts), consts
    pkg = _copy_package(tmp_path)
    probe = ["from numba import njit"]
    for m, (name, _) in consts.items():
        probe.append(f"from .{m} import {name} as {m}_{name}")
    probe.append("@njit(cache=True)\ndef probe():\n    return (" + ", ".join(f"{m}_{n}" for m, (n, _) in consts.items()) + ",)")
    (pkg / "_probe.py").write_text("\n".join(probe) + "\n")
    code = """
        import numpy as np
        from hgrbs import _probe
        from hgrbs.dofs import N_STATE, X1
        from hgrbs.integrators import model_check, GEAR_STAGE
        y = np.zeros(N_STATE); y[X1] = 3e-3      # gear 1 at 3 mm: beyond 2 mm, inside 5 mm
        print(repr(_probe.probe()), model_check(GEAR_STAGE, y)[0], len(_probe.probe.stats.cache_hits))
    """
    first = _run(tmp_path, code)
    assert first.split()[-2] != "0", first        # 3 mm is refused with the committed 2 mm bound
    again = _run(tmp_path, code)
    assert again.split()[:-1] == first.split()[:-1]
    assert first.split()[-1] == "0" and again.split()[-1] != "0", (first, again)   # the disk cache is used
    expected = [float(v) for _, v in consts.values()]
    for k, (m, (name, value)) in enumerate(consts.items()):
        new = 5e-3 if (m, name) == ("statistics", "MAX_DISPLACEMENT") else float(value) * 1.5
        src = (pkg / f"{m}.py").read_text()
        src = re.sub(rf"^{name} = {re.escape(value)}", f"{name} = {new!r}", src, count=1, flags=re.M)
        (pkg / f"{m}.py").write_text(src)
        expected[k] = new
        out = _run(tmp_path, code)
        got = eval(out.rsplit(" ", 2)[0])
        assert list(got) == pytest.approx(expected, rel=1e-15), (m, name, out)
        assert out.split()[-1] == "0", out        # compiled afresh, not loaded from the stale cache
        if (m, name) == ("statistics", "MAX_DISPLACEMENT"):
            assert out.split()[-2] == "0", out    # 3 mm now inside the new 5 mm bound
