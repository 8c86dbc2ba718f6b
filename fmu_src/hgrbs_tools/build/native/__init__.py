"""Put the hgrbs C loader (loader.c) in front of pythonfmu's binary in a built FMU.

pythonfmu 0.7's ``binaries/linux64/<id>.so`` does not link libpython, so a C host without Python
(OMSimulator, fmusim, the FMU Compliance Checker) cannot load it.  ``install_loader`` compiles
loader.c with the system C compiler and rewrites the FMU:

- ``binaries/linux64/<id>.pythonfmu.so``  pythonfmu's binary, renamed
- ``binaries/linux64/<id>.so``            the loader (the name hosts open)
- ``binaries/linux64/<id>.hgrbs-python.cfg``  the building interpreter: libpython, home (stdlib),
  the sys.path entries with the packages (site-packages) and the python executable.  These paths tie
  the FMU to the machine/environment that built it; each can be overridden at run time by
  HGRBS_FMU_LIBPYTHON, HGRBS_FMU_PYTHONHOME, HGRBS_FMU_PYTHONPATH, HGRBS_FMU_PYTHON (see docs/hosts.md).

What is written by hand here and why: no library compiles a C file to a shared object without a build
system (setuptools' compiler classes build Python extension modules and are deprecated with distutils),
and zipfile cannot replace a member in place, so the archive is re-zipped member by member.
"""
from __future__ import annotations

import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

LOADER_C = Path(__file__).with_name("loader.c")
PLATFORM = "linux64"
INNER_SUFFIX = ".pythonfmu.so"
CONFIG_SUFFIX = ".hgrbs-python.cfg"


def find_compiler(cc: str | None = None) -> str | None:
    """The C compiler to use: ``cc`` if given (a name or path), else $CC, ``cc`` or ``gcc`` on PATH."""
    import os
    for cand in ([cc] if cc else [os.environ.get("CC"), "cc", "gcc"]):
        if cand:
            found = shutil.which(cand)
            if found:
                return found
    return None


def libpython_path() -> Path | None:
    """The shared libpython of the running interpreter (None if it is linked statically)."""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    for key in ("INSTSONAME", "LDLIBRARY"):
        name = sysconfig.get_config_var(key)
        if name and (name.endswith(".so") or ".so." in name):
            p = Path(libdir) / name
            if p.exists():
                return p
    return None


def python_config() -> dict[str, str]:
    """What the loader needs to start this interpreter's environment in a process without Python."""
    lib = libpython_path()
    if lib is None:
        raise RuntimeError(f"{sys.executable} has no shared libpython (built without --enable-shared)")
    packages = [p for p in site.getsitepackages() if Path(p).is_dir()]
    if site.ENABLE_USER_SITE and Path(site.getusersitepackages()).is_dir():
        packages.append(site.getusersitepackages())
    return {"libpython": str(lib), "pythonhome": sys.base_prefix, "pythonpath": ":".join(packages),
            "python": sys.executable}


def model_identifier(fmu: zipfile.ZipFile) -> str:
    root = ElementTree.fromstring(fmu.read("modelDescription.xml"))
    cs = root.find("CoSimulation")
    if cs is None:
        raise RuntimeError("modelDescription.xml has no CoSimulation element")
    return cs.get("modelIdentifier")


def compile_loader(out: Path, cc: str) -> None:
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").exists():
        raise RuntimeError(f"Python.h not found in {include} (install the Python development headers)")
    cmd = [cc, "-O2", "-fPIC", "-shared", f"-I{include}", "-o", str(out), str(LOADER_C), "-ldl", "-pthread"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"compiling the loader failed ({' '.join(cmd)}):\n{res.stderr}")


def install_loader(fmu_path: Path, *, cc: str | None = None, log=print) -> bool:
    """Install the loader into ``fmu_path`` (rewritten in place, atomically).  Returns True when
    installed; False (after one line through ``log``) when no C compiler is available.  Installing
    into an FMU that already has the loader replaces it (pythonfmu's binary is kept)."""
    fmu_path = Path(fmu_path)
    compiler = find_compiler(cc)
    if compiler is None:
        log(f"{fmu_path.name}: no C compiler found (cc/gcc): the FMU is left as pythonfmu built it "
            "(C hosts without Python cannot load it; see docs/hosts.md)")
        return False
    with zipfile.ZipFile(fmu_path) as z:
        mid = model_identifier(z)
        names = set(z.namelist())
    outer = f"binaries/{PLATFORM}/{mid}.so"
    inner = f"binaries/{PLATFORM}/{mid}{INNER_SUFFIX}"
    config = f"binaries/{PLATFORM}/{mid}{CONFIG_SUFFIX}"
    if outer not in names and inner not in names:
        raise RuntimeError(f"{fmu_path}: no {outer} (not a pythonfmu FMU for {PLATFORM}?)")
    cfg = python_config()
    cfg_text = ("# hgrbs loader: the Python environment that built this FMU (override with the environment\n"
                "# variables HGRBS_FMU_LIBPYTHON, HGRBS_FMU_PYTHONHOME, HGRBS_FMU_PYTHONPATH, HGRBS_FMU_PYTHON)\n"
                + "".join(f"{k}={v}\n" for k, v in cfg.items()))
    with tempfile.TemporaryDirectory(prefix="hgrbs_loader_") as tmp:
        so = Path(tmp) / "loader.so"
        compile_loader(so, compiler)
        part = fmu_path.with_name(fmu_path.name + ".part")
        with zipfile.ZipFile(fmu_path) as zin, zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                if item.filename in (outer, inner, config):
                    continue
                zout.writestr(item, zin.read(item.filename))
            # pythonfmu's binary: the renamed copy if the loader was installed before, else <id>.so
            zout.writestr(inner, zin.read(inner if inner in names else outer))
            zout.write(so, outer)
            zout.writestr(config, cfg_text)
        part.replace(fmu_path)
    return True
