"""pythonfmu slave of the 22-DOF helical gear stage: a thin FMI 2.0 Co-Simulation wrapper over
``hgrbs.GearStage`` (the physics package, which never imports this layer).

- One table of variables (``VARIABLES``, hgrbs_fmi.Var rows) is both registered, in one loop, by
  ``__init__`` and read by ``hgrbs_tools.build`` to write units/ranges/descriptions into modelDescription.xml.
  It is built from ``hgrbs.SPECS`` (parameters.csv), so it is computed on first access (PEP 562 module
  ``__getattr__``): the slave must first decide where the physics package comes from
  (``hgrbs_fmi.physics.load_hgrbs``: a stable per-user copy, so numba's cache survives extraction folders).
- All variable values live in one float array indexed by value reference (strings apart), so the real
  getter is one numpy gather instead of pythonfmu's per-variable getter calls.
- Nothing ever raises out of a slave method (pythonfmu would turn it into fmi2Fatal): bad values are
  logged at error level with the variable, value and allowed range, the value is refused, and the
  next ``do_step`` returns False (the host sees a non-OK status).  The error is sticky until the host
  restores an FMU state, resets, or frees the instance.
"""
from __future__ import annotations

import json
import math

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from hgrbs_fmi import Var, escape_log, register_all
from hgrbs_fmi.physics import load_hgrbs, mismatch

STATE_FORMAT = "hgrbs.HelicalGearStage.state/1"
N_MAX_DEFAULT = 3000.0
SOLVER_METHODS = ("RK4", "DP5")
_OUT, _FBP, _CALC = 1, 2, 4          # what a read needs up to date: kernel outputs, ball-pass, calculated


# ---- the variable table ---------------------------------------------------------------------------
_TABLE: list[Var] | None = None


def _build_table(hg) -> list[Var]:
    from hgrbs.dofs import INPUT_NAMES, OUTPUT_NAMES, OUTPUT_UNITS
    from hgrbs.model import DEFAULT_H, SolverSettings

    spec = hg.params.SPEC
    rows: list[Var] = []
    for name in INPUT_NAMES:                      # inputs first: value references 0..3 (one slice)
        s = spec[name]
        lo, hi = s.rule.lo, s.rule.hi
        if name == "n_in":
            hi = None                             # the bound is the parameter n_max
        rows.append(Var(name, "input", "continuous", "Real", float(s.default), s.unit,
                        None if lo == -math.inf else lo, None if hi in (None, math.inf) else hi,
                        s.description + (" (valid: 0 .. n_max)" if name == "n_in" else "")))
    for name in OUTPUT_NAMES:                     # then the kernel's outputs, in its order (one slice)
        rows.append(Var(name, "output", "continuous", "Real", None, OUTPUT_UNITS[name],
                        description=_output_description(name)))
    for j in range(1, 5):
        rows.append(Var(f"bearing{j}.f_ballpass", "output", "continuous", "Real", None, "Hz",
                        description=f"Ball-pass frequency of bearing {j} at the current n_in (outer race, "
                                    "N_b * shaft frequency * cage ratio)"))
    for s in hg.SPECS:
        if s.causality != "parameter":
            continue
        r = s.rule
        lo = None if r.allowed is not None or r.lo == -math.inf else r.lo
        hi = None if r.allowed is not None or r.hi == math.inf else r.hi
        if r.allowed is not None:
            lo, hi = min(r.allowed), max(r.allowed)
        rows.append(Var(s.name, "parameter", "fixed", s.kind, s.default, s.unit if s.kind == "Real" else None,
                        lo, hi, s.description))
    R = SolverSettings.RULES
    rows += [
        Var("n_max", "parameter", "fixed", "Real", N_MAX_DEFAULT, "rpm", 0.0, None,
            "Largest accepted input speed n_in; a larger n_in is refused with an error"),
        Var("solver.method", "parameter", "fixed", "String", "RK4", None, None, None,
            "Integration method: RK4 (fixed step solver.h, the last step shortened to land on the "
            "communication point) or DP5 (Dormand-Prince 5(4), error control with rtol/atol)"),
        Var("solver.h", "parameter", "fixed", "Real", DEFAULT_H, "s", R["h"].lo, R["h"].hi,
            "RK4 internal step; DP5 first step guess"),
        Var("solver.rtol", "parameter", "fixed", "Real", 1e-6, "1", R["rtol"].lo, R["rtol"].hi,
            "DP5 relative tolerance"),
        Var("solver.atol", "parameter", "fixed", "Real", 1e-9, "1", R["atol"].lo, R["atol"].hi,
            "DP5 absolute tolerance (in the units of each state)"),
        Var("solver.hmax", "parameter", "fixed", "Real", 1e-3, "s", R["hmax"].lo, R["hmax"].hi,
            "DP5 largest internal step"),
        Var("gear1.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driving gear, m_n z_1 cos(alpha_t) / (2 cos(beta))"),
        Var("gear2.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driven gear, m_n z_2 cos(alpha_t) / (2 cos(beta))"),
    ]
    return rows


