"""Run the built gear stage FMU through fmpy (a host, not the physics: nothing here is imported by the
model or the FMU).

    >>> from hgrbs_tools.hosts.fmpy_host import simulate, start_values
    >>> res = simulate(stop=0.1, step=1e-4, start_values=start_values(sets={"n_in": 700}))
    >>> res["mesh.F"]                     # a hgrbs.results.Result, as GearStage.simulate returns

``GearStageInstance`` drives one FMU2Slave instance step by step (logs captured, state get/set), for
tests and benchmarks.
"""
from __future__ import annotations

import ctypes
import shutil
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from hgrbs.dofs import INPUT_NAMES, OUTPUT_NAMES
from hgrbs.params import ParameterError, Parameters

from hgrbs_tools.common.paths import ROOT
DEFAULT_FMU = ROOT / "build" / "HelicalGearStage.fmu"


class FMUHostError(RuntimeError):
    """The FMU refused a call (fmi2Discard/fmi2Error/fmi2Fatal); carries the FMU's log messages."""

    def __init__(self, message: str, log: list | None = None):
        self.log = list(log or [])
        detail = "".join(f"\n  [{lvl}] {msg}" for lvl, msg in self.log if lvl in ("error", "discard", "fatal"))
        super().__init__(message + detail)


# ---- the host's logger: one helper for every fmpy-driven host of the project -------------------------------
STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")


def status_label(status: int) -> str:
    """fmi2Status -> "ok", "warning", ..., the number itself if out of range."""
    return STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)


def _text(b) -> str:
    return b.decode("utf-8", "replace") if isinstance(b, bytes) else ("" if b is None else str(b))


# fmpy's logger proxy (fmpy/logging: the C function that formats the printf-style message) forwards to ONE
# process-wide target, the logger of the callbacks last passed to addLoggerProxy; fmpy's simulate_fmu and
# every FMU2Slave with its own callbacks set it, and when that ctypes callback object is freed the target
# dangles: the next message of any FMU instantiated with fmpy's default callbacks calls freed memory (a
# segfault, seen in the test suite when the drivetrain rotor logged its start check; docs/hosts.md has a
# reproduction for fmpy).  The project's hosts therefore route every message through one permanent
# dispatcher (never freed) that finds the handler by the callbacks' componentEnvironment, and re-arm it after
# each simulate_fmu call that passed a logger of its own.
_ROUTES: dict[int, Callable] = {}
_NEXT = [1]


def _dispatch(env, instance, status, category, message):
    handler = _ROUTES.get(int(env or 0))
    if handler is None:                                  # an FMU on fmpy's default callbacks
        from fmpy.fmi2 import printLogMessage
        return printLogMessage(env, instance, status, category, message)
    handler(_text(instance), status_label(status), _text(message))


def _permanent():
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE
    global _DISPATCH
    try:
        return _DISPATCH
    except NameError:
        _DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)     # module-level: lives as long as the process
        return _DISPATCH


def rearm_logger_proxy() -> None:
    """Point fmpy's logger proxy at the permanent dispatcher again (after a call that set its own logger)."""
    from fmpy.fmi2 import fmi2CallbackFunctions
    from fmpy.logging import addLoggerProxy
    cb = fmi2CallbackFunctions()
    cb.logger = _permanent()
    addLoggerProxy(ctypes.byref(cb))


def fmi2_callbacks(log: Callable[[str, str, str], None]):
    """fmi2CallbackFunctions whose logger calls ``log(instance, label, message)`` (``status_label``; the
    printf-style message formatted by fmpy's C proxy, through the permanent dispatcher).  Keep the returned
    object alive as long as the instance: the FMU holds pointers into it; the route goes with it."""
    import weakref
    from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, free)
    from fmpy.logging import addLoggerProxy

    key = _NEXT[0]
    _NEXT[0] += 1
    _ROUTES[key] = log
    cb = fmi2CallbackFunctions()
    cb.logger = _permanent()
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    addLoggerProxy(ctypes.byref(cb))
    weakref.finalize(cb, _ROUTES.pop, key, None)
    return cb


# ---- input time series ---------------------------------------------------------------------------------
_PREFIX = {"k": 1e3, "M": 1e6, "m": 1e-3, "u": 1e-6, "\u00b5": 1e-6, "G": 1e9}


