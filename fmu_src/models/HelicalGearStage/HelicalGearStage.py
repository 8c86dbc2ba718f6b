"""pythonfmu slave of the 22-DOF helical gear stage: a thin FMI 2.0 Co-Simulation wrapper over
``hgrbs.GearStage`` (the physics package, which never imports this layer), on the project's slave base
``hgrbs_fmi.slave.Slave`` (value array, typed get/set, the one value check, sticky error, doStep preamble,
JSON state, bootstrap).  What is the gear stage's own stays here:

- the table (``VARIABLES``), built from ``hgrbs.SPECS`` (parameters.csv) and ``hgrbs.dofs``, so it is computed
  on first access (PEP 562 module ``__getattr__``) after the physics package is loaded
  (``hgrbs_fmi.physics.load_hgrbs``); its order is the committed one (``hgrbs_fmi/value_references/``);
- in initialization mode the outputs are the static equilibrium of the values set so far, solved lazily
  when an output is read (~0.15 s, only when something changed since the last solve);
- the ball-pass frequencies are computed when read (at the current n_in), the calculated parameters
  (base radii) follow the parameters;
- the model is rebuilt only when parameters or solver settings changed;
- the FMU state adds the 45-element state vector and the DP5 step memory to the base's values.
"""
from __future__ import annotations

import math

import numpy as np

from hgrbs_fmi import Var
from hgrbs_fmi.physics import load_hgrbs
from hgrbs_fmi.slave import Slave, SlaveError, committed_order, index_of, spec_var

MODEL_ID = "HelicalGearStage"

_OUT, _FBP, _CALC = 1, 2, 4          # what a read needs up to date: kernel outputs, ball-pass, calculated
_ALL = _OUT | _FBP | _CALC


# ---- the variable table ---------------------------------------------------------------------------
_TABLE: list[Var] | None = None


def _build_table(hg) -> list[Var]:
    """Inputs, the kernel's outputs, the ball-pass frequencies, the parameters, the FMU settings and the
    calculated parameters: every row from the physics package's tables (dofs.OUTPUTS, parameters.csv with
    rules.csv); the order of value references is the committed one (``committed_order``)."""
    from hgrbs.dofs import INPUT_NAMES, OUTPUTS

    spec = hg.params.SPEC
    rows: list[Var] = [spec_var(spec[name], "input") for name in INPUT_NAMES]
    rows += [Var(o.name, "output", "continuous", "Real", None, o.unit, description=o.description) for o in OUTPUTS]
    for j in range(1, 5):
        rows.append(Var(f"bearing{j}.f_ballpass", "output", "continuous", "Real", None, "Hz",
                        description=f"Ball-pass frequency of bearing {j} at the current n_in (outer race, "
                                    "N_b * shaft frequency * cage ratio)"))
    rows += [spec_var(s, "parameter") for s in hg.SPECS if s.causality == "parameter"]
    rows += [spec_var(s, "parameter") for s in hg.params.SETTINGS]
    rows += [
        Var("gear1.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driving gear, m_n z_1 cos(alpha_t) / (2 cos(beta))"),
        Var("gear2.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driven gear, m_n z_2 cos(alpha_t) / (2 cos(beta))"),
    ]
    return rows


def _output_table(hg) -> list[Var]:
    """The table in value-reference order: the committed rows first, new rows after (append-only)."""
    global _TABLE
    if _TABLE is None:
        _TABLE = committed_order(MODEL_ID, _build_table(hg))
    return _TABLE


def __getattr__(name):
    """Module attribute ``VARIABLES`` (PEP 562): built on first access from the physics package."""
    if name == "VARIABLES":
        return _output_table(load_hgrbs(None))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---- the slave -------------------------------------------------------------------------------------
