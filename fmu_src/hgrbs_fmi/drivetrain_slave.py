"""Common FMI wrapper of the drivetrain component slaves (DrivetrainWind.py, DrivetrainRotor.py,
DrivetrainGenerator.py): a table-driven pythonfmu slave over one ``hgrbs.drivetrain`` class.

Each slave script declares its module-level ``VARIABLES`` with :func:`variables` (inputs, outputs, then the
parameters of the component's ``DTParam`` table) and subclasses :class:`DrivetrainSlave`.  The physics is
built at exitInitializationMode from the parameters set before it.  In initialization mode the outputs
follow the inputs already (a preview object is rebuilt on every input change), so a master that iterates
initial values (libcosim does N passes, the hgrbs SSP runner too) starts the loop consistent.

Nothing raises out of a slave method (pythonfmu would report fmi2Fatal): a bad value is logged at error
level with the variable, its value and the allowed range, refused, and the next doStep returns False.
This module is packaged into each drivetrain FMU next to the slave script; its name is unique to it.
"""
from __future__ import annotations

import copy
import math
import pickle

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from hgrbs_fmi import Var, escape_log, register_all
from hgrbs_fmi.physics import load_hgrbs, mismatch


def variables(inputs, outputs, params) -> list[Var]:
    """``inputs``: (name, unit, start, description); ``outputs``: (name, unit, description);
    ``params``: hgrbs.drivetrain.DTParam rows."""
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