def _unit_factor(unit: str, want: str, where: str) -> float:
    """Factor from ``unit`` to the FMU's unit ``want`` (hgrbs.units; an SI prefix on the first symbol is
    allowed: kN.m, mm, um)."""
    from hgrbs.units import UNITS, same_dimension
    unit = unit.strip()
    if unit in ("", want):
        return 1.0
    cands = [(unit, 1.0)]
    if len(unit) > 1 and unit[0] in _PREFIX:
        cands.append((unit[1:], _PREFIX[unit[0]]))
    w = UNITS.get(want)
    for name, pre in cands:
        spec = UNITS.get(name)
        if spec is not None and w is not None and same_dimension(spec[0], w[0]):
            return pre * spec[1] / w[1]
    raise ParameterError(where, unit, f"a unit of the dimension of {want!r} (e.g. {want}, k{want})",
                         reason="not a convertible unit")


def read_input_series(path: Path | str, fmu_vars: Mapping) -> np.ndarray:
    """A CSV time series for fmpy's ``input=``: a ``time`` column [s] and a column per input, its header
    ``NAME`` (the FMU's unit) or ``NAME [unit]`` (converted to the FMU's unit).  Returns the structured
    array fmpy takes; raises ParameterError naming the column."""
    import csv
    with open(path, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise ParameterError("--input", str(path), "a CSV file with a header and at least one row",
                             reason="empty")
    cols = []
    for h in rows[0]:
        h = h.strip()
        name, unit = (h.split("[", 1)[0].strip(), h.split("[", 1)[1].rstrip("]").strip()) if "[" in h else (h, "")
        cols.append((name, unit))
    if cols[0][0] != "time":
        raise ParameterError("--input", cols[0][0], "'time' as the first column", reason="not the time column")
    data = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float)
    if data.shape[1] != len(cols):
        raise ParameterError("--input", str(path), f"{len(cols)} values in every row", reason="ragged")
    out = np.zeros(data.shape[0], dtype=[(n, float) for n, _ in cols])
    for k, (name, unit) in enumerate(cols):
        if k == 0:
            out["time"] = data[:, 0] * _unit_factor(unit, "s", "--input time")
            continue
        v = fmu_vars.get(name)
        if v is None or v.causality != "input":
            raise ParameterError(f"--input column {name!r}", name, "an input of the FMU: "
                                 + ", ".join(n for n, x in fmu_vars.items() if x.causality == "input"),
                                 reason="not an input")
        out[name] = data[:, k] * _unit_factor(unit, v.unit or "1", f"--input column {name!r}")
    if np.any(np.diff(out["time"]) < 0):
        raise ParameterError("--input", str(path), "non-decreasing times", reason="not sorted")
    return out


# ---- the FMU file ----------------------------------------------------------------------------------
def build(build_dir: Path | None = None) -> Path:
    """Build build/HelicalGearStage.fmu with the project's recipe (hgrbs_tools.build.fmus)."""
    from hgrbs_tools.build.fmus import build_model
    return build_model("HelicalGearStage", Path(build_dir) if build_dir else ROOT / "build")


def _sources_mtime() -> float:
    from hgrbs_tools.build import fmus
    from hgrbs_tools.build.fmus import SHIPPED, model_dir
    files = [*model_dir("HelicalGearStage").rglob("*.py"), Path(fmus.__file__)]
    for pkg in SHIPPED:
        files += [f for f in pkg.rglob("*") if f.suffix in (".py", ".csv")]
    return max((f.stat().st_mtime for f in files if f.exists()), default=0.0)


def ensure_fmu(path: Path | str | None = None) -> Path:
    """The FMU at ``path`` (default build/HelicalGearStage.fmu); the default one is built when it is
    missing or older than its sources.  Another path must exist."""
    p = Path(path) if path is not None else DEFAULT_FMU
    is_default = p.resolve() == DEFAULT_FMU.resolve()
    if not p.exists() and not is_default:
        raise FileNotFoundError(f"FMU not found: {p}")
    if is_default and (not p.exists() or p.stat().st_mtime < _sources_mtime()):
        p = build(p.parent)
    return p


def variables(fmu: Path | str) -> dict:
    """{name: fmpy ScalarVariable} of the FMU's model description."""
    from fmpy import read_model_description
    return {v.name: v for v in read_model_description(str(fmu)).modelVariables}


