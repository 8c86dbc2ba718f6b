"""The one slave base of every FMU of the project: a table-driven pythonfmu ``Fmi2Slave``.

A slave script (``fmu_src/models/<Id>/<Id>.py``) declares

- ``hg = hgrbs_fmi.start(__file__)`` first: the one start-up call (this FMU's live resources, its committed
  value references, the physics package);
- ``VARIABLES = committed_order("<Id>", rows)`` (``hgrbs_fmi.value_references``): its ``Var`` rows, ordered
  so that every value reference committed in the model folder's ``value_references.csv`` keeps its number and
  new rows come after (the value reference of a row is its index in the table);
- a subclass of :class:`Slave` (or of :class:`TurbineComponentSlave` for a ``hgrbs.turbine`` component) with
  ``VARIABLES = VARIABLES`` and the component's hooks:

  ``setup()``            after the table is in place, before registration: index arrays, read flags
  ``initialize()``       exitInitializationMode: build the physics, write the outputs at the start time
  ``advance(t, dt)``     one doStep after the common preamble; writes the outputs at t + dt
  ``refresh(need)``      optional: bring lazily computed values up to date before a read (``needs``)
  ``changed(i)``         optional: variable i took a new value (mark what it makes stale)
  ``get_state()``/``set_state(data)``  the component's own state as JSON-able data

  Failures inside the hooks are raised: :class:`SlaveError` with the message the host should read, any
  other exception is reported with its type.  The base turns them into a logged error and a refused call.

What the base does, once for every FMU:

- registers the table in one loop; keeps every Real/Integer value in one float array ``_values`` indexed by
  value reference (Strings in ``_strings``); typed get/set overriding pythonfmu's, the real getter one
  gather (the last request kept, a contiguous run a slice);
- checks every value in ONE method, :meth:`Slave.check_value`; a bad value is refused (not taken) with a
  logged error naming the variable, the value with its unit and the allowed range;
- a sticky error (``_error``): the next doStep and exitInitializationMode refuse, until the host restores an
  FMU state, resets (pythonfmu makes a new instance) or frees the instance;
- nothing ever raises out of a slave method (pythonfmu would turn it into fmi2Fatal); '%' escaped in logs;
- the doStep preamble (error, initialized, step size) and exitInitializationMode wrapper;
- one FMU state format: a dict with the tag ``STATE_FORMAT``, serialized as JSON (floats round-trip);
- one bootstrap: :func:`hgrbs_fmi.physics.load_hgrbs` with the instance's resources folder.
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from . import attach, direct_read, escape_log, pythonfmu_fix, register_all
from .physics import first_compile_message, is_warm, load_hgrbs, mark_warm, mismatch
from .variables import Var

STATE_FORMAT = "hgrbs_fmi.state/1"
SETTABLE = ("parameter", "input")





class SlaveError(Exception):
    """A failure to report to the host with exactly this message (no exception type added)."""


def index_of(vrs):
    """A slice when ``vrs`` is a contiguous ascending run (views, no copy), else an index array."""
    vrs = [int(r) for r in vrs]
    if vrs and vrs == list(range(vrs[0], vrs[0] + len(vrs))):
        return slice(vrs[0], vrs[0] + len(vrs))
    return np.asarray(vrs, dtype=np.intp)


# ---- the base ---------------------------------------------------------------------------------------------
class Slave(Fmi2Slave):
    """Table-driven slave base (see the module docstring for what a subclass defines)."""

    VARIABLES: list[Var] = []
    author = "hgrbs project"
    version = "0.1.0"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        mod = sys.modules.get(cls.__module__)
        if mod is not None:
            pythonfmu_fix.pin(mod)                 # the cushion for pythonfmu's findClass

    def __init__(self, **kwargs):
        direct_read.forget()                      # nothing an earlier construction offered is taken for this one
        super().__init__(**kwargs)
        self._error: str | None = None
        self._initialized = False
        self._host_set: set[int] = set()         # value references the host has set (a derived default yields)
        self._t = 0.0
        self._stale_word = np.zeros(1, dtype=np.int64)   # _stale's storage (the loader reads it)
        self._stale = 0                            # bit flags of what a read must bring up to date first
        mod = sys.modules.get(type(self).__module__)
        if mod is not None:
            pythonfmu_fix.pin(mod)                 # the reference pythonfmu's findClass released
        attach(self.resources)                     # this FMU's live resources (see hgrbs_fmi.attach)
        hg = load_hgrbs(self.resources)            # before anything else imports hgrbs
        self._hg = hg
        table = list(self.table(hg))
        self._table = table
        self._index = {v.name: i for i, v in enumerate(table)}
        n = len(table)
        self._values = np.zeros(n)                 # Real and Integer values by value reference
        self._strings: dict[int, str] = {}
        for i, v in enumerate(table):
            if v.type == "String":
                self._strings[i] = v.start
            elif v.start is not None:
                self._values[i] = v.start
        self._types = [v.type for v in table]
        self._needs = np.zeros(n, dtype=np.int64)  # what reading each value reference needs (refresh bits)
        self._last_get = (None, None, 0)           # last getReal request, its index and its needs
        self.setup()
        refs = register_all(self, table, getter=self._make_getter, setter=self._make_setter)
        if any(refs[v.name] != i for i, v in enumerate(table)):
            raise RuntimeError("value references must follow the table")    # a programming error: at build
        warn = mismatch(hg, self.resources)        # an hgrbs the host imported before: used, but said
        if warn is not None:
            self._warn(warn)
        self._warm = is_warm(hg, self.model_id)
        if not self._warm:
            self._warn(first_compile_message(hg, self.model_id))
        self._is_real = np.array([t == "Real" for t in self._types], dtype=np.uint8)
        # the loader's direct read (hgrbs_fmi.direct_read): these four arrays are never rebound, only written
        direct_read.offer(self._values, self._is_real, self._needs, self._stale_word)

    @property
    def _stale(self) -> int:
        return int(self._stale_word[0])

    @_stale.setter
    def _stale(self, bits: int) -> None:
        self._stale_word[0] = bits

    # ---- hooks -----------------------------------------------------------------------------------------
    def table(self, hg) -> list[Var]:
        return type(self).VARIABLES

    def setup(self) -> None:
        pass

    def initialize(self) -> None:
        raise NotImplementedError

    def advance(self, t: float, dt: float) -> None:
        raise NotImplementedError

    def refresh(self, need: int) -> None:
        pass

    def changed(self, i: int) -> None:
        pass

    def get_state(self):
        return None

    def set_state(self, data) -> None:
        pass

    # ---- small helpers for subclasses --------------------------------------------------------------------
    def vr(self, name: str) -> int:
        return self._index[name]

    @property
    def model_id(self) -> str:
        """The FMU's model identifier (the slave class's name, as pythonfmu builds it)."""
        return type(self).__name__

    def value(self, name: str):
        i = self._index[name]
        if self._types[i] == "String":
            return self._strings[i]
        x = self._values[i]
        return int(x) if self._types[i] == "Integer" else float(x)

    # ---- logging: never raises, escapes '%' ----------------------------------------------------------------
    def _log(self, msg: str, status) -> None:
        try:
            self.log(escape_log(f"[{self.instance_name}] {msg}"), status)
        except Exception:
            pass

    def _fail(self, msg: str) -> bool:
        """Log an error and make it sticky (the first one is kept); returns False for do_step."""
        if self._error is None:
            self._error = msg
        self._log(msg, Fmi2Status.error)
        return False

    def _warn(self, msg: str) -> None:
        self._log(msg, Fmi2Status.warning)

    # ---- THE value check ---------------------------------------------------------------------------------
    def check_value(self, i: int, value):
        """Every value a host sets passes here.  Returns it typed, or raises ValueError with the message
        (variable, value with unit, allowed range).  The rule is data: the variable's row of the physics
        package's tables (``spec_of``), checked by ``hgrbs.params.check_spec``, the same code that checks a
        library run's parameters and an SSV file's values."""
        hg = self._hg
        v = self._table[i]
        spec = self.spec_of(v.name)
        if spec is not None:
            try:
                return hg.params.check_spec(spec, value, self.check_context(), label=v.name)
            except hg.ParameterError as exc:
                raise ValueError(str(exc)) from None
        if v.causality not in SETTABLE:
            raise ValueError(f"variable '{v.name}' cannot be set (causality {v.causality})")
        # a connector input without a row (the drivetrain components' inputs): finite, the table's min/max
        unit = f" {v.unit}" if v.unit and v.unit != "1" else ""
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{v.causality} '{v.name}' = {value!r} is not a number") from None
        if not math.isfinite(x):
            raise ValueError(f"{v.causality} '{v.name}' = {x!r}{unit} is not finite; allowed: finite")
        if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
            lo = "-inf" if v.min is None else f"{v.min:g}"
            hi = "inf" if v.max is None else f"{v.max:g}"
            raise ValueError(f"{v.causality} '{v.name}' = {x!r}{unit} is out of range; allowed: [{lo}, {hi}]")
        return x

    def spec_of(self, name: str):
        """The rule row (``hgrbs.params.ParamSpec``) of a settable variable, None for one without a row.
        Default: the gear stage's tables (parameters.csv with rules.csv: parameters, inputs, settings)."""
        return self._hg.params.ALL_SPEC.get(name)

    def check_context(self) -> dict:
        """The current values of the variables that ranges name (n_max for n_in)."""
        return {n: self._values[self._index[n]] for n in ("n_max",) if n in self._index}

    # ---- one value set ----------------------------------------------------------------------------------
    def _set(self, i: int, value) -> None:
        v = self._table[i]
        if v.causality not in SETTABLE:
            self._fail(f"variable '{v.name}' is a {v.causality} and cannot be set")
            return
        if v.causality == "parameter" and self._initialized:
            self._fail(f"parameter '{v.name}' has variability fixed: it can only be set before "
                       f"exitInitializationMode (value {value!r} refused)")
            return
        try:
            x = self.check_value(i, value)
        except Exception as exc:          # ValueError from the check; anything else is a bug, never fatal
            self._fail(str(exc) if isinstance(exc, ValueError) else f"set '{v.name}' failed: {exc!r}")
            return
        self._host_set.add(i)
        if v.type == "String":
            old = self._strings[i]
            self._strings[i] = x
        else:
            old = self._values[i]
            self._values[i] = x
        if old != x:
            try:
                self.changed(i)
            except Exception as exc:
                self._fail(f"set '{v.name}' failed: {type(exc).__name__}: {exc}")

    # ---- per-variable access (pythonfmu's default path; the start values at build time) -------------------
    def _make_getter(self, i, v):
        vals = self._values
        if v.type == "String":
            return lambda: self._strings[i]
        if v.type == "Integer":
            return lambda: int(vals[i])
        need = int(self._needs[i])
        if need:
            return lambda: (self._refresh(need), vals[i])[1]
        return lambda: vals[i]

    def _make_setter(self, i, v):
        return lambda value: self._set(i, value)

    def _refresh(self, need: int) -> None:
        if need & self._stale:
            self.refresh(need & self._stale)

    # ---- FMI getters/setters: one array, never raise ------------------------------------------------------
    def get_real(self, vrs):
        # pythonfmu's default calls one Python getter per variable (~0.15 us each); this is one gather.
        # Hosts ask for the same references every step, so the last request is kept (a contiguous run is a
        # slice).  The C wrapper reads the result with PyList_GetItem: a list.
        try:
            last = self._last_get
            if vrs == last[0]:
                ix, need = last[1], last[2]
            else:
                n = len(self._types)
                bad = [r for r in vrs if not (0 <= r < n) or self._types[r] != "Real"]
                if bad:
                    self._fail(f"getReal: value reference {bad[0]} is not a Real variable of this FMU")
                    return [math.nan] * len(vrs)
                ix = index_of(vrs)
                need = int(np.bitwise_or.reduce(self._needs[ix])) if len(vrs) else 0
                self._last_get = (list(vrs), ix, need)
            if need & self._stale:
                self.refresh(need & self._stale)
            return self._values[ix].tolist()
        except Exception as exc:            # never escape (fatal)
            self._fail(f"getReal failed: {exc!r}")
            return [math.nan] * len(vrs)

    def get_integer(self, vrs):
        out = []
        for r in vrs:
            if 0 <= r < len(self._types) and self._types[r] == "Integer":
                out.append(int(self._values[r]))
            else:
                self._fail(f"getInteger: value reference {r} is not an Integer variable of this FMU")
                out.append(0)
        return out

    def get_string(self, vrs):
        out = []
        for r in vrs:
            if r in self._strings:
                out.append(self._strings[r])
            else:
                self._fail(f"getString: value reference {r} is not a String variable of this FMU")
                out.append("")
        return out

    def get_boolean(self, vrs):
        for r in vrs:
            self._fail(f"getBoolean: value reference {r} is not a Boolean variable of this FMU")
        return [False] * len(vrs)

    def _set_typed(self, kind, vrs, values):
        for r, x in zip(vrs, values):
            if 0 <= r < len(self._types) and self._types[r] == kind:
                self._set(r, x)
            else:
                self._fail(f"set{kind}: value reference {r} is not a {kind} variable of this FMU")

    # Real inputs whose only rule is the plain one (finite, within the row's min/max: check_value's last
    # branch, no spec row) are set without the per-value call chain: a co-simulation master sets every
    # connected input every step (13 values a step in the turbine), where that chain cost ~2 us a value.
    # A value outside the bounds (or NaN) takes the full path, which refuses it with its message.
    PLAIN_REAL_CHECK = False      # a subclass whose check_value override leaves Real inputs alone says so

    def _plain_real_inputs(self) -> dict:
        if type(self).check_value is not Slave.check_value and not self.PLAIN_REAL_CHECK:
            return {}
        out = {}
        for i, v in enumerate(self._table):
            if v.causality == "input" and v.type == "Real" and self.spec_of(v.name) is None:
                out[i] = (-sys.float_info.max if v.min is None else float(v.min),
                          sys.float_info.max if v.max is None else float(v.max))
        return out

    def set_real(self, vrs, values):
        try:
            plain = self.__dict__.get("_plain")
            if plain is None:
                plain = self._plain = self._plain_real_inputs()
            vals = self._values
            for r, x in zip(vrs, values):
                b = plain.get(r)
                if b is not None and b[0] <= x <= b[1]:
                    self._host_set.add(r)
                    if vals[r] != x:
                        vals[r] = x
                        self.changed(r)
                else:
                    self._set_typed("Real", [r], [x])
        except Exception as exc:            # never escape (fatal)
            self._fail(f"setReal failed: {type(exc).__name__}: {exc}")

    def set_integer(self, vrs, values):
        self._set_typed("Integer", vrs, values)

    def set_string(self, vrs, values):
        self._set_typed("String", vrs, values)

    def set_boolean(self, vrs, values):
        self._set_typed("Boolean", vrs, values)

    # ---- life cycle ---------------------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t = float(start_time)

    def enter_initialization_mode(self):
        pass

    def exit_initialization_mode(self):
        """``initialize()`` after the error check; pythonfmu ignores the return value, so a failure is logged
        and the next doStep refuses."""
        if self._error is not None:
            self._fail(f"exitInitializationMode: the instance has an error: {self._error}")
            return
        try:
            self.initialize()
            self._initialized = True
        except SlaveError as exc:
            self._fail(f"exitInitializationMode: {exc}")
        except Exception as exc:           # never escape (fatal)
            self._fail(f"exitInitializationMode failed: {type(exc).__name__}: {exc}")

    def do_step(self, current_time, step_size):
        if self._error is not None:
            return self._fail(f"doStep refused at t = {current_time:.9g} s: {self._error}")
        if not self._initialized:
            return self._fail("doStep called before exitInitializationMode succeeded")
        if not (math.isfinite(step_size) and step_size >= 0.0):
            return self._fail(f"doStep: communication step size {step_size!r} s is not allowed; "
                              "allowed: finite, >= 0")
        try:
            self.advance(current_time, step_size)
        except SlaveError as exc:
            return self._fail(str(exc))
        except Exception as exc:           # never escape (fatal)
            return self._fail(f"doStep at t = {current_time:.9g} s: {type(exc).__name__}: {exc}")
        self._t = current_time + step_size
        if not self._warm:
            mark_warm(self._hg, self.model_id)
            self._warm = True
        return True

    def terminate(self):
        pass

    # ---- FMU state: one format for every FMU ---------------------------------------------------------------
    def _get_fmu_state(self):
        try:
            return {
                "format": STATE_FORMAT,
                "model": type(self).__name__,
                "n": len(self._types),
                "values": self._values.tolist(),       # inputs, parameters, outputs, calculated
                "strings": {str(k): v for k, v in self._strings.items()},
                "t": self._t,
                "initialized": self._initialized,
                "error": self._error,
                "host_set": sorted(self._host_set),
                "component": self.get_state(),
            }
        except Exception as exc:
            self._fail(f"getFMUstate failed: {type(exc).__name__}: {exc}")
            return {"format": "invalid"}

    def _set_fmu_state(self, state):
        try:
            if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
                self._fail("setFMUstate: not a state of this FMU")
                return
            values = np.asarray(state["values"], dtype=float)
            if values.shape != self._values.shape:
                self._fail("setFMUstate: the state belongs to another variable table")
                return
            self._values[:] = values                   # in place: views on the array stay valid
            self._strings = {int(k): v for k, v in state["strings"].items()}
            self._t = float(state["t"])
            self._initialized = bool(state["initialized"])
            self._error = state["error"]               # the restored state's error (None clears it)
            self._host_set = set(int(i) for i in state.get("host_set", ()))
            self.set_state(state["component"])
        except Exception as exc:
            self._fail(f"setFMUstate failed: {type(exc).__name__}: {exc}")

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        # JSON keeps floats exact (repr round-trips), NaN included
        return json.dumps(state, allow_nan=True, separators=(",", ":")).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return json.loads(bytes(data).decode("utf-8"))


