"""numba keys each cache on its own file; the package drops its caches when any compiled source changes."""
import shutil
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
