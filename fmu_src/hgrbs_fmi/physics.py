"""Where the physics package ``hgrbs`` comes from, for every FMU of the project.

numba's ``cache=True`` keys its on-disk cache on the source file's path and mtime, and fmpy/libcosim extract
every FMU into a new temporary folder, so importing ``hgrbs`` from an extraction folder would compile the
kernel afresh on every load (~4 s).  :func:`load_hgrbs` instead copies the packaged sources once (mtimes
kept) to a stable per-user folder keyed by their content hash, ``~/.cache/hgrbs-fmu/<key>/hgrbs``
(``$HGRBS_FMU_CACHE`` or ``$XDG_CACHE_HOME`` move it), and imports from there, so the JIT cache next to
them survives extraction folders.

Every slave calls it before anything imports ``hgrbs``: the gear stage in its ``__init__``, the drivetrain
slaves at module import (their ``VARIABLES`` tables need ``hgrbs.turbine``), with their own resources
folder.  Whichever FMU a process loads first decides the copy; later loads reuse ``sys.modules``, so all
FMUs of one process share one ``hgrbs`` (Python has one module per name).  An ``hgrbs`` already imported by
the host (e.g. the installed package in a Python host) is used as is, but compared with the packaged one:
:func:`mismatch` says how they differ (version, or same version and other content), so the slave can log
a warning.  Nothing here raises for a cache problem: a read-only home falls back to the extraction folder.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

CACHE_KEEP_DAYS = 14
_VERSION_RE = re.compile(r"""^__version__\s*=\s*["']([^"']+)["']""", re.M)
_KEYS: dict[str, str] = {}          # folder -> content key (each folder is hashed once per process)
NOT_LOADED_BY_FMUS = ("analysis.py", "results.py")
"""Modules of ``hgrbs`` that no FMU imports (spectra, line identification and the library's result object: a
host's business), left out of the content key, so that editing a spectrum function keeps every FMU's cache.
``tests/test_fmu_built.py`` runs every built FMU in a fresh process and checks that none of them is loaded."""


def cache_root() -> Path:
    env = os.environ.get("HGRBS_FMU_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hgrbs-fmu"


def content_key(src: Path) -> str:
    """Hash of every file of the package folder ``src`` (names and bytes) that an FMU can load: ``__pycache__``
    and :data:`NOT_LOADED_BY_FMUS` left out."""
    h = hashlib.sha256()
    for p in sorted(q for q in Path(src).rglob("*") if q.is_file() and "__pycache__" not in q.parts
                    and q.relative_to(src).as_posix() not in NOT_LOADED_BY_FMUS):
        h.update(p.relative_to(src).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:20]


def _key(src: Path) -> str:
    k = str(Path(src).resolve())
    if k not in _KEYS:
        _KEYS[k] = content_key(src)
    return _KEYS[k]


def mark_used_and_prune(root: Path, current: Path) -> None:
    """Touch the folder in use; remove copies of other source versions unused for CACHE_KEEP_DAYS (every
    edit of the physics makes a new one).  Best effort: never fails a load."""
    try:
        (current / ".last-used").touch()
        horizon = time.time() - CACHE_KEEP_DAYS * 86400.0
        for d in root.iterdir():
            if d == current or not d.is_dir():
                continue
            stamp = d / ".last-used"
            used = stamp.stat().st_mtime if stamp.exists() else d.stat().st_mtime
            if used < horizon:
                shutil.rmtree(d, ignore_errors=True)
    except OSError:
        pass


def packaged_version(resources_dir) -> str | None:
    """``__version__`` of the packaged ``hgrbs`` (read from its ``__init__.py``, not imported)."""
    try:
        text = (Path(resources_dir) / "hgrbs" / "__init__.py").read_text(encoding="utf-8")
    except OSError:
        return None
    m = _VERSION_RE.search(text)
    return m.group(1) if m else None


def mismatch(hg, resources_dir) -> str | None:
    """How the ``hgrbs`` in use differs from the one packaged in ``resources_dir``; None when it is the
    same version with the same content (or there is no packaged copy to compare with).  Never raises."""
    try:
        if resources_dir is None or not (Path(resources_dir) / "hgrbs" / "__init__.py").is_file():
            return None
        where = Path(hg.__file__).parent
        have, want = getattr(hg, "__version__", None), packaged_version(resources_dir)
        if have != want:
            return (f"the hgrbs already imported in this process (version {have}, {where}) is not the version "
                    f"this FMU packages ({want}); the imported one is used")
        if _key(where) != _key(Path(resources_dir) / "hgrbs"):
            return (f"the hgrbs already imported in this process ({where}) has the same version ({have}) but "
                    "other sources than the ones this FMU packages; the imported one is used")
    except Exception as exc:            # a comparison problem is not a load problem
        return f"could not compare the imported hgrbs with the packaged one: {exc!r}"
    return None


def load_hgrbs(resources_dir):
    """Return the ``hgrbs`` module to use (see the module docstring).  ``resources_dir``: the folder that
    holds the packaged ``hgrbs/`` (the FMU's resources folder); None: a plain ``import hgrbs``."""
    hg = sys.modules.get("hgrbs")
    if hg is not None:
        return hg
    if resources_dir is None:
        import hgrbs as hg
        return hg
    src = Path(resources_dir) / "hgrbs"
    target = None
    try:
        root = cache_root()
        target = root / _key(src)
        if not (target / "hgrbs" / "__init__.py").exists():
            root.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=root))
            shutil.copytree(src, tmp / "hgrbs", copy_function=shutil.copy2,
                            ignore=shutil.ignore_patterns("__pycache__"))
            try:
                os.rename(tmp, target)          # atomic; a concurrent first load may have won
            except OSError:
                shutil.rmtree(tmp, ignore_errors=True)
        mark_used_and_prune(root, target)
    except OSError:
        target = None                           # read-only home: fall back to the extraction folder
    where = str(target) if target is not None else str(resources_dir)
    sys.path.insert(0, where)
    try:
        import hgrbs as hg
    finally:
        sys.path.remove(where)
    return hg


