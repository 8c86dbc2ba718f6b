"""numba keys each cache on its own file; the package drops its caches when any compiled source changes."""
import shutil

import pytest
from pathlib import Path

import hgrbs
from hgrbs._jitcache import SOURCES, STAMP, invalidate_stale


def test_stale_caches_are_dropped_when_a_compiled_source_changes(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    src = Path(hgrbs.__file__).parent
    for name in SOURCES:
        shutil.copy2(src / name, pkg / name)
    cache = pkg / "__pycache__"
    cache.mkdir()
    (cache / "integrators.rk4_advance-1.py311.nbi").write_text("x")
    (cache / "integrators.rk4_advance-1.py311.1.nbc").write_text("x")
    (cache / "model.cpython-311.pyc").write_text("x")
    assert invalidate_stale(pkg)                  # no stamp yet: caches of unknown origin go
    assert sorted(p.name for p in cache.iterdir()) == sorted([STAMP, "model.cpython-311.pyc"])
    (cache / "kernel.rhs-1.py311.nbi").write_text("x")
    assert not invalidate_stale(pkg)              # unchanged sources: the cache is kept
    assert (cache / "kernel.rhs-1.py311.nbi").exists()
    with open(pkg / "kernel.py", "a") as f:       # an edit of the kernel alone
        f.write("\n# edited\n")
    assert invalidate_stale(pkg)
    assert not (cache / "kernel.rhs-1.py311.nbi").exists()


_PKG = Path(hgrbs.__file__).parent
_COMPILED = sorted(p.name for p in _PKG.glob("*.py") if "njit" in p.read_text() and p.name != "_jitcache.py")


def test_every_compiled_module_is_a_source():
    """Every module of the package that holds compiled code is hashed (the list is complete)."""
    assert _COMPILED and set(_COMPILED) <= set(SOURCES), set(_COMPILED) - set(SOURCES)


@pytest.mark.parametrize("name", sorted(set(_COMPILED) | set(SOURCES)))
def test_editing_any_source_drops_the_cache(tmp_path, monkeypatch, name):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for n in SOURCES:
        shutil.copy2(_PKG / n, pkg / n)
    cache = pkg / "__pycache__"
    cache.mkdir()
    invalidate_stale(pkg)
    (cache / "kernel.rhs-1.py311.nbi").write_text("x")
    assert not invalidate_stale(pkg)
    with open(pkg / name, "a") as f:
        f.write("\n# edited\n")
    assert invalidate_stale(pkg)
    assert not (cache / "kernel.rhs-1.py311.nbi").exists()