class HelicalGearStage(Slave):
    description = ("22-DOF helical gear-rotor-bearing model of one wind-turbine gearbox stage (coupled "
                   "lateral-torsional-axial, Hertz angular contact ball bearings)")

    def table(self, hg):
        return _output_table(hg)

    def setup(self):
        hg = self._hg
        from hgrbs import kernel
        from hgrbs.dofs import INPUT_NAMES, N_DOF, N_OUTPUT, OUTPUT_NAMES
        self._kernel = kernel
        ix, vals = self._index, self._values
        # the kernel's inputs and outputs by value reference: views when contiguous, else gather/scatter
        self._u_ix = index_of([ix[n] for n in INPUT_NAMES])
        self._out_ix = index_of([ix[n] for n in OUTPUT_NAMES])
        self._u_view = vals[self._u_ix] if isinstance(self._u_ix, slice) else None
        self._out_view = isinstance(self._out_ix, slice)
        self._out = vals[self._out_ix] if self._out_view else np.empty(N_OUTPUT)
        self._fbp_ix = [ix[f"bearing{j}.f_ballpass"] for j in range(1, 5)]
        self._n_in_vr = ix["n_in"]
        self._f = np.empty(N_DOF)
        self._fb = np.empty(12)
        self._needs[self._out_ix] = _OUT
        self._needs[self._fbp_ix] = _FBP
        for i, v in enumerate(self._table):
            if v.causality == "calculatedParameter":
                self._needs[i] = _CALC
        self._fbp_n = math.nan                    # the n_in the ball-pass outputs were computed for
        self._params_for_fbp = None
        self._static_ok = False                   # self._y is the static state of the current values
        self._param_names = [v.name for v in self._table if v.causality == "parameter"
                             and v.name in hg.params.SPEC]
        self.model = None
        self._y = None
        # initialization mode: outputs and calculated parameters follow the parameters and inputs set so
        # far, computed lazily when read (refresh): the static solve only when an output is read and
        # something changed since the last solve, never on a set
        self._stale = _OUT
        self._update_calculated()

    def _u(self):
        return self._u_view if self._u_view is not None else self._values[self._u_ix]

    # ---- what a set makes stale -----------------------------------------------------------------------
    def changed(self, i):
        if i == self._n_in_vr:
            self._stale |= _FBP                   # the ball-pass outputs follow n_in when read
        if not self._initialized:
            # a master iterating initial values sets the same values again: no change, no new solve
            self._stale |= _ALL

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
        self._stale &= ~_CALC
        self._update_ballpass()

    def _update_ballpass(self):
        p = self._params_for_fbp
        if p is None:
            return
        n_in = float(self._values[self._n_in_vr])
        fr = p.frequencies(n_in)
        for j, i in enumerate(self._fbp_ix):
            self._values[i] = fr[f"bearing{j + 1}.f_ballpass"]
        self._fbp_n = n_in
        self._stale &= ~_FBP

    def refresh(self, need: int) -> None:
        """Bring what a read needs up to date: the ball-pass frequencies at the current n_in (not
        recomputed on every n_in set, ~13 us, but when read and n_in changed); in initialization mode the
        calculated parameters and the outputs: the static equilibrium of the current parameters and
        inputs, as exitInitializationMode will make it."""
        if not self._initialized and self._error is None:
            if self._stale & _CALC:
                self._stale &= ~_CALC
                self._fbp_n = math.nan
                try:
                    self._update_calculated(self._current_params())
                except Exception as exc:
                    self._warn(f"initialization mode: calculated parameters not updated: {exc}")
            if need & _OUT and self._stale & _OUT:
                self._preview_static()
        if need & _FBP:
            if self._values[self._n_in_vr] != self._fbp_n:
                self._update_ballpass()
            self._stale &= ~_FBP

    def _preview_static(self) -> None:
        self._stale &= ~_OUT
        self._static_ok = False
        try:
            u = self._prepare()
            st = self._static_state(u)
            self._y = st.y.copy()
            self._write_outputs(self._t)
            self._static_ok = True
        except SlaveError as exc:          # exitInitializationMode reports it as an error
            self._warn(f"initialization mode (outputs read): {exc}")
        except Exception as exc:           # never escape (fatal)
            self._warn(f"initialization mode: outputs not computed: {type(exc).__name__}: {exc}")

    def _write_outputs(self, t):
        self._kernel.outputs_into(t, self._y, self.model.P, self._u(), self._out, self._f, self._fb)
        if not self._out_view:
            self._values[self._out_ix] = self._out

    # ---- FMI life cycle ----------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time, stop_time, tolerance)
        self._stale |= _OUT                  # the static state depends on the start time (mesh phase)

    def _solver_settings(self):
        return self._hg.SolverSettings(method=self.value("solver.method"), h=self.value("solver.h"),
                                       rtol=self.value("solver.rtol"), atol=self.value("solver.atol"),
                                       hmax=self.value("solver.hmax"))

    def _prepare(self):
        """The model of the current parameters and solver settings (built anew only when they changed)
        and the inputs, checked again (n_max may have been set after n_in); SlaveError when a value or a
        combination is not allowed."""
        hg = self._hg
        try:
            params = self._current_params()
        except hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None
        for i in range(len(self._table)):
            if self._table[i].causality == "input":
                try:
                    self.check_value(i, float(self._values[i]))
                except ValueError as exc:
                    raise SlaveError(str(exc)) from None
        solver = self._solver_settings()
        if self.model is None or self.model.params != params or self.model.solver != solver:
            self.model = hg.GearStage(params, solver)
        self._update_calculated(params)
        return self._u().copy()

    def _static_state(self, u):
        st = self.model.static_equilibrium(u, t=self._t)
        if not np.all(np.isfinite(st.y)):
            raise SlaveError("the static equilibrium is not finite")
        if st.residual > 1e-3:
            self._warn(f"static equilibrium residual {st.residual:.3g} (N or N.m) after {st.iterations} "
                       "iterations")
        return st

    def initialize(self):
        """Build the model from the parameters set in initialization mode and solve the static
        equilibrium of the current parameters and inputs: the outputs at the start time are that state
        (already solved if an output was read in initialization mode since the last change)."""
        u = self._prepare()
        self.model.h_next = self.model.solver.h
        if not (self._static_ok and not self._stale & _OUT):
            self._y = self._static_state(u).y.copy()
        self._write_outputs(self._t)
        self._stale = 0

    def advance(self, t, dt):
        t_end = t + dt
        try:
            y = self.model.advance(self._y, t, t_end, self._u())
        except self._hg.IntegrationError as exc:
            raise SlaveError(f"doStep from t = {t:.9g} s by {dt:.9g} s: {exc}") from None
        except Exception as exc:
            raise SlaveError(f"doStep failed: {type(exc).__name__}: {exc}") from None
        self._y = y
        self._write_outputs(t_end)

    # ---- FMU state: the base's values plus the state vector and the DP5 step memory --------------------
    def get_state(self):
        return {"y": None if self._y is None else self._y.tolist(),
                "h_next": None if self.model is None else float(self.model.h_next)}

    def set_state(self, data):
        self._y = None if data["y"] is None else np.array(data["y"], dtype=float)
        self._fbp_n = math.nan                   # derived values: recomputed when next read
        self._static_ok = False
        self._stale = _ALL
        if self._initialized:
            params = self._current_params()
            solver = self._solver_settings()
            if self.model is None or self.model.params != params or self.model.solver != solver:
                self.model = self._hg.GearStage(params, solver)
            self._update_calculated(params)
            self._stale = 0
        if self.model is not None and data["h_next"] is not None:
            self.model.h_next = float(data["h_next"])
