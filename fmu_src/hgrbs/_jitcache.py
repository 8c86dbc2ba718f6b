"""Keep numba's on-disk cache consistent across the package's compiled modules.

numba keys a function's cache on its own source file only: the stepping loops in ``integrators.py`` inline
the right-hand side of ``kernel.py``, so after an edit (or a ``git pull``) that changes ``kernel.py`` alone,
their cached machine code would still hold the old kernel.  numba has no cross-file invalidation, so this
module does it: before the compiled modules are imported it hashes every module and table of the package and,
when the hash differs from the one recorded beside the caches, deletes this package's cache files.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

STAMP = "hgrbs-jit-sources.sha256"


def sources(pkg: Path) -> list[Path]:
    """Every file the compiled code can be built from: all of the package's modules and data tables.

    Compiled functions read compile-time constants from any module they import (the guard's bounds in
    ``statistics.py``, the indices of ``layout.py`` and ``dofs.py``, ...), and listing the right ones by hand
    went stale once (``statistics.py`` was missing, so a changed ``MAX_DISPLACEMENT`` stayed compiled in).
    Hashing the whole package, as the FMU's content key does (``hgrbs_fmi/physics.py``), cannot miss one; an
    edit of a module with no compiled code costs one recompilation (~25 s), which is the honest price.
    Sub-packages (``turbine/``, whose compiled rotor the integrators inline) are hashed with the rest."""
    return sorted(q for q in Path(pkg).rglob("*") if q.is_file() and q.suffix in (".py", ".csv")
                  and "__pycache__" not in q.relative_to(pkg).parts)


def sources_hash(pkg: Path) -> str:
    h = hashlib.sha256()
    for p in sources(pkg):
        h.update(p.relative_to(pkg).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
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
        for folder in [cache, *(d for d in pkg.rglob("__pycache__") if d != cache)]:   # sub-packages' too
            for f in folder.iterdir():
                if f.suffix in (".nbi", ".nbc", ".warm"):      # .warm: hgrbs_fmi's first-compile markers
                    f.unlink()
                    removed = True
        stamp.write_text(digest + "\n")
        return removed
    except OSError:
        return False