# ---- start values ------------------------------------------------------------------------------------
from hgrbs_tools.common.values import parse_set  # noqa: E402,F401  (NAME=VALUE items: the one parser)


def start_values(params: Parameters | None = None, ssv: Path | str | None = None,
                 sets: Mapping | None = None, fmu: Path | str | None = None) -> dict:
    """Start values for the FMU: the parameters that differ from the defaults, then an SSV file's
    values (converted to the FMU's units), then ``sets``.  Names are checked against the FMU's
    variables when ``fmu`` is given."""
    from hgrbs.params import SPEC
    from hgrbs.ssv import read_ssv
    out: dict = {}
    if params is not None:
        out.update({k: v for k, v in params.items() if v != SPEC[k].default})
    fmu_vars = variables(fmu) if fmu is not None else None
    if ssv is not None:
        units = ({n: v.unit for n, v in fmu_vars.items() if v.unit} if fmu_vars is not None
                 else {s.name: s.unit for s in SPEC.values()})
        for name, (value, _unit) in read_ssv(ssv, expected_units=units).items():
            if fmu_vars is not None and name not in fmu_vars:
                raise ParameterError(name, value, "a variable of the FMU",
                                     reason=f"not a variable of the FMU (in {Path(ssv).name})")
            if fmu_vars is not None and fmu_vars[name].type == "Integer":
                value = int(value)
            out[name] = value
    for k, v in (sets or {}).items():
        out[k] = v
    if fmu_vars is not None:
        for k in out:
            if k not in fmu_vars:
                raise ParameterError(k, out[k], "a variable of the FMU", reason="not a variable of the FMU")
            if fmu_vars[k].causality not in ("input", "parameter"):
                raise ParameterError(k, out[k], "an input or parameter of the FMU",
                                     reason=f"of causality {fmu_vars[k].causality}, which cannot be set")
    return out


def parameters_of(values: Mapping) -> tuple[Parameters, np.ndarray]:
    """Parameters and input vector the start values describe (for the Result and the spectral lines)."""
    from hgrbs.params import SPEC
    p = Parameters({k: v for k, v in values.items() if k in SPEC and SPEC[k].causality == "parameter"})
    u = np.array([float(values.get(n, p[n])) for n in INPUT_NAMES])
    return p, u


# ---- simulate_fmu ------------------------------------------------------------------------------------
def simulate(fmu: Path | str | None = None, stop: float = 2.0, step: float = 1e-4, start: float = 0.0,
             start_values: Mapping | None = None, output: list[str] | None = None,
             progress: bool | None = None, logger: Callable | None = None, input: np.ndarray | None = None):
    """Run the FMU with fmpy ``simulate_fmu`` (communication step = output interval = ``step``) and
    return a :class:`hgrbs.results.Result`.  ``progress``: a tqdm bar (default: on for runs of more
    than 2000 steps).  ``input``: a structured array (``read_input_series``) that drives the inputs.
    Raises FMUHostError with the FMU's log messages when a call is refused."""
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException

    from hgrbs.results import Result

    fmu = ensure_fmu(fmu)
    sv = dict(start_values or {})
    names = list(output or OUTPUT_NAMES)
    n_steps = int(round((stop - start) / step))
    show = progress if progress is not None else n_steps > 2000
    bar = None
    messages: list[tuple[str, str]] = []
    def log(env, instance, status, category, message):
        lvl, text = status_label(status), _text(message)
        messages.append((lvl, text))
        if logger is not None:
            logger(lvl, text)

    step_finished = None
    if show:
        from tqdm import tqdm
        bar = tqdm(total=n_steps, unit="step", desc="simulate", mininterval=0.5)

        def step_finished(time, recorder):
            k = int(round((time - start) / step))
            bar.update(k - bar.n)
            return True
    try:
        r = simulate_fmu(str(fmu), start_time=start, stop_time=stop, output_interval=step,
                         start_values=sv, output=names, step_finished=step_finished, logger=log,
                         input=input, debug_logging=True)   # pythonfmu forwards no message at all with loggingOn=false
    except FMICallException as exc:
        raise FMUHostError(f"{fmu.name}: {exc}" + ("" if _has_error(messages) else
                                                   " (the FMU logged no message)"), messages) from None
    except Exception as exc:          # fmpy's own errors (e.g. a variable it cannot set)
        raise FMUHostError(f"{fmu.name}: {type(exc).__name__}: {_plain(exc)}", messages) from None
    finally:
        rearm_logger_proxy()                 # simulate_fmu pointed fmpy's proxy at its own, now freed, logger
        if bar is not None:
            bar.close()
    # on fmi2Discard fmpy ends the run early (fmi2Terminated) without raising: an error is still an error
    bad = [m for lvl, m in messages if lvl in ("discard", "error", "fatal")]
    t_last = float(r["time"][-1]) if len(r) else start
    if bad or t_last < stop - 0.5 * step:
        raise FMUHostError(f"{fmu.name}: the run stopped at t = {t_last:.9g} s of {stop:g} s", messages)
    data = np.column_stack([r[n] for n in names])
    try:
        params, u = parameters_of(sv)
    except ParameterError:
        params, u = None, None
    return Result(np.asarray(r["time"], dtype=float), data, tuple(names), params, u)