def _output_description(name: str) -> str:
    if name.startswith("bearing") and ".F_" in name:
        return f"Load bearing {name[7]} carries to the housing (Eq. 20), {name[-1]} component"
    return {
        "mesh.F": "Dynamic mesh force along the line of action (Eq. 4)",
        "mesh.delta": "Relative displacement along the line of action (mesh deflection, Eq. 3)",
        "T_out": "Torque the driven shaft carries to the output terminal",
        "n_out": "Speed of the output terminal (nominal driven speed plus torsional vibration)",
    }.get(name, f"Displacement {name} (Eq. 21 DOF, from the nominal motion)")


def __getattr__(name):
    """Module attribute ``VARIABLES`` (PEP 562): built on first access from the physics package."""
    global _TABLE
    if name == "VARIABLES":
        if _TABLE is None:
            _TABLE = _build_table(load_hgrbs(None))
        return _TABLE
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---- the slave -------------------------------------------------------------------------------------
class HelicalGearStage(Fmi2Slave):
    author = "hgrbs project"
    description = ("22-DOF helical gear-rotor-bearing model of one wind-turbine gearbox stage (coupled "
                   "lateral-torsional-axial, Hertz angular contact ball bearings)")
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        global _TABLE
        hg = load_hgrbs(self.resources)     # before anything imports hgrbs (the drivetrain slaves too)
        if _TABLE is None:
            _TABLE = _build_table(hg)
        self._hg = hg
        from hgrbs import kernel
        from hgrbs.dofs import INPUT_NAMES, N_DOF, N_OUTPUT
        self._kernel = kernel
        table = _TABLE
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
        self._n_in = len(INPUT_NAMES)
        self._o0 = self._index[hg.OUTPUT_NAMES[0]]
        assert self._o0 == self._n_in and self._index[hg.OUTPUT_NAMES[-1]] == self._o0 + N_OUTPUT - 1
        self._u = self._values[:self._n_in]        # a view: inputs set by the host are the step's inputs
        self._out = self._values[self._o0:self._o0 + N_OUTPUT]
        self._fbp0 = self._o0 + N_OUTPUT           # 4 ball-pass frequencies
        self._f = np.empty(N_DOF)
        self._fb = np.empty(12)
        # what a getReal reference needs brought up to date first (bit flags, see _refresh)
        self._needs = np.zeros(n, dtype=np.int64)
        self._needs[self._o0:self._o0 + N_OUTPUT] = _OUT
        self._needs[self._fbp0:self._fbp0 + 4] = _FBP
        for i, v in enumerate(table):
            if v.causality == "calculatedParameter":
                self._needs[i] = _CALC
        self._last_get = (None, None, 0)          # last getReal request, its index and its needs
        self._fbp_n = math.nan                    # the n_in the ball-pass outputs were computed for
        # initialization mode: outputs and calculated parameters follow the parameters and inputs set so
        # far, computed lazily when read (_refresh): the static solve (~0.15 s) only when an output is
        # read and something changed since the last solve, never on a set
        self._stale_calc = True
        self._stale_static = True
        self._static_ok = False                   # self._y is the static state of the current values
        self._param_names = [v.name for v in table if v.causality == "parameter"
                             and v.name in hg.params.SPEC]
        self.model = None
        self._y = None
        self._t = 0.0
        self._initialized = False
        self._error: str | None = None
        refs = register_all(self, table, getter=self._make_getter, setter=self._make_setter)
        assert all(refs[v.name] == i for i, v in enumerate(table)), "value references must follow the table"
        self._update_calculated()
        self._stale_calc = False
        warn = mismatch(hg, self.resources)      # an hgrbs the host imported before: used, but said
        if warn is not None:
            self._warn(warn)

    # ---- per-variable access (pythonfmu's default path; used for start values at build time) ------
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

    # ---- logging: never raises, escapes '%' ----------------------------------------------------------
    def _fail(self, msg: str, status=Fmi2Status.error) -> bool:
        if self._error is None:
            self._error = msg
        try:
            self.log(escape_log(f"[{self.instance_name}] {msg}"), status)
        except Exception:
            pass
        return False

    def _warn(self, msg: str) -> None:
        try:
            self.log(escape_log(f"[{self.instance_name}] {msg}"), Fmi2Status.warning)
        except Exception:
            pass

    # ---- validation of one value -------------------------------------------------------------------
    def _check(self, i: int, value):
        """Return the typed value, or raise ValueError with the message naming variable, value, range."""
        hg = self._hg
        v = self._table[i]
        name = v.name
        if v.type == "String":
            if name == "solver.method" and value not in SOLVER_METHODS:
                raise ValueError(f"parameter 'solver.method' = {value!r} is not allowed; "
                                 f"allowed: one of {', '.join(SOLVER_METHODS)}")
            return str(value)
        x = float(value)
        if v.type == "Integer" and x == int(x):
            x = int(x)
        if name == "T_in":
            if not math.isfinite(x):
                raise ValueError(f"input 'T_in' = {x!r} N.m is not finite; allowed: finite, in (-inf, inf)")
            return x
        if name == "n_in":
            n_max = self._values[self._index["n_max"]]
            if not (math.isfinite(x) and 0.0 <= x <= n_max):
                raise ValueError(f"input 'n_in' = {x!r} rpm is out of range; allowed: finite, in "
                                 f"[0, {n_max:g}] (n_max = {n_max:g} rpm)")
            return x
        if name in ("rho_1", "rho_2"):
            if not (math.isfinite(x) and 0.0 <= x <= 1e-3):
                raise ValueError(f"input '{name}' = {x!r} m is out of range; allowed: finite, in [0, 0.001] m "
                                 "(0 .. 1 mm)")
            return x
        if name == "n_max":
            if not (math.isfinite(x) and x > 0.0):
                raise ValueError(f"parameter 'n_max' = {x!r} rpm is out of range; allowed: finite, in (0, inf)")
            return x
        if name.startswith("solver."):
            rule = hg.model.SolverSettings.RULES[name.split(".", 1)[1]]
            if not rule.ok(x):
                raise ValueError(f"parameter '{name}' = {x!r} is out of range; allowed: {rule.describe()}")
            return x
        if name in hg.params.SPEC:
            try:
                return hg.params.check_value(name, x)
            except hg.ParameterError as exc:
                raise ValueError(f"{exc} [{v.unit}]" if v.unit and v.unit != "1" else str(exc)) from None
        raise ValueError(f"variable '{name}' cannot be set (causality {v.causality})")

    def _set(self, i: int, value) -> None:
        v = self._table[i]
        if v.causality not in ("parameter", "input"):
            self._fail(f"variable '{v.name}' is a {v.causality} and cannot be set")
            return
        if v.causality == "parameter" and self._initialized:
            self._fail(f"parameter '{v.name}' has variability fixed: it can only be set before "
                       f"exitInitializationMode (value {value!r} refused)")
            return
        try:
            x = self._check(i, value)
        except (ValueError, TypeError) as exc:
            self._fail(str(exc))
            return
        if v.type == "String":
            changed = self._strings[i] != x
            self._strings[i] = x
        else:
            changed = self._values[i] != x
            self._values[i] = x           # the ball-pass outputs follow n_in when read (_refresh)
        if changed and not self._initialized:
            # a master iterating initial values sets the same values again: no new static solve then
            self._stale_calc = self._stale_static = True

    # ---- FMI getters/setters (override pythonfmu's: one array, never raise) -------------------------
    def get_real(self, vrs):
        # pythonfmu's default calls one Python getter per variable (~0.15 us each, ~6 us for the outputs);
        # this is one gather from the value array.  Hosts ask for the same references every step, so the
        # last request is kept (a contiguous run becomes a slice).  The C wrapper needs a list back (it
        # reads the result with PyList_GetItem).
        try:
            last = self._last_get
            if vrs == last[0]:
                ix, need = last[1], last[2]
            else:
                n = len(self._table)
                bad = [r for r in vrs if not (0 <= r < n) or self._table[r].type != "Real"]
                if bad:
                    self._fail(f"getReal: value reference {bad[0]} is not a Real variable of this FMU")
                    return [math.nan] * len(vrs)
                lo = vrs[0] if len(vrs) else 0
                if list(vrs) == list(range(lo, lo + len(vrs))):
                    ix = slice(lo, lo + len(vrs))
                else:
                    ix = np.asarray(vrs, dtype=np.intp)
                need = int(np.bitwise_or.reduce(self._needs[ix])) if len(vrs) else 0
                self._last_get = (list(vrs), ix, need)
            if need and (need & _FBP or not self._initialized):
                self._refresh(need)
            return self._values[ix].tolist()
        except Exception as exc:            # never escape (fatal)
            self._fail(f"getReal failed: {exc!r}")
            return [math.nan] * len(vrs)

    def get_integer(self, vrs):
        out = []
        for r in vrs:
            if 0 <= r < len(self._table) and self._table[r].type == "Integer":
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
            if 0 <= r < len(self._table) and self._table[r].type == kind:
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

    # ---- derived values ----------------------------------------------------------------------------
    def _current_params(self):
        vals = {n: self._values[self._index[n]] for n in self._param_names}
        return self._hg.Parameters(vals)

    def _update_calculated(self, params=None):
        try:
            p = params if params is not None else self._current_params()
        except Exception:
            return
        self._values[self._index["gear1.r_b"]] = p.base_radius(1)
        self._values[self._index["gear2.r_b"]] = p.base_radius(2)
        self._params_for_fbp = p
        self._update_ballpass()

    def _update_ballpass(self):
        p = getattr(self, "_params_for_fbp", None)
        if p is None:
            return
        n_in = float(self._u[1])
        fr = p.frequencies(n_in)
        for j in range(4):
            self._values[self._fbp0 + j] = fr[f"bearing{j + 1}.f_ballpass"]
        self._fbp_n = n_in

    def _refresh(self, need: int) -> None:
        """Bring what a read needs up to date: the ball-pass frequencies at the current n_in (they are
        not recomputed on every n_in set, ~13 us, but when read and n_in changed); in initialization mode
        the calculated parameters and the outputs: the static equilibrium of the current parameters and
        inputs, as exitInitializationMode will make it."""
        if not self._initialized and self._error is None:
            if self._stale_calc:
                self._stale_calc = False
                self._fbp_n = math.nan
                try:
                    self._update_calculated(self._current_params())
                except Exception as exc:
                    self._warn(f"initialization mode: calculated parameters not updated: {exc}")
            if need & _OUT and self._stale_static:
                self._preview_static()
        if need & _FBP and self._u[1] != self._fbp_n:
            self._update_ballpass()

    def _preview_static(self) -> None:
        self._stale_static = False
        self._static_ok = False
        try:
            ready = self._prepare("initialization mode (outputs read)", fail=self._warn)
            if ready is None:
                return
            st = self._static_state(*ready)
            if st is not None:
                self._y = st.y.copy()
                self._write_outputs(self._t)
                self._static_ok = True
        except Exception as exc:           # never escape (fatal); exitInitializationMode reports it
            self._warn(f"initialization mode: outputs not computed: {type(exc).__name__}: {exc}")

    def _write_outputs(self, t):
        self._kernel.outputs_into(t, self._y, self.model.P, self._u, self._out, self._f, self._fb)

    # ---- FMI life cycle ----------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t = float(start_time)
        self._stale_static = True            # the static state depends on the start time (mesh phase)

    def enter_initialization_mode(self):
        pass

    def _solver_settings(self):
        return self._hg.SolverSettings(method=self._strings[self._index["solver.method"]],
                                       h=float(self._values[self._index["solver.h"]]),
                                       rtol=float(self._values[self._index["solver.rtol"]]),
                                       atol=float(self._values[self._index["solver.atol"]]),
                                       hmax=float(self._values[self._index["solver.hmax"]]))

    def _prepare(self, where: str, fail):
        """The model of the current parameters and solver settings (built anew only when they changed)
        and the checked inputs; ``fail(message)`` and None when a value is not allowed."""
        hg = self._hg
        try:
            params = self._current_params()
        except hg.ParameterError as exc:
            fail(f"{where}: {exc}")
            return None
        solver = self._solver_settings()
        n_max = float(self._values[self._index["n_max"]])
        u = self._u.copy()
        try:
            hg.check_inputs(u, n_max)
        except hg.ParameterError as exc:
            fail(f"input '{exc.name}' = {exc.value!r} is out of range; allowed: {exc.allowed} "
                 f"(n_max = {n_max:g} rpm)")
            return None
        if self.model is None or self.model.params != params or self.model.solver != solver:
            self.model = hg.GearStage(params, solver)
        self._update_calculated(params)
        return u, fail

    def _static_state(self, u, fail):
        st = self.model.static_equilibrium(u, t=self._t)
        if not np.all(np.isfinite(st.y)):
            fail("the static equilibrium is not finite")
            return None
        if st.residual > 1e-3:
            self._warn(f"static equilibrium residual {st.residual:.3g} (N or N.m) after {st.iterations} "
                       "iterations")
        return st

    def exit_initialization_mode(self):
        """Build the model from the parameters set in initialization mode and solve the static
        equilibrium of the current parameters and inputs: the outputs at the start time are that state
        (already solved if an output was read in initialization mode since the last change).
        (pythonfmu ignores the return value: a failure is logged and the next do_step refuses.)"""
        if self._error is not None:
            self._fail(f"exitInitializationMode: the instance has an error: {self._error}")
            return
        try:
            ready = self._prepare("exitInitializationMode", fail=self._fail)
            if ready is None:
                return
            self.model.h_next = self.model.solver.h
            if not (self._static_ok and not self._stale_static):
                st = self._static_state(ready[0], lambda m: self._fail(f"exitInitializationMode: {m}"))
                if st is None:
                    return
                self._y = st.y.copy()
            self._write_outputs(self._t)
            self._initialized = True
        except Exception as exc:           # never escape (fatal)
            self._fail(f"exitInitializationMode failed: {type(exc).__name__}: {exc}")

    def do_step(self, current_time, step_size):
        if self._error is not None:
            return self._fail(f"doStep refused at t = {current_time:.9g} s: {self._error}")
        if not self._initialized:
            return self._fail("doStep called before exitInitializationMode succeeded")
        t_end = current_time + step_size
        if not (math.isfinite(step_size) and step_size >= 0.0):
            return self._fail(f"doStep: communication step size {step_size!r} s is not allowed; "
                              "allowed: finite, >= 0")
        try:
            y = self.model.advance(self._y, current_time, t_end, self._u)
        except self._hg.IntegrationError as exc:
            return self._fail(f"doStep from t = {current_time:.9g} s by {step_size:.9g} s: {exc}")
        except Exception as exc:
            return self._fail(f"doStep failed: {type(exc).__name__}: {exc}")
        self._y = y
        self._t = t_end
        self._write_outputs(t_end)
        return True

    def terminate(self):
        pass

    # ---- FMU state: the whole internal state, not only the registered variables ----------------------
    def _get_fmu_state(self):
        return {
            "format": STATE_FORMAT,
            "values": self._values.tolist(),            # inputs, parameters, outputs, calculated
            "strings": {str(k): v for k, v in self._strings.items()},
            "y": None if self._y is None else self._y.tolist(),
            "t": self._t,
            "h_next": None if self.model is None else float(self.model.h_next),
            "initialized": self._initialized,
            "error": self._error,
        }

    def _set_fmu_state(self, state):
        try:
            if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
                self._fail("setFMUstate: not a state of this FMU")
                return
            values = np.asarray(state["values"], dtype=float)
            if values.shape != self._values.shape:
                self._fail("setFMUstate: the state belongs to another variable table")
                return
            self._values[:] = values                 # in place: the input/output views stay valid
            self._strings = {int(k): v for k, v in state["strings"].items()}
            self._t = float(state["t"])
            self._initialized = bool(state["initialized"])
            self._error = state["error"]
            self._y = None if state["y"] is None else np.array(state["y"], dtype=float)
            self._fbp_n = math.nan                   # derived values: recomputed when next read
            self._stale_calc = self._stale_static = True
            self._static_ok = False
            hg = self._hg
            if self._initialized:
                params = self._current_params()
                solver = self._solver_settings()
                if self.model is None or self.model.params != params or self.model.solver != solver:
                    self.model = hg.GearStage(params, solver)
                self._update_calculated(params)
            if self.model is not None and state["h_next"] is not None:
                self.model.h_next = float(state["h_next"])
        except Exception as exc:
            self._fail(f"setFMUstate failed: {type(exc).__name__}: {exc}")

    # the state object is the dict above; JSON keeps floats exact (repr round-trips) and NaN
    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return json.dumps(state, allow_nan=True, separators=(",", ":")).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return json.loads(bytes(data).decode("utf-8"))
