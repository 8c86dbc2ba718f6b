"""The one slave base of every FMU of the project: a table-driven pythonfmu ``Fmi2Slave``.

A slave script (``fmu_src/models/<Id>/<Id>.py``) declares

- ``VARIABLES = committed_order("<Id>", rows)``: its ``Var`` rows, ordered so that every value reference
  committed in ``hgrbs_fmi/value_references/<Id>.csv`` keeps its number and new rows come after (the
  value reference of a row is its index in the table: pythonfmu numbers variables in registration order);
- a subclass of :class:`Slave` (or of :class:`DrivetrainSlave` for a ``hgrbs.drivetrain`` component) with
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

import csv
import json
import math
from pathlib import Path

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from . import escape_log, register_all
from .physics import load_hgrbs, mismatch
from .variables import Var

STATE_FORMAT = "hgrbs_fmi.state/1"
VR_DIR = Path(__file__).resolve().parent / "value_references"
SETTABLE = ("parameter", "input")

# TEMPORARY: the rules of the gear stage's inputs and solver settings, until hgrbs.params.check_value(name,
# value, context) covers them (another engineer is moving them into hgrbs.params' table).  Used only by
# Slave.check_value; the lead points that one place at the new API.
SOLVER_METHODS = ("RK4", "DP5")


class SlaveError(Exception):
    """A failure to report to the host with exactly this message (no exception type added)."""


# ---- value references: committed order first, then new rows ------------------------------------------------
def committed_path(model_id: str) -> Path:
    return VR_DIR / f"{model_id}.csv"


def read_committed(model_id: str) -> list[dict]:
    """Rows (name, valueReference, causality) of the committed list; [] when there is none yet."""
    p = committed_path(model_id)
    if not p.is_file():
        return []
    with p.open(newline="", encoding="utf-8") as f:
        rows = [{"name": r["name"], "valueReference": int(r["valueReference"]), "causality": r["causality"]}
                for r in csv.DictReader(f)]
    if [r["valueReference"] for r in rows] != list(range(len(rows))):
        raise ValueError(f"{p.name}: value references must be 0, 1, 2, ... in file order")
    return rows


def committed_order(model_id: str, rows) -> list[Var]:
    """``rows`` reordered: the committed names at their committed value references, then every other row in
    table order.  A committed name missing from ``rows`` is an error (value references are append-only: a
    variable is never removed, its number never reused)."""
    rows = list(rows)
    by_name = {v.name: v for v in rows}
    committed = read_committed(model_id)
    missing = [r["name"] for r in committed if r["name"] not in by_name]
    if missing:
        raise ValueError(f"{model_id}: committed variables {missing} are not in the table; value references "
                         f"are append-only ({committed_path(model_id).name})")
    names = {r["name"] for r in committed}
    return [by_name[r["name"]] for r in committed] + [v for v in rows if v.name not in names]


def write_committed(model_id: str, table, path: Path | None = None) -> Path:
    """Append the rows of ``table`` not yet committed (the committed ones must lead the table, unchanged)."""
    committed = read_committed(model_id)
    for r, v in zip(committed, table):
        if r["name"] != v.name:
            raise ValueError(f"{model_id}: {v.name!r} sits at committed value reference {r['valueReference']} "
                             f"of {r['name']!r}")
    p = Path(path) if path is not None else committed_path(model_id)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["name", "valueReference", "causality"])
        for i, v in enumerate(table):
            w.writerow([v.name, i, v.causality])
    return p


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

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._error: str | None = None
        self._initialized = False
        self._t = 0.0
        self._stale = 0                            # bit flags of what a read must bring up to date first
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
        (variable, value with unit, allowed range)."""
        hg = self._hg
        v = self._table[i]
        name = v.name
        unit = f" {v.unit}" if v.unit and v.unit != "1" else ""
        if v.type == "String":
            if not isinstance(value, str):
                raise ValueError(f"{v.causality} '{name}' = {value!r} is not a string")
            # TEMPORARY (settings rule, see SOLVER_METHODS): until hgrbs.params.check_value covers settings
            if name == "solver.method" and value not in SOLVER_METHODS:
                raise ValueError(f"parameter 'solver.method' = {value!r} is not allowed; "
                                 f"allowed: one of {', '.join(SOLVER_METHODS)}")
            return value
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{v.causality} '{name}' = {value!r} is not a number") from None
        if v.type == "Integer":
            if not (math.isfinite(x) and x == int(x)):
                raise ValueError(f"{v.causality} '{name}' = {value!r} is not an integer")
            x = int(x)
        # ---- TEMPORARY: the gear stage's inputs and solver settings.  When hgrbs.params.check_value(name,
        # value, context) covers them (inputs with n_in <= n_max via context, n_max, solver.*), this block
        # becomes:  return hg.params.check_value(name, x, self.check_context())  for those names. ----
        interim = (v.causality == "input" and name in hg.params.SPEC) or name == "n_max" \
            or name.startswith("solver.")
        if interim and name == "T_in":
            if not math.isfinite(x):
                raise ValueError(f"input 'T_in' = {x!r} N.m is not finite; allowed: finite, in (-inf, inf)")
            return x
        if interim and name == "n_in":
            n_max = self._values[self._index["n_max"]]
            if not (math.isfinite(x) and 0.0 <= x <= n_max):
                raise ValueError(f"input 'n_in' = {x!r} rpm is out of range; allowed: finite, in "
                                 f"[0, {n_max:g}] (n_max = {n_max:g} rpm)")
            return x
        if interim and name in ("rho_1", "rho_2"):
            if not (math.isfinite(x) and 0.0 <= x <= 1e-3):
                raise ValueError(f"input '{name}' = {x!r} m is out of range; allowed: finite, in [0, 0.001] m "
                                 "(0 .. 1 mm)")
            return x
        if interim and name == "n_max":
            if not (math.isfinite(x) and x > 0.0):
                raise ValueError(f"parameter 'n_max' = {x!r} rpm is out of range; allowed: finite, in (0, inf)")
            return x
        if interim and name.startswith("solver."):
            rule = hg.model.SolverSettings.RULES[name.split(".", 1)[1]]
            if not rule.ok(x):
                raise ValueError(f"parameter '{name}' = {x!r} is out of range; allowed: {rule.describe()}")
            return x
        # ---- end of TEMPORARY ----
        rule = self.component_rule(name)
        if rule is not None:              # a drivetrain component's parameter: its DTParam rule
            if not rule.ok(x):
                raise ValueError(f"parameter '{name}' = {x!r}{unit} is out of range; allowed: {rule.describe()}")
            return x
        if v.causality == "parameter" and name in hg.params.SPEC:    # physical parameters: hgrbs.params
            try:
                return hg.params.check_value(name, x)
            except hg.ParameterError as exc:
                raise ValueError(f"{exc} [{v.unit}]" if unit else str(exc)) from None
        if v.causality in SETTABLE:       # anything else (the drivetrain's inputs): finite, the table's range
            if not math.isfinite(x):
                raise ValueError(f"{v.causality} '{name}' = {x!r}{unit} is not finite; allowed: finite")
            if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
                lo = "-inf" if v.min is None else f"{v.min:g}"
                hi = "inf" if v.max is None else f"{v.max:g}"
                raise ValueError(f"{v.causality} '{name}' = {x!r}{unit} is out of range; allowed: [{lo}, {hi}]")
            return x
        raise ValueError(f"variable '{name}' cannot be set (causality {v.causality})")

    def component_rule(self, name: str):
        """The ``hgrbs.params.Rule`` of a component parameter (DrivetrainSlave), None otherwise."""
        return None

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

    def set_real(self, vrs, values):
        self._set_typed("Real", vrs, values)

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
def variables(inputs, outputs, params) -> list[Var]:
    """Rows of a drivetrain component: ``inputs`` (name, unit, start, description), ``outputs`` (name, unit,
    description), ``params`` hgrbs.drivetrain.DTParam rows."""
    rows = [Var(n, "input", "continuous", "Real", float(s), u, description=d) for n, u, s, d in inputs]
    rows += [Var(n, "output", "continuous", "Real", None, u, description=d) for n, u, d in outputs]
    for p in params:
        lo = None if p.rule.lo == -math.inf else p.rule.lo
        hi = None if p.rule.hi == math.inf else p.rule.hi
        if p.kind == "Integer":
            rows.append(Var(p.name, "parameter", "fixed", "Integer", int(p.default), None,
                            None if lo is None else int(lo), None if hi is None else int(hi), p.description))
        else:
            rows.append(Var(p.name, "parameter", "fixed", "Real", float(p.default), p.unit, lo, hi,
                            p.description))
    return rows