def _has_error(messages) -> bool:
    return any(lvl in ("discard", "error", "fatal") for lvl, _ in messages)


def _plain(obj) -> str:
    """Text of an exception or value with numpy scalars shown as plain values (no np.str_('...'))."""
    import re
    return re.sub(r"np\.(?:str_|float64|int64)\(('?)(.*?)\1\)", r"\2", str(obj))


# ---- one instance, step by step ------------------------------------------------------------------------
class GearStageInstance:
    """One FMU2Slave instance of the FMU with its log captured: ``with GearStageInstance(fmu) as g:
    g.initialize(start_values); g.step(1e-4); g.outputs()``.  FMI calls that fail raise
    fmpy's FMICallException (its ``status`` is the FMI status); ``self.log`` holds the messages."""

    def __init__(self, fmu: Path | str, instance_name: str = "gear_stage", unzip_dir: Path | str | None = None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.fmu = Path(fmu)
        self.md = read_model_description(str(self.fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.vars.items()}
        self._own_dir = unzip_dir is None
        self.unzip_dir = extract(str(self.fmu), unzipdir=None if unzip_dir is None else str(unzip_dir))
        self.log: list[tuple[str, str]] = []

        cb = fmi2_callbacks(lambda instance, lvl, msg: self.log.append((lvl, msg)))
        self._callbacks = cb
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.slave.instantiate(callbacks=cb, loggingOn=True)
        self.out_vrs = [self.vr[n] for n in OUTPUT_NAMES]
        self.t = 0.0
        self._freed = False

    # values
    def set(self, values: Mapping) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "String":
                self.slave.setString([v.valueReference], [str(value)])
            else:
                self.slave.setBoolean([v.valueReference], [bool(value)])

    def get(self, name: str):
        v = self.vars[name]
        if v.type == "Real":
            return self.slave.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.slave.getInteger([v.valueReference])[0]
        if v.type == "String":
            return self.slave.getString([v.valueReference])[0].decode()
        return self.slave.getBoolean([v.valueReference])[0]

    def outputs(self) -> np.ndarray:
        return np.array(self.slave.getReal(self.out_vrs))

    # life cycle
    def initialize(self, values: Mapping | None = None, start_time: float = 0.0) -> None:
        self.t = start_time
        self.set(values or {})
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def step(self, h: float) -> int:
        """One doStep of size h from the current time; returns the FMI status (raises above warning)."""
        status = self.slave.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t = self.t + h
        return 0 if status is None else int(status)     # fmpy returns None for fmi2OK

    def run(self, stop: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Steps of dt on the grid t0 + k dt up to ``stop``; returns (times, outputs) incl. the start."""
        t0 = self.t
        n = int(round((stop - t0) / dt))
        out = np.empty((n + 1, len(OUTPUT_NAMES)))
        out[0] = self.outputs()
        times = t0 + dt * np.arange(n + 1)
        for k in range(n):
            self.slave.doStep(currentCommunicationPoint=times[k], communicationStepSize=times[k + 1] - times[k])
            out[k + 1] = self.outputs()
        self.t = float(times[-1])
        return times, out

    def errors(self) -> list[str]:
        return [m for lvl, m in self.log if lvl in ("error", "fatal", "discard")]

    def free(self) -> None:
        if self._freed:
            return
        self._freed = True
        try:
            self.slave.terminate()
        except Exception:
            pass
        try:
            self.slave.freeInstance()
        finally:
            if self._own_dir:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()
