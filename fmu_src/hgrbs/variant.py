"""The drivetrain variant of the gear stage (MODEL.md "The drivetrain variant"): the stage as a torsional element
of a drivetrain loop, torque in and speed out at both ends, from the same right-hand side as the base model
(``kernel._forces_model`` with the DRIVETRAIN switch; model id ``integrators.GEAR_STAGE_DRIVETRAIN``).

    >>> m = GearStageDrivetrain()
    >>> u = m.inputs()                       # [T_in, T_load, rho_1, rho_2], T_load = T_in/i by default
    >>> y = m.start(500.0, u)                # base static equilibrium, chain turning at 500 r/min
    >>> y = m.advance(y, 0.0, 1e-3, u)       # one communication step (rebased at its end)
    >>> out = m.outputs(1e-3, y, u)          # dofs.DRIVETRAIN_OUTPUTS order

State (dofs.py): the base's [q, qdot, Phi] plus the frame speed Omega and the energy integrals W_port, E_diss,
W_ball.  ``rebase`` moves Omega to the input terminal's absolute speed (absolute angles and speeds unchanged);
``advance`` rebases at its end, so the frame follows the input terminal at each communication point.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from . import kernel
from .dofs import (DRIVETRAIN_INPUT_NAMES, DRIVETRAIN_OUTPUT_NAMES, DRIVETRAIN_OUTPUTS, N_DOF,
                   N_STATE, N_STATE_DRIVETRAIN, OMEGA, PHI, RS_TW, RS_W, TH1, TH2, TH_D, TH_L, U_RHO1, U_RHO2,
                   U_T_AERO)
from .layout import ROTOR_SIDE_NAMES, pack_rotor_side
from .integrators import GEAR_STAGE_DRIVETRAIN
from .model import GearStage, IntegrationError, Modes, SolverSettings, StaticState, stiffness_damping  # noqa: F401  (IntegrationError: raised through base.integrate)
from .params import Parameters, check_spec, check_value, load_table

from .units import RPM

# the variant's own values and defaults (T_load, n_0, input.J): their rules are data (variant_parameters.csv,
# read by the same code as every table), the one source of the library's and the FMU's defaults.  T_load's
# default is derived: the load that balances T_in (T_in / i), for the reference T_in in the table and for the
# T_in of a run wherever T_load is not given (GearStageDrivetrain.inputs; the FMU at exitInitializationMode)
VARIANT_CSV = "variant_parameters.csv"
# the parameters.csv rows whose default the variant replaces (their rule stays rules.csv's)
OVERRIDDEN = ("input.J",)


def _variant_spec() -> dict:
    import dataclasses
    specs = {s.name: s for s in load_table(VARIANT_CSV)}
    T_load = specs["T_load"]
    p = Parameters()
    specs["T_load"] = dataclasses.replace(T_load, default=float(p["T_in"]) / p.ratio)
    return specs


SPEC = _variant_spec()
N_0 = float(SPEC["n_0"].default)                      # [rpm] the input terminal's speed at the start


def rotor_side(values=None) -> dict:
    """The rotor side's values (layout.ROTOR_SIDE_NAMES: rotor.inside, rotor.J, lss.k, lss.c, upstream.ratio,
    upstream.eta), variant_parameters.csv's defaults then ``values``, each checked by its rule
    (ParameterError naming the value and its range)."""
    rs = {n: SPEC[n].default for n in ROTOR_SIDE_NAMES}
    for n, v in dict(values or {}).items():
        if n not in rs:
            raise KeyError(f"{n!r} is not a rotor-side value ({', '.join(ROTOR_SIDE_NAMES)})")
        rs[n] = v
    return {n: check_spec(SPEC[n], rs[n], table=SPEC) for n in ROTOR_SIDE_NAMES}


def parameters(values=None, **kw) -> Parameters:
    """The variant's parameters: parameters.csv's defaults with the variant's own (input.J = 73 kg.m2),
    then ``values``.  A ``Parameters`` object is taken as it is (it already holds every value)."""
    if isinstance(values, Parameters) and not kw:
        return values
    base = {n: SPEC[n].default for n in OVERRIDDEN}
    return Parameters({**base, **dict(values or {}), **kw})


def _n0(n_0) -> float:
    return N_0 if n_0 is None else float(n_0)


def check_drivetrain_inputs(u) -> None:
    """Validate [T_in, T_load, rho_1, rho_2, T_aero] by their rules (rules.csv, variant_parameters.csv)."""
    u = np.asarray(u, dtype=float)
    if u.shape != (len(DRIVETRAIN_INPUT_NAMES),):
        raise ValueError(f"drivetrain inputs are {DRIVETRAIN_INPUT_NAMES}, got {u.shape[0]} values")
    for k, name in ((0, "T_in"), (2, "rho_1"), (3, "rho_2")):
        check_value(name, float(u[k]))
    check_spec(SPEC["T_load"], float(u[1]))
    check_spec(SPEC["T_aero"], float(u[U_T_AERO]))


class GearStageDrivetrain:
    """The 22-DOF gear stage as a free torsional element (drivetrain variant) with its solver."""

    MODEL = GEAR_STAGE_DRIVETRAIN
    INPUT_NAMES = DRIVETRAIN_INPUT_NAMES
    OUTPUTS = DRIVETRAIN_OUTPUTS
    OUTPUT_NAMES = DRIVETRAIN_OUTPUT_NAMES
    N_STATE = N_STATE_DRIVETRAIN

    def __init__(self, params: Parameters | dict | None = None, solver: SolverSettings | None = None,
                 rotor_side: dict | None = None):
        """``params``: a ``Parameters`` taken as it is, or a dict of values over the variant's defaults
        (``parameters``: input.J = 73 kg.m2, the FMU's default too); ``rotor_side``: the rotor side's values
        (:func:`rotor_side`; rotor.inside = 1 puts the rotor's inertia, the low-speed shaft and the upstream
        stages in the model, T_aero then drives it and T_in is the shaft's torque)."""
        self.base = GearStage(parameters(params), solver)
        self.params = self.base.params
        self.solver = self.base.solver
        self.rotor_side = globals()["rotor_side"](rotor_side)
        self.inside = self.rotor_side["rotor.inside"] == 1
        self.P = self.base.P                 # the same packed parameters as the base (T_r is not read) ...
        pack_rotor_side(self.P, self.rotor_side)     # ... with the rotor side's slots (the base reads none)
        self.ratio = float(self.params.ratio)
        self._static: dict[tuple, StaticState] = {}

    # ---- inputs --------------------------------------------------------------------------------
    def inputs(self, T_in: float | None = None, T_load: float | None = None, rho_1: float | None = None,
               rho_2: float | None = None, T_aero: float | None = None) -> np.ndarray:
        """u = [T_in, T_load, rho_1, rho_2, T_aero]; defaults: T_in and rho from the parameters, T_load = T_in/i,
        T_aero = T_in upstream.ratio / upstream.eta (the aerodynamic torque that balances T_in)."""
        T_in = float(self.params["T_in"]) if T_in is None else float(T_in)
        T_load = T_in / self.ratio if T_load is None else float(T_load)
        rho_1 = float(self.params["rho_1"]) if rho_1 is None else float(rho_1)
        rho_2 = float(self.params["rho_2"]) if rho_2 is None else float(rho_2)
        T_aero = self.balancing_T_aero(T_in) if T_aero is None else float(T_aero)
        return np.array([T_in, T_load, rho_1, rho_2, T_aero])

    def balancing_T_aero(self, T_in: float) -> float:
        """The aerodynamic torque that balances the stage's input torque T_in through the upstream stages."""
        rs = self.rotor_side
        return float(T_in) * rs["upstream.ratio"] / rs["upstream.eta"]

    @property
    def J_tot(self) -> float:
        """Inertia of the chain's rigid-body mode referred to the input: J_d + J1 + i^2 (J2 + J_l)."""
        p, i = self.params, self.ratio
        return p["input.J"] + p["gear1.J"] + i * i * (p["gear2.J"] + p["load.J"])

    # ---- start ---------------------------------------------------------------------------------
    def static_equilibrium(self, T_in: float, n_0: float | None = None) -> StaticState:
        """The base model's static equilibrium at T_in (theta_d pinned, the output terminal loaded by T_in/i,
        rho = 0, mean loads only), cached per (T_in, n_0)."""
        n_0 = _n0(n_0)
        key = (float(T_in), n_0)
        if key not in self._static:
            ub = self.base.inputs(T_in=float(T_in), n_in=float(n_0), rho_1=0.0, rho_2=0.0)
            self._static[key] = self.base.static_equilibrium(ub)
        return self._static[key]

    def start(self, n_0: float | None, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Initial state: the base static equilibrium at u's T_in (theta as there: theta_d = 0), the chain
        turning at n_0 [rpm] (Omega), theta' = 0, energy states 0.  The frame angle Phi = -theta_1 puts gear 1's
        absolute angle at 0, so the balls of bearings 1-2 sit where the base's static state has them (the
        base places them by the nominal angle, 0 at the start); those of bearings 3-4 follow gear 2's absolute
        angle, i Phi + theta_2 = theta_2 - i theta_1 (the static twist of the mesh and the driven shaft's
        supports, -6 mrad at the reference state)."""
        u = np.asarray(u, dtype=float)
        check_drivetrain_inputs(u)
        st = self.static_equilibrium(u[0], n_0)
        y = np.zeros(N_STATE_DRIVETRAIN)
        y[:N_STATE] = st.y
        y[PHI] = -st.y[TH1]
        y[OMEGA] = _n0(n_0) * RPM
        if self.inside:
            # the rotor side at rest relative to the stage: the rotor at n_0 / ratio_up, the shaft twisted to
            # carry u's T_in through the upstream stages (T_s = T_in ratio_up / eta)
            rs = self.rotor_side
            y[RS_W] = y[OMEGA] / rs["upstream.ratio"]
            y[RS_TW] = float(u[0]) * rs["upstream.ratio"] / (rs["upstream.eta"] * rs["lss.k"])
        return y

    # ---- pure functions ------------------------------------------------------------------------
    def rhs(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        return kernel.rhs_drivetrain(float(t), y, self.P, np.asarray(u, dtype=float))

    def outputs(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs in the order of dofs.DRIVETRAIN_OUTPUTS (no direct feedthrough from u except through the
        state's history: the outputs read only the state)."""
        return kernel.outputs_drivetrain(float(t), y, self.P, np.asarray(u, dtype=float))

    def rebase(self, y: np.ndarray) -> np.ndarray:
        """A copy of y with the frame speed moved to the input terminal's absolute speed."""
        y = np.array(y, dtype=float)
        kernel.rebase(y, self.ratio)
        return y

    def absolute_speeds(self, y: np.ndarray) -> np.ndarray:
        """[input, gear 1, gear 2, output] absolute speeds [rad/s]."""
        i = self.ratio
        v = y[N_DOF:2 * N_DOF]
        return np.array([y[OMEGA] + v[TH_D], y[OMEGA] + v[TH1], i * y[OMEGA] + v[TH2], i * y[OMEGA] + v[TH_L]])

    def energy(self, t: float, y: np.ndarray, u: np.ndarray) -> float:
        """Mechanical energy (kinetic with absolute speeds, elastic, Hertz, gravity): reference.py."""
        from .reference import energy_drivetrain_ref
        return energy_drivetrain_ref(self.params, t, y, u)

    def frequencies(self, n: float | None = None) -> dict[str, float]:
        """Excitation frequencies at input speed n [rpm] (as the base)."""
        return self.params.frequencies(n)

    # ---- stepping ------------------------------------------------------------------------------
    @property
    def h_next(self) -> float:
        """DP5's step memory (the base's: one stepping call for both models)."""
        return self.base.h_next

    @h_next.setter
    def h_next(self, h: float) -> None:
        self.base.h_next = h

    def base_inputs(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The base model's input vector [T_in, n_in, rho_1, rho_2] at the input terminal's current speed
        (what the base's step rule and stability limit read)."""
        n = (y[OMEGA] + y[N_DOF + TH_D]) / RPM
        return np.array([u[0], max(n, 0.0), u[2], u[3]])

    def step_size(self, y: np.ndarray, u: np.ndarray) -> float:
        """The RK4 internal step: solver.h when positive, else the base's automatic step at the current
        speed of the input terminal (GearStage.step_size)."""
        return self.base.step_size(self.base_inputs(y, u))

    def check_step(self, u: np.ndarray | None = None, n_0: float | None = None) -> float:
        """exitInitializationMode's check (GearStage.check_step) at the static state of the start."""
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        return self.base.check_step(self.static_equilibrium(float(u[0]), n_0))

    def new_statistics(self) -> np.ndarray:
        return self.base.new_statistics()

    def initial_statistics(self, y: np.ndarray, u: np.ndarray, t: float = 0.0,
                           stats: np.ndarray | None = None) -> np.ndarray:
        return self.base.initial_statistics(y, np.asarray(u, dtype=float), t, stats, model=GEAR_STAGE_DRIVETRAIN)

    # ---- stepping ------------------------------------------------------------------------------
    def integrate(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray,
                  stats: np.ndarray | None = None) -> np.ndarray:
        """Integrate from t to exactly t_end with the configured method, inputs held, WITHOUT rebasing: the
        base's one stepping call (guards, statistics, ramp) with this model's id."""
        u = np.asarray(u, dtype=float)
        return self.base.integrate(GEAR_STAGE_DRIVETRAIN, y, t, t_end, u, stats, self.step_size(y, u))

    def advance(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray,
                stats: np.ndarray | None = None) -> np.ndarray:
        """One communication step: integrate from t to exactly t_end (inputs held), then rebase at t_end."""
        ynew = self.integrate(y, t, t_end, u, stats)
        kernel.rebase(ynew, self.ratio)
        return ynew

    def communication_step(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray, out: np.ndarray,
                           stats: np.ndarray, life: np.ndarray | None = None) -> bool:
        """One communication step IN PLACE, as the FMU's doStep: ``advance`` (rebased at t_end), the outputs
        at t_end (kernel.outputs_drivetrain_into order) into out and the interval statistics into stats, in
        one compiled call for RK4 (GearStage.communication_step).  Raises IntegrationError, writing nothing,
        when the step fails."""
        if self.base.solver.h <= 0.0 and self.base._h_stab is None:
            self.base.step_cap(self.base_inputs(y, u))
        return self.base.communication_step(y, t, t_end, u, out, stats, GEAR_STAGE_DRIVETRAIN, life)

    def simulate(self, t_end: float, dt_out: float = 1e-4, u: np.ndarray | None = None, u_of_t=None,
                 n_0: float | None = None, frame_every: float | None = None, y0: np.ndarray | None = None,
                 t0: float = 0.0):
        """Run from ``start(n_0, u)`` (or y0), inputs u held or ``u_of_t(t)`` sampled at the start of each
        output interval (held over it, as a master would), outputs at every dt_out (the interval-mean speeds
        over each output interval, as the FMU's over each communication step).  The frame is rebased
        every ``frame_every`` seconds (None: at every output point; math.inf: never)."""
        from .results import Result
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        u0 = np.asarray(u_of_t(t0), dtype=float) if u_of_t is not None else u
        check_drivetrain_inputs(u0)
        y = self.start(n_0, u0, t0) if y0 is None else np.array(y0, dtype=float)
        n = int(round((t_end - t0) / dt_out))
        times = t0 + dt_out * np.arange(n + 1)
        out = np.empty((n + 1, len(DRIVETRAIN_OUTPUT_NAMES)))
        f, fb = np.empty(N_DOF), np.empty(12)
        kernel.outputs_drivetrain_into(times[0], y, self.P, u0, out[0], f, fb)
        every = dt_out if frame_every is None else float(frame_every)
        next_rebase = t0 + every
        uk = u0
        for k in range(n):
            uk = np.asarray(u_of_t(times[k]), dtype=float) if u_of_t is not None else u
            phi0 = kernel.terminal_angle_in(y), kernel.terminal_angle_out(y, self.ratio)
            y = self.integrate(y, times[k], times[k + 1], uk)
            if times[k + 1] >= next_rebase - 1e-9 * dt_out:
                kernel.rebase(y, self.ratio)
                while next_rebase <= times[k + 1] + 1e-9 * dt_out:
                    next_rebase += every
            kernel.outputs_drivetrain_into(times[k + 1], y, self.P, uk, out[k + 1], f, fb)
            kernel.interval_means_into(phi0[0], phi0[1], y, times[k + 1] - times[k], self.ratio, out[k + 1])
        return Result(times, out, DRIVETRAIN_OUTPUT_NAMES, self.params, u, y_final=y)

    # ---- linearisation --------------------------------------------------------------------------
    def linearize(self, n_0: float | None = None, u: np.ndarray | None = None, y: np.ndarray | None = None) -> Modes:
        """Natural frequencies and mode shapes of the variant at its start state (or y): K = -df/dq
        (symmetric part), C = -df/dqdot of the variant's own generalised forces (excitation phases following
        the absolute angles, mean loads: T_r = e_r = 0, rho = 0), M its mass matrix; eigh(K, M).  The chain
        is free at both ends, as in the base (one zero frequency)."""
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        us = u.copy()
        us[U_RHO1] = us[U_RHO2] = 0.0
        y0 = self.start(n_0, us) if y is None else np.array(y, dtype=float)
        K, C = stiffness_damping(kernel.DRIVETRAIN, y0, self.base.P_static, us)
        from .reference import mass_matrix
        M = mass_matrix(self.params, y0, us, variant=True)
        lam, V = scipy.linalg.eigh(0.5 * (K + K.T), M)
        return Modes(np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi), V, K, M, C)
