"""The gear-stage slave logic shared by the two gear-stage FMUs, on the project's slave base
(``hgrbs_fmi.slave.Slave``: value array, typed get/set, the one value check, sticky error, doStep preamble,
JSON state, bootstrap).

- :class:`GearStageSlave`: the 22-DOF model of ``hgrbs`` behind FMI.  What it does for both FMUs:
  the table from the physics package's tables, in the committed value-reference order; in initialization
  mode the outputs are the start state of the values set so far, computed lazily when an output is read
  (only when something changed since); the calculated parameters (base radii) follow the parameters; the
  model is rebuilt only when parameters or solver settings changed; the FMU state adds the state vector
  and the DP5 step memory to the base's values.
- :class:`KinematicStage` (``HelicalGearStage.fmu``): ``hgrbs.GearStage``, input speed and torque
  prescribed, T_out = T_in / i; the start is the static equilibrium; ball-pass frequencies at the current
  ``n_in``, computed when read.
- :class:`DrivetrainStage` (``HelicalGearStageDrivetrain.fmu``): ``hgrbs.model.GearStageDrivetrain``, the
  stage as a torsional member of a drivetrain (MODEL.md, "The drivetrain variant"): torques in at both
  terminals (``T_in``, ``T_load``), speeds out (``n_in``, ``n_out``); no output depends directly on an
  input (the model description says so); parameter ``n_0`` the speed at the start.

A script (``fmu_src/models/<Id>/<Id>.py``) subclasses one of the two with its ``MODEL_ID`` and
``description`` and exposes ``VARIABLES`` with :func:`module_variables`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import Var
from .physics import load_hgrbs
from .slave import Slave, SlaveError, index_of, spec_var
from .value_references import committed_order

_OUT, _FBP, _CALC = 1, 2, 4          # what a read needs up to date: outputs, ball-pass, calculated
_ALL = _OUT | _FBP | _CALC


def _calculated() -> list[Var]:
    return [
        Var("gear1.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driving gear, m_n z_1 cos(alpha_t) / (2 cos(beta))"),
        Var("gear2.r_b", "calculatedParameter", "fixed", "Real", None, "m",
            description="Base radius of the driven gear, m_n z_2 cos(alpha_t) / (2 cos(beta))"),
    ]


def _statistics() -> list[Var]:
    """The interval statistics (hgrbs.statistics.STATISTICS: the one table), outputs of both FMUs.  In
    initialization mode they are the values of the start state; n_loaded is an Integer."""
    from hgrbs.statistics import STATISTICS
    return [Var(s.name, "output", "continuous" if s.type == "Real" else "discrete", s.type, None,
                s.unit if s.type == "Real" else None, description=s.description) for s in STATISTICS]


def _life() -> list[Var]:
    """The online damage outputs (hgrbs.life_online.LIFE_OUTPUTS: the one table), outputs of both FMUs,
    appended after the statistics (value references append-only).  In initialization mode: 0 (L10h: the
    cap, no interval yet)."""
    from hgrbs.life_online import LIFE_OUTPUTS
    return [Var(o.name, "output", "continuous" if o.type == "Real" else "discrete", o.type, None,
                o.unit if o.type == "Real" else None, description=o.description) for o in LIFE_OUTPUTS]


def module_variables(cls):
    """A script's PEP 562 module ``__getattr__`` giving ``VARIABLES`` (built on first access, after the
    physics package is loaded)."""
    def __getattr__(name):
        if name == "VARIABLES":
            return cls.table_for(load_hgrbs(None))
        raise AttributeError(f"module {cls.__module__!r} has no attribute {name!r}")
    return __getattr__


class GearStageSlave(Slave):
    """The common part of the gear-stage FMUs (see the module docstring); subclasses define the table
    (``build_table``), the model (``make_model``), the start state (``start_state``), the inputs
    (``INPUTS``) and the outputs the model computes (``output_names``)."""

    MODEL_ID = ""
    INPUTS: tuple[str, ...] = ()
    BALLPASS = False
    _TABLE: list[Var] | None = None            # per subclass (set on the class by table_for)

    # ---- the table --------------------------------------------------------------------------------------
    @classmethod
    def build_table(cls, hg) -> list[Var]:
        raise NotImplementedError

    @classmethod
    def table_for(cls, hg) -> list[Var]:
        """The table in value-reference order: the committed rows first, new rows after (append-only)."""
        if cls.__dict__.get("_TABLE") is None:
            cls._TABLE = committed_order(cls.MODEL_ID, cls.build_table(hg))
        return cls._TABLE

    def table(self, hg):
        return self.table_for(hg)

    @classmethod
    def output_names(cls, hg) -> tuple[str, ...]:
        raise NotImplementedError

    # ---- the model ----------------------------------------------------------------------------------------
    def make_model(self, params, solver):
        raise NotImplementedError

    def start_state(self, u) -> np.ndarray:
        raise NotImplementedError

    def model_params(self):
        """The physics parameters of the current values (Parameters; ParameterError when invalid)."""
        vals = {n: self._values[self._index[n]] for n in self._param_names}
        return self._hg.Parameters(vals)

    # ---- setup -----------------------------------------------------------------------------------------
    def setup(self):
        hg = self._hg
        from hgrbs.dofs import N_DOF
        ix, vals = self._index, self._values
        names = self.output_names(hg)
        self._u_ix = index_of([ix[n] for n in self.INPUTS])
        self._out_ix = index_of([ix[n] for n in names])
        self._u_view = vals[self._u_ix] if isinstance(self._u_ix, slice) else None
        self._out_view = isinstance(self._out_ix, slice)
        self._out = vals[self._out_ix] if self._out_view else np.empty(len(names))
        self._f = np.empty(N_DOF)
        self._fb = np.empty(12)
        self._needs[self._out_ix] = _OUT
        from hgrbs.statistics import N_STAT, STAT_NAMES
        self._stat_ix = index_of([ix[n] for n in STAT_NAMES])
        self._needs[self._stat_ix] = _OUT
        # the statistics of the last communication interval: a view of the values when their references are
        # contiguous (doStep's compiled call then writes outputs and statistics straight into the values)
        self._stat_view = isinstance(self._stat_ix, slice)
        self._stats = vals[self._stat_ix] if self._stat_view else np.zeros(N_STAT)
        self._stats[:] = 0.0
        from hgrbs.life_online import LIFE_NAMES, N_LACC, N_LIFE, life_outputs_into
        self._life_outputs_into = life_outputs_into     # bound once: an import in doStep cost ~0.5-1 us a step
        self._life_ix = index_of([ix[n] for n in LIFE_NAMES])
        self._needs[self._life_ix] = _OUT
        self._lacc = np.zeros(N_LACC)             # the damage sums since the start (part of the FMU state)
        self._life_vals = np.empty(N_LIFE)
        self._life_warned = 0                     # 1: torque reversal, 2: DP5, 4: coarse steps logged (once each)
        self._life_on = True                      # life.online, read at exitInitializationMode and a restore
        self._write_life()
        if self.BALLPASS:
            self._fbp_ix = [ix[f"bearing{j}.f_ballpass"] for j in range(1, 5)]
            self._needs[self._fbp_ix] = _FBP
        for i, v in enumerate(self._table):
            if v.causality == "calculatedParameter":
                self._needs[i] = _CALC
        self._fbp_n = math.nan                    # the n_in the ball-pass outputs were computed for
        self._params_for_fbp = None
        self._static_ok = False                   # self._y is the start state of the current values
        self._param_names = [v.name for v in self._table if v.causality == "parameter"
                             and v.name in hg.params.SPEC]
        self.model = None
        self._y = None
        # initialization mode: outputs and calculated parameters follow the parameters and inputs set so
        # far, computed lazily when read (refresh): the start solve only when an output is read and
        # something changed since the last solve, never on a set
        self._stale = _OUT
        self._update_calculated()

    def _u(self):
        return self._u_view if self._u_view is not None else self._values[self._u_ix]

    def _write_life(self):
        self._life_outputs_into(self._lacc, self._life_vals)
        self._values[self._life_ix] = self._life_vals

    # ---- what a set makes stale -----------------------------------------------------------------------
    def changed(self, i):
        if not self._initialized:
            # a master iterating initial values sets the same values again: no change, no new solve
            self._stale |= _ALL

    # ---- derived values ----------------------------------------------------------------------------
    def _update_calculated(self, params=None):
        try:
            p = params if params is not None else self.model_params()
        except Exception:
            return
        self._values[self._index["gear1.r_b"]] = p.base_radius(1)
        self._values[self._index["gear2.r_b"]] = p.base_radius(2)
        self._params_for_fbp = p
        self._stale &= ~_CALC
        self._update_ballpass()

    def _update_ballpass(self):
        pass

    def refresh(self, need: int) -> None:
        """Bring what a read needs up to date; in initialization mode the calculated parameters and the
        outputs: the start state of the current parameters and inputs, as exitInitializationMode will
        make it."""
        if not self._initialized and self._error is None:
            if self._stale & _CALC:
                self._stale &= ~_CALC
                self._fbp_n = math.nan
                try:
                    self._update_calculated(self.model_params())
                except Exception as exc:
                    self._warn(f"initialization mode: calculated parameters not updated: {exc}")
            if need & _OUT and self._stale & _OUT:
                self._preview_start()

    def _preview_start(self) -> None:
        self._stale &= ~_OUT
        self._static_ok = False
        try:
            u = self._prepare()
            self._y = self._checked_start(u)
            self._write_outputs(self._t)
            self._write_initial_statistics(u)
            self._static_ok = True
        except SlaveError as exc:          # exitInitializationMode reports it as an error
            self._warn(f"initialization mode (outputs read): {exc}")
        except Exception as exc:           # never escape (fatal)
            self._warn(f"initialization mode: outputs not computed: {type(exc).__name__}: {exc}")

    def _write_outputs(self, t):
        raise NotImplementedError

    # ---- FMI life cycle ----------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time, stop_time, tolerance)
        self._stale |= _OUT                  # the start state depends on the start time (mesh phase)

    def _solver_settings(self):
        return self._hg.SolverSettings(method=self.value("solver.method"), h=self.value("solver.h"),
                                       rtol=self.value("solver.rtol"), atol=self.value("solver.atol"),
                                       hmax=self.value("solver.hmax"), ramp=self.value("solver.ramp"))

    def _prepare(self):
        """The model of the current parameters and solver settings (built anew only when they changed)
        and the inputs, checked again (a bound may name a parameter set after the input); SlaveError when
        a value or a combination is not allowed."""
        hg = self._hg
        try:
            params = self.model_params()
        except hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None
        if not self._initialized:
            self.derive_inputs(params)
        for i in range(len(self._table)):
            if self._table[i].causality == "input":
                try:
                    self.check_value(i, float(self._values[i]))
                except ValueError as exc:
                    raise SlaveError(str(exc)) from None
        solver = self._solver_settings()
        if self.model_stale(params, solver):
            try:
                self.model = self.make_model(params, solver)
            except hg.ParameterError as exc:
                raise SlaveError(str(exc)) from None
        self._update_calculated(params)
        return self._u().copy()

    def model_stale(self, params, solver) -> bool:
        """The model must be built anew for these parameters and solver settings."""
        return self.model is None or self.model.params != params or self.model.solver != solver

    def derive_inputs(self, params) -> None:
        """Initialization mode: inputs whose default derives from other values and that the host has not
        set take it (the drivetrain variant's T_load = T_in / i)."""

    def _checked_start(self, u):
        y = np.asarray(self.start_state(u), dtype=float)
        if not np.all(np.isfinite(y)):
            raise SlaveError("the start state (static equilibrium) is not finite")
        return y.copy()

    def initialize(self):
        """Build the model from the parameters set in initialization mode and the start state of the
        current parameters and inputs: the outputs at the start time are that state (already solved if an
        output was read in initialization mode since the last change)."""
        u = self._prepare()
        self.model.h_next = self.model.solver.h          # DP5: 0 is an automatic first step
        if not (self._static_ok and not self._stale & _OUT):
            self._y = self._checked_start(u)
        # RK4's stability limit from the linearisation at the start: a solver.h above 0.9 h_stab is refused
        # (pythonfmu ignores exitInitializationMode's status: the refusal shows at the first doStep)
        try:
            self.check_step(u)
        except self._hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None
        self.model_base.t_start = self._t                # the clean start's ramp begins here
        self._life_on = bool(self.value("life.online"))
        self._lacc[:] = 0.0                              # the damage sums start here
        self._life_warned = 0
        self._write_life()
        self._write_outputs(self._t)
        self._write_initial_statistics(u)
        self._stale = 0

    @property
    def model_base(self):
        """The base GearStage of the model (itself, or the variant's): the step rule, ramp and limits."""
        return getattr(self.model, "base", self.model)

    def check_step(self, u):
        raise NotImplementedError

    def _write_initial_statistics(self, u):
        self.model.initial_statistics(self._y, u, self._t, self._stats)
        if not self._stat_view:
            self._values[self._stat_ix] = self._stats

    def advance(self, t, dt):
        """The step in one call of the physics package (``communication_step``: state, outputs and statistics
        in place, nothing written when it fails)."""
        try:
            life = self._lacc if self._life_on else None          # life.online = 0: the plain step
            life_ok = self.model.communication_step(self._y, t, t + dt, self._u(), self._out, self._stats,
                                                    life=life) or life is None
        except self._hg.IntegrationError as exc:
            raise SlaveError(f"doStep from t = {t:.9g} s by {dt:.9g} s: {exc}") from None
        except Exception as exc:
            raise SlaveError(f"doStep failed: {type(exc).__name__}: {exc}") from None
        if not self._out_view:
            self._values[self._out_ix] = self._out
        if not self._stat_view:
            self._values[self._stat_ix] = self._stats
        if life is not None:                  # life.online = 0: the sums and their outputs stay as they are
            self._write_life()
        if not life_ok and not self._life_warned & 2:
            self._life_warned |= 2
            self._warn("the online damage outputs (bearingJ.damage, gearK.damage_F, ...) are integrated with "
                       "solver.method RK4 only; with DP5 they keep their last values")
        if self._lacc[12] > 0 and not self._life_warned & 1:
            self._life_warned |= 1
            self._warn(f"torque reversal by t = {t + dt:.6g} s: the mesh force went negative (the linear "
                       "mesh then pushes on the back flank, which this model does not have); counted in "
                       "mesh.reversals, the gear damage takes it as no load. Logged once.")
        if self._lacc[26] > 0 and not self._life_warned & 4:
            self._life_warned |= 4
            self._warn(f"by t = {t + dt:.6g} s an internal step was longer than a quarter of the mesh period "
                       "(solver.h against 60 / (n_in z1)): the engagement peaks (gearK.damage_F_peaks, "
                       "damage_H_peaks) are not resolved; counted in mesh.coarse_steps. Logged once.")

    # ---- FMU state: the base's values plus the state vector and the DP5 step memory --------------------
    def get_state(self):
        return {"y": None if self._y is None else np.asarray(self._y, dtype=float).tolist(),
                "h_next": None if self.model is None else float(self.model.h_next),
                "t_start": None if self.model is None else float(self.model_base.t_start),
                "life": self._lacc.tolist(), "life_warned": int(self._life_warned)}

    def set_state(self, data):
        self._y = None if data["y"] is None else np.array(data["y"], dtype=float)
        if data.get("life") is not None:
            self._lacc[:] = np.array(data["life"], dtype=float)
            self._life_warned = int(data.get("life_warned", 0))
            self._write_life()
        self._fbp_n = math.nan                   # derived values: recomputed when next read
        self._static_ok = False
        self._stale = _ALL
        if self._initialized:
            params = self.model_params()
            solver = self._solver_settings()
            if self.model_stale(params, solver):
                self.model = self.make_model(params, solver)
            self._update_calculated(params)
            self._life_on = bool(self.value("life.online"))
            self._stale = 0
        if self.model is not None and data["h_next"] is not None:
            self.model.h_next = float(data["h_next"])
        if self.model is not None and data.get("t_start") is not None:
            self.model_base.t_start = float(data["t_start"])


# ---- HelicalGearStage: speed and torque prescribed ----------------------------------------------------------
class KinematicStage(GearStageSlave):
    """``hgrbs.GearStage`` behind FMI: inputs T_in, n_in, rho_1, rho_2; T_out = T_in / i (Eq. 8)."""

    BALLPASS = True

    @classmethod
    def build_table(cls, hg) -> list[Var]:
        """Inputs, the kernel's outputs, the ball-pass frequencies, the parameters, the FMU settings and the
        calculated parameters: every row from the physics package's tables (dofs.OUTPUTS, parameters.csv
        with rules.csv)."""
        from hgrbs.dofs import INPUT_NAMES, OUTPUTS
        spec = hg.params.SPEC
        rows: list[Var] = [spec_var(spec[name], "input") for name in INPUT_NAMES]
        rows += [Var(o.name, "output", "continuous", "Real", None, o.unit, description=o.description)
                 for o in OUTPUTS]
        for j in range(1, 5):
            rows.append(Var(f"bearing{j}.f_ballpass", "output", "continuous", "Real", None, "Hz",
                            description=f"Ball-pass frequency of bearing {j} at the current n_in (outer race, "
                                        "N_b * shaft frequency * cage ratio)"))
        rows += [spec_var(s, "parameter") for s in hg.SPECS if s.causality == "parameter"]
        rows += [spec_var(s, "parameter") for s in hg.params.SETTINGS]
        return rows + _calculated() + _statistics() + _life()

    @classmethod
    def output_names(cls, hg):
        from hgrbs.dofs import OUTPUT_NAMES
        return OUTPUT_NAMES

    @property
    def INPUTS(self):
        from hgrbs.dofs import INPUT_NAMES
        return INPUT_NAMES

    def setup(self):
        from hgrbs import kernel
        self._kernel = kernel
        self._n_in_vr = self._index["n_in"]
        super().setup()

    def changed(self, i):
        if i == self._n_in_vr:
            self._stale |= _FBP                   # the ball-pass outputs follow n_in when read
        super().changed(i)

    def make_model(self, params, solver):
        return self._hg.GearStage(params, solver)

    def start_state(self, u):
        st = self.model.static_equilibrium(u, t=self._t)
        if st.residual > 1e-3:
            self._warn(f"static equilibrium residual {st.residual:.3g} (N or N.m) after {st.iterations} "
                       "iterations")
        self._static = st
        return st.y

    def check_step(self, u):
        st = getattr(self, "_static", None)
        self.model.check_step(st if st is not None else self.model.static_equilibrium(u, t=self._t))

    def _write_outputs(self, t):
        P, u = self.model.excitation(t, self._u())       # with a clean start under way: the ramped values
        self._kernel.outputs_into(t, self._y, P, u, self._out, self._f, self._fb)
        if not self._out_view:
            self._values[self._out_ix] = self._out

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
        """Also the ball-pass frequencies at the current n_in (not recomputed on every n_in set, ~13 us,
        but when read and n_in changed)."""
        super().refresh(need)
        if need & _FBP:
            if self._values[self._n_in_vr] != self._fbp_n:
                self._update_ballpass()
            self._stale &= ~_FBP


# ---- HelicalGearStageDrivetrain: torques in, speeds out ----------------------------------------------------
# the variant leaves the torque fluctuation out (T_in is the host shaft's torque, MODEL.md)
VARIANT_DROPPED = ("torque.T_r", "torque.omega", "torque.phi")
VARIANT_INPUTS = ("T_in", "T_load", "rho_1", "rho_2", "T_aero")
# the rotor side (hgrbs.layout.ROTOR_SIDE_NAMES: rotor.inside = 1 puts the rotor's inertia, the low-speed shaft
# and the upstream stages in the model; the cut across the rotor's inertia, docs/ssp.md)
ROTOR_SIDE = ("rotor.inside", "rotor.J", "lss.k", "lss.c", "upstream.ratio", "upstream.eta")

_VARIANT_DESCRIPTIONS = {
    "T_in": "Torque the host's shaft applies at the input terminal (no internal fluctuation)",
    "T_load": ("Torque the load (generator) applies against the output terminal's rotation; unless the host "
               "sets it before exitInitializationMode it is T_in/i there (the start value is the reference T_in/i)"),
    "load.J": ("Rotational inertia at the output terminal: the generator rotor (30 kg.m2); the host's generator "
               "model must not count it again"),
}


def _variant_module(hg):
    mod = getattr(hg, "variant", None)
    if getattr(mod, "SPEC", None) is None:
        import importlib
        mod = importlib.import_module("hgrbs.variant")
    return mod


def variant_specs(hg) -> dict:
    """The rule rows of the variant's own values and defaults (T_load, n_0, input.J, T_aero, the rotor side):
    the physics package's table (``hgrbs.variant.SPEC``, from variant_parameters.csv), the library's defaults
    too."""
    return dict(_variant_module(hg).SPEC)


class DrivetrainStage(GearStageSlave):
    """``hgrbs.model.GearStageDrivetrain`` behind FMI (see the module docstring)."""

    INPUTS = VARIANT_INPUTS

    @classmethod
    def build_table(cls, hg) -> list[Var]:
        from hgrbs.dofs import DRIVETRAIN_OUTPUTS
        spec = hg.params.SPEC
        vs = variant_specs(hg)

        def var_of(s, causality, start=None, description=None):
            v = spec_var(s, causality)
            kw = {}
            if start is not None:
                kw["start"] = float(start)
            if description is not None:
                kw["description"] = description
            return dataclasses.replace(v, **kw) if kw else v

        rows: list[Var] = [
            var_of(spec["T_in"], "input", description=_VARIANT_DESCRIPTIONS["T_in"]),
            var_of(vs["T_load"], "input", description=_VARIANT_DESCRIPTIONS["T_load"]),   # start T_in / i
            var_of(spec["rho_1"], "input"),
            var_of(spec["rho_2"], "input"),
            var_of(vs["T_aero"], "input"),            # start: the balance of T_in (derive_inputs)
        ]
        # no output depends directly on an input (the state carries every one: no algebraic loop for a
        # master); at the start n_in = n_0 and n_out = n_0 z1/z2 whatever the inputs, the energies are 0
        out_deps = ("n_0", "gear1.teeth", "gear2.teeth")
        start_deps = {"n_in": ("n_0",), "n_out": out_deps, "omega_in": ("n_0",), "omega_out": out_deps,
                      "omega_in_mean": ("n_0",), "omega_out_mean": out_deps,
                      "n_rotor": ("n_0", "rotor.inside", "upstream.ratio")}
        rows += [Var(o[0], "output", "continuous", "Real", None, o[1], description=o[2], depends=(),
                     initial_depends=(() if o[0].startswith("energy.") else start_deps.get(o[0])))
                 for o in DRIVETRAIN_OUTPUTS]
        rows.append(var_of(vs["n_0"], "parameter"))
        rows += [var_of(vs[n], "parameter") for n in ROTOR_SIDE]
        for s in hg.SPECS:
            if s.causality != "parameter" or s.name in VARIANT_DROPPED:
                continue
            if s.name in vs:                         # the variant's default and description (input.J)
                rows.append(var_of(s, "parameter", start=vs[s.name].default, description=vs[s.name].description))
            elif s.name == "load.J":
                rows.append(var_of(s, "parameter", description=_VARIANT_DESCRIPTIONS[s.name]))
            else:
                rows.append(spec_var(s, "parameter"))
        rows += [spec_var(s, "parameter") for s in hg.params.SETTINGS if s.name != "n_max"]
        return rows + _calculated() + [dataclasses.replace(v, depends=(), initial_depends=None)
                                       for v in _statistics() + _life()]

    @classmethod
    def output_names(cls, hg):
        from hgrbs.dofs import DRIVETRAIN_OUTPUTS
        return tuple(o[0] for o in DRIVETRAIN_OUTPUTS)

    def setup(self):
        from hgrbs import kernel
        self._kernel = kernel
        self._vspec = variant_specs(self._hg)
        super().setup()

    def spec_of(self, name):
        s = self._vspec.get(name)
        return s if s is not None else super().spec_of(name)

    def model_params(self):
        vals = {n: self._values[self._index[n]] for n in self._param_names}
        vals.update({n: 0.0 for n in VARIANT_DROPPED if n == "torque.T_r"})
        return self._hg.Parameters(vals)

    def make_model(self, params, solver):
        return _variant_class(self._hg)(params, solver, rotor_side=self._rotor_side())

    def _rotor_side(self) -> dict:
        """The rotor side's values, each checked by its rule (SlaveError naming it and its range)."""
        try:
            return _variant_module(self._hg).rotor_side({n: self.value(n) for n in ROTOR_SIDE})
        except self._hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None

    def model_stale(self, params, solver) -> bool:
        return super().model_stale(params, solver) or self.model.rotor_side != self._rotor_side()

    def derive_inputs(self, params) -> None:
        # T_load balances T_in unless the host set it, as the library's GearStageDrivetrain.inputs(); T_aero
        # likewise through the upstream stages (the rotor side's start is then at rest)
        rs = self._rotor_side()
        i, k = self._index["T_aero"], self._index["T_in"]
        if rs["rotor.inside"] == 1 and i in self._host_set:
            # the rotor side inside: its start is at rest under the host's T_aero, the stage solved at the
            # shaft's torque through the upstream stages (T_in is then no input of the host's)
            self._values[k] = self.value("T_aero") * rs["upstream.eta"] / rs["upstream.ratio"]
        elif i not in self._host_set:
            self._values[i] = self.value("T_in") * rs["upstream.ratio"] / rs["upstream.eta"]
        j = self._index["T_load"]
        if j not in self._host_set:
            self._values[j] = self.value("T_in") / params.ratio

    def start_state(self, u):
        return self.model.start(self.value("n_0"), u, t=self._t)

    def check_step(self, u):
        self.model.check_step(u, self.value("n_0"))

    def _write_outputs(self, t):
        P, u = self.model_base.excitation(t, self._u())  # with a clean start under way: the ramped values
        self._kernel.outputs_drivetrain_into(t, self._y, P, u, self._out, self._f, self._fb)
        if not self._out_view:
            self._values[self._out_ix] = self._out


def _variant_class(hg):
    cls = getattr(hg, "GearStageDrivetrain", None)
    if cls is None:
        import importlib
        cls = importlib.import_module("hgrbs.model").GearStageDrivetrain
    return cls