_OUT = 1


class DrivetrainSlave(Slave):
    """A slave over one ``hgrbs.drivetrain`` class.  Subclasses set ``VARIABLES``, ``PARAMS`` (the
    component's DTParam table), ``COMPONENT`` (its name in messages) and implement ``make(params)``,
    ``start(obj, inputs)``, ``step(obj, t, dt, inputs)``, ``outputs(obj, inputs) -> dict`` and the state
    adapters ``physics_state(obj) -> JSON-able`` / ``restore_physics(obj, data)``.

    The physics object is built at exitInitializationMode from the parameters set before.  In initialization
    mode the outputs follow the values set (a throw-away object, built when an output is read after a
    change), so a master that iterates initial values starts its loop consistent.  After it, an input set
    between steps reaches the direct-feedthrough outputs on the next read."""

    PARAMS: tuple = ()
    COMPONENT = "component"

    def setup(self):
        t = self._table
        self._rules = {p.name: p.rule for p in self.PARAMS}
        self._in = [i for i, v in enumerate(t) if v.causality == "input"]
        self._outs = [i for i, v in enumerate(t) if v.causality == "output"]
        self._params = [i for i, v in enumerate(t) if v.causality == "parameter"]
        self._needs[self._outs] = _OUT
        self._obj = None
        self._stale = _OUT

    def component_rule(self, name):
        return self._rules.get(name)

    def _param_dict(self):
        return {self._table[i].name: self.value(self._table[i].name) for i in self._params}

    def _input_dict(self):
        return {self._table[i].name: float(self._values[i]) for i in self._in}

    def _write(self, out: dict):
        for i in self._outs:
            self._values[i] = float(out[self._table[i].name])

    def _new_object(self):
        hg = self._hg
        try:
            params = hg.drivetrain.check_params(self.PARAMS, self._param_dict(), self.COMPONENT)
            return self.make(params)
        except hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None

    def changed(self, i):
        self._stale |= _OUT           # outputs follow inputs (feedthrough) and, before init, parameters

    def refresh(self, need):
        self._stale &= ~_OUT
        inp = self._input_dict()
        if self._initialized:
            self._write(self.outputs(self._obj, inp))
            return
        try:                          # initialization mode: a throw-away object of the current values
            obj = self._new_object()
            self.start(obj, inp)
            self._write(self.outputs(obj, inp))
        except Exception:
            pass                      # an invalid value is reported when the host leaves initialization

    def initialize(self):
        self._obj = self._new_object()
        inp = self._input_dict()
        self.start(self._obj, inp)
        self._write(self.outputs(self._obj, inp))
        self._stale &= ~_OUT

    def advance(self, t, dt):
        inp = self._input_dict()
        self.step(self._obj, float(t), float(dt), inp)
        self._write(self.outputs(self._obj, inp))
        self._stale &= ~_OUT

    def get_state(self):
        return None if self._obj is None else self.physics_state(self._obj)

    def set_state(self, data):
        self._stale = 0
        if data is None:
            self._obj = None
            self._stale = _OUT
            return
        self._obj = self._new_object()            # from the restored parameters, then its state
        self.restore_physics(self._obj, data)

    # ---- the component ----------------------------------------------------------------------------------
    def make(self, params):
        raise NotImplementedError

    def start(self, obj, inputs):
        pass

    def step(self, obj, t, dt, inputs):
        raise NotImplementedError

    def outputs(self, obj, inputs) -> dict:
        raise NotImplementedError

    def physics_state(self, obj):
        raise NotImplementedError

    def restore_physics(self, obj, data) -> None:
        raise NotImplementedError
