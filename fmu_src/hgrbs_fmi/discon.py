"""ROSCO's compiled controller (the ``libdiscon`` the ``rosco`` package installs, ``rosco.discon_lib_path``)
called through the Bladed DLL interface: ``DISCON(avrSWAP, aviFAIL, accINFILE, avcOUTNAME, avcMSG)``.

Why not ``rosco.toolbox.control_interface.ControllerInterface``: it loads the library by its installed path,
so every instance in a process shares ROSCO's Fortran module state (``SAVE`` variables: filters, integrators,
the wind-speed estimator), and it imports zmq.  Here each :class:`Discon` loads its OWN copy of the library
(a file copied into a private folder, loaded with RTLD_LOCAL), so two controllers in one process are
independent; the copy is unloaded and removed by :meth:`Discon.close`.  The avrSWAP records used are those of
the Bladed interface as ROSCO reads them (ReadSetParameters.f90 ``ReadAvrSWAP``; 1-based in the comments):

  1 iStatus (0 first call, 1 running, -1 last call)   2 time [s]   3 sample time [s]   4, 33, 34 blade pitch [rad]
  15 measured electrical power [W]   20 generator speed [rad/s]   21 rotor speed [rad/s]   23 measured torque [N.m]
  27 hub wind speed [m/s]   49-51 string lengths   61 number of blades   129 size of avrSWAP
  returned: 42-45 pitch demands [rad], 47 generator torque demand [N.m]

ROSCO reads no sample time of its own: DISCON.IN holds none, it takes record 3 (the caller's).  So the sample
time is the caller's choice (the FMU's parameter ``DT``), and every filter is discretised at it.

ROSCO writes its ``.dbg`` files as ``<avcOUTNAME>.RO.dbg``: the caller chooses the folder (``root``).
This module ships inside the DrivetrainController FMU (slave glue); the physics package never imports it.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

AVR_SIZE = 2000          # > 1000: ROSCO's extended interface records (unused here, Ext_Interface = 0) fit too
MSG_SIZE = 1024


class DisconError(RuntimeError):
    """ROSCO returned aviFAIL < 0 (its message), or the library could not be loaded."""


def library_path() -> Path:
    """The compiled ROSCO library of the installed ``rosco`` package."""
    try:
        import rosco
    except Exception as exc:                      # rosco raises a bare Exception when its library is missing
        raise DisconError(f"the rosco package (NREL ROSCO, pip install rosco) cannot be imported: {exc}") from None
    p = getattr(rosco, "discon_lib_path", None)
    if not p or not Path(p).is_file():
        raise DisconError(f"rosco.discon_lib_path = {p!r} is not a file: the rosco wheel has no compiled library")
    return Path(p)


@contextlib.contextmanager
def _quiet_stdout(enabled: bool = True, flush=None):
    """ROSCO prints its banner and notes with Fortran WRITE(*,*) to file descriptor 1: sent to /dev/null
    (the host's console is not ours to fill); its errors come back in avcMSG.  ``flush`` empties gfortran's
    buffer of unit 6 before the descriptor is given back (it buffers when fd 1 is no terminal)."""
    if not enabled:
        yield
        return
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)
        yield
    finally:
        if flush is not None:
            try:
                flush(None)                # _gfortran_flush_i4(NULL): every unit
            except Exception:
                pass
        os.dup2(saved, 1)
        os.close(saved)


class Discon:
    """One ROSCO controller: its own copy of the library, its DISCON.IN, its sample time ``dt``.

    ``root``: the path stem of ROSCO's own files (``<root>.RO.dbg`` when DISCON.IN's LoggingLevel > 0);
    its folder must exist.  Call :meth:`start` once (iStatus 0: ROSCO reads DISCON.IN and the rotor table),
    then :meth:`sample` once per sample time, then :meth:`close`."""

    def __init__(self, infile: str | os.PathLike, root: str | os.PathLike, dt: float, num_blades: int = 3,
                 lib: str | os.PathLike | None = None, quiet: bool = True):
        infile = Path(infile)
        if not infile.is_file():
            raise DisconError(f"DISCON.IN '{infile}' does not exist")
        if not (dt > 0.0):
            raise DisconError(f"sample time dt = {dt!r} s; allowed: > 0")
        self.infile, self.root, self.dt, self.quiet = infile.resolve(), Path(root), float(dt), quiet
        src = Path(lib) if lib is not None else library_path()
        # gfortran buffers unit 6 when it is no terminal, and would flush ROSCO's banner after our redirect:
        # unbuffered (read when libgfortran initialises, i.e. before the first copy loads)
        os.environ.setdefault("GFORTRAN_UNBUFFERED_PRECONNECTED", "y")
        # the private copy: <tmp>/inst/lib/libdiscon.so, with <tmp>/rosco.libs -> the wheel's bundled runtime
        # (the library's RPATH is $ORIGIN/../../rosco.libs)
        self._dir = Path(tempfile.mkdtemp(prefix="hgrbs_rosco_"))
        self._lib = None
        try:
            (self._dir / "inst" / "lib").mkdir(parents=True)
            libs = src.parent.parent.parent / "rosco.libs"
            if libs.is_dir():
                os.symlink(libs, self._dir / "rosco.libs")
            copy = self._dir / "inst" / "lib" / src.name
            shutil.copy2(src, copy)
            self._lib = ctypes.CDLL(str(copy), mode=os.RTLD_LOCAL | os.RTLD_NOW)
            f = self._lib.DISCON
        except Exception as exc:
            self._cleanup()
            raise DisconError(f"cannot load ROSCO's library {src}: {exc}") from None
        self._flush = None
        for g in sorted(libs.glob("libgfortran*.so*")) if libs.is_dir() else ():
            try:
                fl = ctypes.CDLL(str(g)).__getattr__("_gfortran_flush_i4")   # the runtime the copy uses
                fl.argtypes, fl.restype = [ctypes.c_void_p], None
                self._flush = fl
            except Exception:
                pass
        f.restype = None
        f.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_int32), ctypes.c_char_p,
                      ctypes.c_char_p, ctypes.c_char_p]
        self._f = f
        self.avr = np.zeros(AVR_SIZE, dtype=np.float32)
        self._fail = ctypes.c_int32(0)
        self._in = str(self.infile).encode() + b"\0"
        # OpenFAST's convention: the name with an extension (GetRoot strips it, with the C NUL after it)
        self._out = (str(self.root) + ".hgrbs").encode() + b"\0"
        self._msg = ctypes.create_string_buffer(MSG_SIZE)
        self.num_blades = int(num_blades)
        self.torque = 0.0
        self.pitch = 0.0
        self.calls = 0
        self.finished = False

    # ---- the call -----------------------------------------------------------------------------------------
    def _call(self, status: int, t: float, inputs: dict) -> None:
        a = self.avr
        a[0] = status
        a[1] = t
        a[2] = self.dt
        b = inputs["pitch"]
        a[3] = a[32] = a[33] = b
        a[14] = inputs["P_gen"]
        a[19] = inputs["w_gen"]
        a[20] = inputs["w_rotor"]
        a[22] = inputs["T_gen"]
        a[26] = inputs["v"]
        a[48] = MSG_SIZE
        a[49] = len(self._in)
        a[50] = len(self._out)
        a[60] = self.num_blades
        a[128] = AVR_SIZE
        self._fail.value = 0
        # ROSCO prints at its first and last call (banner, warnings, summary) and, with LoggingLevel > 0, a
        # status line at every multiple of 10 s: only those calls are redirected (the redirect costs ~0.1 ms)
        loud = status != 1 or abs(t / 10.0 - round(t / 10.0)) < 1e-9
        with _quiet_stdout(self.quiet and loud, self._flush):
            self._f(a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), ctypes.byref(self._fail), self._in,
                    self._out, self._msg)
        self.calls += 1
        if self._fail.value < 0:
            msg = self._msg.value.decode(errors="replace").strip()
            raise DisconError(f"ROSCO (DISCON, iStatus {status}, t = {t:.6g} s) failed: {msg or 'no message'}")
        self.torque = float(a[46])
        self.pitch = float(a[41])

    def start(self, t: float, inputs: dict) -> None:
        """The first call (iStatus 0): ROSCO reads DISCON.IN and its rotor table, initialises at ``inputs``."""
        self._call(0, t, inputs)

    def sample(self, t: float, inputs: dict) -> None:
        self._call(1, t, inputs)

    def close(self, t: float | None = None, inputs: dict | None = None) -> None:
        """The last call (iStatus -1: ROSCO closes its files), then the copy is unloaded and removed."""
        try:
            if self._lib is not None and self.calls and not self.finished and inputs is not None:
                self.finished = True
                try:
                    self._call(-1, t or 0.0, inputs)
                except DisconError:
                    pass
        finally:
            self._cleanup()

    def _cleanup(self) -> None:
        lib, self._lib = self._lib, None
        if lib is not None:
            try:
                dlclose = ctypes.CDLL(None).dlclose
                dlclose.argtypes = [ctypes.c_void_p]
                dlclose(lib._handle)
            except Exception:
                pass
        d = getattr(self, "_dir", None)
        if d is not None:
            shutil.rmtree(d, ignore_errors=True)
            self._dir = None

    def __del__(self):
        try:
            self._cleanup()
        except Exception:
            pass
