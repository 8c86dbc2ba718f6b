"""Keep numba's on-disk cache consistent across the package's compiled modules.

numba keys a function's cache on its own source file only: the stepping loops in ``integrators.py`` inline
the right-hand side of ``kernel.py``, so after an edit (or a ``git pull``) that changes ``kernel.py`` alone,
their cached machine code would still hold the old kernel.  numba has no cross-file invalidation, so this
module does it: before the compiled modules are imported it hashes the sources they are built from and, when
the hash differs from the one recorded beside the caches, deletes this package's cache files.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

# the modules whose source the compiled functions are built from (code and compile-time constants): every
# module with an @njit function, and every module whose constants those read (tests/test_jitcache.py checks
# that each module of the package that mentions njit is listed)
SOURCES = ("kernel.py", "numerics.py", "mesh.py", "bearing.py", "gear.py", "integrators.py", "layout.py",
           "dofs.py", "params.py", "rotor.py", "statics.py", "life_online.py")
STAMP = "hgrbs-jit-sources.sha256"


def sources_hash(pkg: Path) -> str:
    h = hashlib.sha256()
    for name in SOURCES:
        h.update(name.encode())
        h.update((pkg / name).read_bytes())
    return h.hexdigest()


def invalidate_stale(pkg: Path | None = None) -> bool:
    """Delete the package's numba cache files when its compiled sources changed; True if it did.
    Does nothing when the caches live elsewhere (NUMBA_CACHE_DIR) or the folder is not writable."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    pkg = Path(pkg) if pkg is not None else Path(__file__).resolve().parent
    cache = pkg / "__pycache__"
    try:
        digest = sources_hash(pkg)
        stamp = cache / STAMP
        if stamp.exists() and stamp.read_text().strip() == digest:
            return False
        cache.mkdir(exist_ok=True)
        removed = False
        for f in cache.iterdir():
            if f.suffix in (".nbi", ".nbc"):
                f.unlink()
                removed = True
        stamp.write_text(digest + "\n")
        return removed
    except OSError:
        return False