# ---- the first compile, announced ---------------------------------------------------------------------------
# numba compiles the physics at its first use in a folder (~30 s for the gear stage, 1-2 min for the drivetrain
# variant on one core of this project's machine), then loads it from disk in < 1 s.  A slave whose model has
# not run from this copy of hgrbs yet says so when it is instantiated (a warning: hosts show it in their default
# mode, before the wait in exitInitializationMode and the first steps); its first successful doStep leaves a
# marker beside numba's cache files, which hgrbs._jitcache drops together with them.
WARM_SUFFIX = ".warm"


def warm_marker(hg, model_id: str) -> Path:
    return Path(hg.__file__).resolve().parent / "__pycache__" / f"{model_id}{WARM_SUFFIX}"


def is_warm(hg, model_id: str) -> bool:
    try:
        return warm_marker(hg, model_id).exists()
    except OSError:
        return False


def mark_warm(hg, model_id: str) -> None:
    try:
        m = warm_marker(hg, model_id)
        m.parent.mkdir(exist_ok=True)
        m.write_text(time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()) + "\n")
    except OSError:
        pass                                        # a read-only folder: the announcement repeats, nothing else


def first_compile_message(hg, model_id: str) -> str:
    where = Path(hg.__file__).resolve().parent
    return (f"{model_id}: first use of its compiled physics from {where} on this machine: numba compiles it "
            "now, once (about 30 s for HelicalGearStage and 1-2 min for HelicalGearStageDrivetrain on one core), "
            "so exitInitializationMode and the first steps wait for it; later instantiations load it from "
            "disk in under 1 s. build_fmu.py warms it on the machine that builds the FMUs.")