# ---- drivetrain components -------------------------------------------------------------------------------
def spec_var(spec, causality: str | None = None, description: str | None = None) -> Var:
    """The FMU variable of one rule row (``hgrbs.params.ParamSpec``): type, start, unit and the rule's
    numeric bounds as min/max (a bound that names another variable, n_in's n_max, is checked by the slave
    and left out of the model description; a set of allowed values gives its smallest and largest)."""
    r = spec.rule
    causality = causality or ("input" if spec.causality == "input" else "parameter")
    if description is None and r.refs:
        description = f"{spec.description} (valid: {r.text})"
    variability = "continuous" if causality == "input" else "fixed"
    if spec.kind == "String":
        return Var(spec.name, causality, variability, "String", spec.default, None, None, None,
                   description or spec.description)
    if r.allowed is not None:
        lo, hi = min(r.allowed), max(r.allowed)
    else:
        # FMI's min/max are inclusive: an open end is declared as the nearest double inside it (0 open ->
        # 5e-324), so that min is the smallest value the FMU accepts (a host that sets min is not refused)
        # (an Integer's open end: the next integer inside)
        up = (lambda x: math.floor(x) + 1) if spec.kind == "Integer" else (lambda x: math.nextafter(x, math.inf))
        down = (lambda x: math.ceil(x) - 1) if spec.kind == "Integer" else (lambda x: math.nextafter(x, -math.inf))
        lo = None if r.lo_ref or r.lo == -math.inf else (up(r.lo) if r.lo_open else r.lo)
        hi = None if r.hi_ref or r.hi == math.inf else (down(r.hi) if r.hi_open else r.hi)
    if spec.kind == "Integer":
        return Var(spec.name, causality, variability, "Integer", int(spec.default), None,
                   None if lo is None else int(lo), None if hi is None else int(hi), description or spec.description)
    return Var(spec.name, causality, variability, "Real", float(spec.default), spec.unit, lo, hi,
               description or spec.description)