class DrivetrainSlave(Fmi2Slave):
    """Subclasses set ``VARIABLES`` (class attribute, the module's table), ``COMPONENT`` (name used in
    messages) and implement ``make(params)``, ``start(obj, inputs)``, ``step(obj, t, dt, inputs)`` and
    ``outputs(obj, inputs) -> dict``."""

    VARIABLES: list[Var] = []
    COMPONENT = "component"
    author = "hgrbs project"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hg = load_hgrbs(self.resources)      # loaded by the script's import already: a sys.modules hit
        table = self.VARIABLES
        self._table = table
        self._vals = [v.start if v.start is not None else 0.0 for v in table]
        self._inputs = [i for i, v in enumerate(table) if v.causality == "input"]
        self._outputs = [i for i, v in enumerate(table) if v.causality == "output"]
        self._params = [i for i, v in enumerate(table) if v.causality == "parameter"]
        self._obj = None
        self._t = 0.0
        self._initialized = False
        self._error: str | None = None
        self._dirty = False        # an input changed since the outputs were computed
        register_all(self, table, getter=lambda i, v: (lambda: self._vals[i]),
                     setter=lambda i, v: (lambda x: self._set(i, x)))
        warn = mismatch(hg, self.resources)    # an hgrbs the host imported before: used, but said
        if warn is not None:
            try:
                self.log(escape_log(f"[{self.instance_name}] {warn}"), Fmi2Status.warning)
            except Exception:
                pass
        self._preview()

    # ---- errors never escape -----------------------------------------------------------------------
    def _fail(self, msg: str) -> bool:
        if self._error is None:
            self._error = msg
        try:
            self.log(escape_log(f"[{self.instance_name}] {msg}"), Fmi2Status.error)
        except Exception:
            pass
        return False

    def _param_dict(self):
        return {self._table[i].name: self._vals[i] for i in self._params}

    def _input_dict(self):
        return {self._table[i].name: float(self._vals[i]) for i in self._inputs}

    def _write(self, out: dict):
        for i in self._outputs:
            self._vals[i] = float(out[self._table[i].name])

    def _preview(self):
        """Outputs in initialization mode: from a throw-away object of the current values."""
        try:
            obj = self.make(self._param_dict())
            inp = self._input_dict()
            self.start(obj, inp)
            self._write(self.outputs(obj, inp))
        except Exception:
            pass            # an invalid parameter is reported when the host leaves initialization

    def _set(self, i: int, x):
        v = self._table[i]
        if v.causality == "parameter" and self._initialized:
            self._fail(f"parameter '{v.name}' has variability fixed: it can only be set before "
                       f"exitInitializationMode (value {x!r} refused)")
            return
        try:
            x = int(x) if v.type == "Integer" else float(x)
        except (TypeError, ValueError):
            self._fail(f"{v.causality} '{v.name}' = {x!r} is not a number")
            return
        if v.type == "Real" and not math.isfinite(x):
            self._fail(f"{v.causality} '{v.name}' = {x!r} {v.unit} is not finite; allowed: finite")
            return
        if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
            self._fail(f"{v.causality} '{v.name}' = {x!r} {v.unit or ''} is out of range; allowed: "
                       f"[{v.min if v.min is not None else '-inf'}, {v.max if v.max is not None else 'inf'}]")
            return
        self._vals[i] = x
        if self._initialized:
            self._dirty = True
        else:
            self._preview()      # before initialisation the outputs follow every value set

    # ---- the real getter in one pass (pythonfmu's default calls one closure per variable) -------------
    def get_real(self, vrs):
        try:
            if self._dirty:      # direct feedthrough (e.g. P_gen = T_gen * omega_gen): outputs follow inputs
                self._dirty = False
                self._write(self.outputs(self._obj, self._input_dict()))
            vals = self._vals
            return [float(vals[r]) for r in vrs]
        except Exception as exc:
            self._fail(f"getReal failed: {exc!r}")
            return [math.nan] * len(vrs)

    def set_real(self, vrs, values):
        for r, x in zip(vrs, values):
            if 0 <= r < len(self._table) and self._table[r].type == "Real" \
                    and self._table[r].causality in ("input", "parameter"):
                self._set(r, x)
            else:
                self._fail(f"setReal: value reference {r} is not a settable Real of {self.COMPONENT}")

    def set_integer(self, vrs, values):
        for r, x in zip(vrs, values):
            if 0 <= r < len(self._table) and self._table[r].type == "Integer":
                self._set(r, x)
            else:
                self._fail(f"setInteger: value reference {r} is not an Integer of {self.COMPONENT}")

    # ---- life cycle -----------------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t = float(start_time)

    def exit_initialization_mode(self):
        try:
            self._obj = self.make(self._param_dict())
            inp = self._input_dict()
            self.start(self._obj, inp)
            self._write(self.outputs(self._obj, inp))
            self._initialized = True
        except Exception as exc:
            self._fail(f"exitInitializationMode: {exc}")

    def do_step(self, current_time, step_size):
        if self._error is not None:
            return self._fail(f"doStep refused at t = {current_time:.9g} s: {self._error}")
        if not self._initialized:
            return self._fail("doStep called before exitInitializationMode succeeded")
        if not (math.isfinite(step_size) and step_size >= 0.0):
            return self._fail(f"doStep: communication step size {step_size!r} s is not allowed; allowed: >= 0")
        try:
            inp = self._input_dict()
            self.step(self._obj, float(current_time), float(step_size), inp)
            self._write(self.outputs(self._obj, inp))
            self._dirty = False
        except Exception as exc:
            return self._fail(f"doStep at t = {current_time:.9g} s: {type(exc).__name__}: {exc}")
        self._t = current_time + step_size
        return True

    # ---- FMU state: the whole physics object, not only the registered variables ----------------------
    def _get_fmu_state(self):
        return {"vals": list(self._vals), "obj": copy.deepcopy(self._obj), "t": self._t,
                "initialized": self._initialized, "error": self._error}

    def _set_fmu_state(self, state):
        try:
            self._vals = list(state["vals"])
            self._obj = copy.deepcopy(state["obj"])
            self._t, self._initialized, self._error = state["t"], state["initialized"], state["error"]
        except Exception as exc:
            self._fail(f"setFMUstate failed: {exc!r}")

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return pickle.dumps(state)       # the physics objects hold numpy arrays and a numpy Generator

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return pickle.loads(bytes(data))

    # ---- the component --------------------------------------------------------------------------------
    def make(self, params):
        raise NotImplementedError

    def start(self, obj, inputs):
        pass

    def step(self, obj, t, dt, inputs):
        raise NotImplementedError

    def outputs(self, obj, inputs) -> dict:
        raise NotImplementedError
