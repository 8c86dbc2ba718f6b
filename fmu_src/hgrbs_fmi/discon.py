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

ROSCO writes its ``.dbg`` files as ``<avcOUTNAME>.RO.dbg``: the caller chooses the folder (``root``).  What it
prints to the console (banner, warnings) goes to ``<root>.RO.log`` and the caller's ``log``, never to the
process's stdout (:class:`FortranConsole`).
This module ships inside the DrivetrainController FMU (slave glue); the physics package never imports it.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import tempfile
import threading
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


# One lock for every instance of the process, held over each DISCON call: file descriptor 1 is the process's,
# so two captures must not interleave (libcosim steps its FMUs in several threads; ctypes releases the GIL in
# DISCON).  It also keeps two copies' calls apart in the Fortran runtime they share (one libgfortran per
# soname in a process, whatever the copies): two first calls at once both open DISCON.IN, and gfortran ends
# the PROCESS with "Fortran runtime error: File already opened in another unit" (seen with two threads).
_CONSOLE_LOCK = threading.Lock()
_UNIT6 = ctypes.c_int32(6)


class FortranConsole:
    """ROSCO's console, captured: ROSCO prints its banner, warnings and notes with Fortran WRITE(*,*), i.e.
    gfortran's unit 6 on file descriptor 1, the HOST's stdout.  Around every DISCON call fd 1 points at
    ``path`` (a file of the instance, opened once), gfortran's unit 6 is flushed into it before fd 1 is given
    back, and the new text is returned for the instance's log.

    The flush is what makes it work: libgfortran buffers unit 6 whenever fd 1 is no terminal (a batch job's
    log, a pipe), and the runtime that ROSCO's copy binds to is often NOT the wheel's rosco.libs one but the
    first library of its soname in the process -- scipy.libs ships the same libgfortran-8f1e9814.so.5, loaded
    (and initialised, environment read) long before by ``import scipy``.  So GFORTRAN_UNBUFFERED_* set here
    came too late, a flush looked up in rosco.libs emptied another runtime's buffer, and the text sat in the
    buffer until exit, when libgfortran wrote it to the host's stdout after the host's last line.  Here the
    flush is ``_gfortran_flush_i4(6)`` looked up THROUGH the loaded copy (dlsym on its handle searches its
    dependencies: the runtime it really uses).  Cost: 5 system calls, ~15 us a call on the 2-core test machine
    (a system call ~1.5 us there; DISCON's own call ~18 us), i.e. ~1.5 ms per simulated second at DT 10 ms."""

    def __init__(self, lib, path: Path):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND | os.O_CLOEXEC, 0o644)
        self._pos = 0
        try:
            fl = lib._gfortran_flush_i4
            fl.argtypes, fl.restype = [ctypes.POINTER(ctypes.c_int32)], None
        except AttributeError:              # a library without gfortran's runtime: nothing to flush
            fl = None
        self._flush = fl

    def call(self, fn, *args) -> str:
        """fn(*args) with fd 1 on the capture file; returns the text it printed (decoded, '' if none)."""
        with _CONSOLE_LOCK:
            try:
                saved = os.dup(1)
            except OSError:                 # fd 1 closed: capture all the same, and close it again after
                saved = -1
            os.dup2(self._fd, 1)
            try:
                fn(*args)
            finally:
                if self._flush is not None:
                    self._flush(ctypes.byref(_UNIT6))
                if saved >= 0:
                    os.dup2(saved, 1)
                    os.close(saved)
                else:
                    os.close(1)
                end = os.lseek(self._fd, 0, os.SEEK_END)
        if end <= self._pos:
            return ""
        data = os.pread(self._fd, end - self._pos, self._pos)
        self._pos += len(data)
        return data.decode(errors="replace")

    def close(self) -> None:
        fd, self._fd = self._fd, -1
        if fd >= 0:
            os.close(fd)


class Discon:
    """One ROSCO controller: its own copy of the library, its DISCON.IN, its sample time ``dt``.

    ``root``: the path stem of ROSCO's own files (``<root>.RO.dbg`` when DISCON.IN's LoggingLevel > 0);
    its folder must exist.  Call :meth:`start` once (iStatus 0: ROSCO reads DISCON.IN and the rotor table),
    then :meth:`sample` once per sample time, then :meth:`close`.

    ``quiet`` (default): ROSCO's console text never reaches the process's stdout; it goes to
    ``<root>.RO.log`` (:class:`FortranConsole`) and, line by line, to ``log(line)`` if given (the FMU's logger).
    ``quiet=False`` leaves it on stdout."""

    def __init__(self, infile: str | os.PathLike, root: str | os.PathLike, dt: float, num_blades: int = 3,
                 lib: str | os.PathLike | None = None, quiet: bool = True, log=None):
        infile = Path(infile)
        if not infile.is_file():
            raise DisconError(f"DISCON.IN '{infile}' does not exist")
        if not (dt > 0.0):
            raise DisconError(f"sample time dt = {dt!r} s; allowed: > 0")
        self.infile, self.root, self.dt, self.quiet = infile.resolve(), Path(root), float(dt), quiet
        self._log = log
        self._console = None
        src = Path(lib) if lib is not None else library_path()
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
        if quiet:
            try:
                self._console = FortranConsole(self._lib, Path(str(self.root) + ".RO.log"))
            except OSError as exc:
                self._cleanup()
                raise DisconError(f"cannot open the file for ROSCO's console text {self.root}.RO.log: {exc}") from None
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
        args = (a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), ctypes.byref(self._fail), self._in, self._out,
                self._msg)
        if self._console is None:
            self._f(*args)
        else:
            # every call captured: ROSCO prints at its first and last call (banner, warnings, summary), with
            # LoggingLevel > 0 a status line every 10 s, and a warning whenever one arises
            text = self._console.call(self._f, *args)
            if text and self._log is not None:
                for line in text.splitlines():
                    if line.strip():
                        try:
                            self._log(line.rstrip())
                        except Exception:
                            pass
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
        console, self._console = getattr(self, "_console", None), None
        if console is not None:
            console.close()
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
