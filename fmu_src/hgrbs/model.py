"""The gear stage model: parameters -> packed arrays, static equilibrium, linearisation, stepping.

    >>> m = GearStage()                    # reference parameters, RK4 at the default step
    >>> st = m.static_equilibrium()        # y0 at t = 0
    >>> y = m.advance(st.y, 0.0, 1e-3)     # the primitive the FMU calls
    >>> res = m.simulate(2.0, 1e-4)        # a library run: Result with plots (results.py)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize

from . import kernel, statics
from .dofs import (DOF_NAMES, INPUT_NAMES, N_DOF, N_STATE, OUTPUT_NAMES, PHI, TH_D, U_RHO1, U_RHO2)
from .integrators import GEAR_STAGE, GEAR_STAGE_DRIVETRAIN, dp5_run, model_check, rk4_record, rk4_run
from .layout import P_RATIO, pack
from .params import DEFAULT_H, N_MAX, SETTING, SOLVER_METHODS, ParameterError, Parameters, check_value
from . import statistics as _st
from .statistics import N_STAT

# DEFAULT_H (0 s, rules.csv solver.h): the automatic step (GearStage.step_size); RK4 is stable below
# ~9.4e-5 s here (fastest mode 4.7 kHz, MODEL.md), GearStage.stability_limit computes it
METHODS = SOLVER_METHODS          # ("RK4", "DP5"), rules.csv solver.method

# ---- the automatic step (solver.h = 0): its constants and rule live with the integrators (the compiled
# communication step applies the rule too); named here as well, where the stability check uses them
from .integrators import (AUTO_MARGIN, H_GRID, RK4_STABILITY, STABILITY_MARGIN, STEPS_PER_MESH_MODE,  # noqa: E402,F401
                          STEPS_PER_MESH_PERIOD, auto_step, rk4_communication_step, rk4_communication_step_life)


class IntegrationError(RuntimeError):
    """The integration could not go on: the state stopped being finite or left its physical bounds
    (statistics.MAX_DISPLACEMENT, MAX_CONTACT_DEFLECTION), or DP5's step collapsed / was rejected too often.
    The message names the bound, the variable, its value and the time; the step is not taken (``advance``
    returns nothing half-done: the caller keeps its state)."""

    def __init__(self, message, status=None, time=None, variable=None, value=None):
        super().__init__(message)
        self.status, self.time, self.variable, self.value = status, time, variable, value


def _state_name(i: int) -> str:
    if 0 <= i < N_DOF:
        return DOF_NAMES[i]
    if N_DOF <= i < 2 * N_DOF:
        return DOF_NAMES[i - N_DOF] + " velocity"
    return "Phi (input-shaft phase)" if i == PHI else f"state[{i}]"


# what to look at when a step fails, most likely first (a static overload is refused at initialization,
# GearStage.check_static): the stage alone / the drivetrain variant, whose input terminal a host couples
CAUSES = {
    GEAR_STAGE: "likely causes, in order: the step (solver.h: 0 picks it from the stability limit), then the "
                "inputs (a T_in or n_in beyond what the stage carries, or jumping between steps)",
    GEAR_STAGE_DRIVETRAIN: "likely causes, in order: the host's coupling at the input terminal (a shaft damper fed a "
                           "lagging or just-read n_in with a small input.J: see docs/coupling.md for the stable "
                           "recipes and the input.J limits per communication step), then the step (solver.h, and "
                           "the host's communication step), then the inputs (T_in, T_load beyond what the stage "
                           "carries)",
}


def _failure(status, t0, t_end, tf, i, v, method, model=GEAR_STAGE) -> IntegrationError:
    keep = f"the step from t = {t0:.9g} s to {t_end:.9g} s is not taken (state and outputs keep t = {t0:.9g} s)"
    if status == _st.NOT_FINITE:
        name = _state_name(i)
        msg = f"{method}: {name} = {v!r} stopped being finite at t = {tf:.9g} s"
    elif status == _st.DISPLACEMENT_BOUND:
        name = _state_name(i)
        msg = (f"{method}: {name} = {v:.6g} m at t = {tf:.9g} s is beyond the bound MAX_DISPLACEMENT = "
               f"{_st.MAX_DISPLACEMENT:g} m (|q| of a translational DOF): the integration diverges")
    elif status == _st.BALL_LOAD_BOUND:
        name = f"bearing{i + 1}.Q_max"
        msg = (f"{method}: a ball of bearing{i + 1} is deflected by {v:.6g} m at t = {tf:.9g} s, beyond the "
               f"bound MAX_CONTACT_DEFLECTION = {_st.MAX_CONTACT_DEFLECTION:g} m ({name}): the integration "
               "diverges")
    elif status == _st.STEP_COLLAPSED:
        name = "solver.h"
        msg = f"{method}: the step size collapsed to {v:.3g} s at t = {tf:.9g} s"
    elif status == _st.TOO_MANY_STEPS:
        name = "solver.rtol"
        msg = (f"{method}: gave up at t = {tf:.9g} s after {v:.0f} rejected steps in a row or steps in one "
               "call (check solver.rtol/atol)")
    else:
        name, msg = None, f"{method}: unknown failure {status} at t = {tf:.9g} s"
    return IntegrationError(f"{msg}; {keep}; {CAUSES[model]}", status, tf, name, v)


@dataclass
class SolverSettings:
    """The solver settings; defaults and valid ranges are the ``solver.*`` rows of rules.csv."""
    method: str = SETTING["solver.method"].default
    h: float = DEFAULT_H                             # RK4 step; DP5 first step guess
    rtol: float = SETTING["solver.rtol"].default
    atol: float = SETTING["solver.atol"].default
    hmax: float = SETTING["solver.hmax"].default     # DP5 largest step
    ramp: float = SETTING["solver.ramp"].default     # clean start: excitations ramped in over this time [s]

    # derived view of the numeric rules (read by the FMU slave's variable table)
    RULES = {k: SETTING[f"solver.{k}"].rule for k in ("h", "rtol", "atol", "hmax", "ramp")}

    def __post_init__(self):
        for k in ("method", "h", "rtol", "atol", "hmax", "ramp"):
            setattr(self, k, check_value(f"solver.{k}", getattr(self, k)))


@dataclass
class StaticState:
    y: np.ndarray            # full state vector (velocities 0, phase 0)
    residual: float          # max |generalised force| [N or N.m] over all 22 equations
    iterations: int
    P: np.ndarray = field(repr=False, default=None)
    u: np.ndarray = field(repr=False, default=None)


@dataclass
class Modes:
    frequencies: np.ndarray  # [Hz], ascending
    shapes: np.ndarray       # columns: mass-normalised mode shapes over DOF_NAMES
    K: np.ndarray
    M: np.ndarray
    C: np.ndarray

    def damped(self) -> tuple[np.ndarray, np.ndarray]:
        """Damped natural frequencies [Hz] and damping ratios of the state-space eigenproblem of
        (M, C, K_sym), one per undamped mode (matched by frequency), in the order of ``frequencies``."""
        n = self.M.shape[0]
        Minv = np.linalg.inv(self.M)
        Ks = 0.5 * (self.K + self.K.T)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Ks, -Minv @ self.C]])
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 0.0]
        fd = np.zeros(n)
        zeta = np.zeros(n)
        for k, f in enumerate(self.frequencies):
            if f < 1e-3:          # rigid-body mode: no oscillation
                continue
            i = int(np.argmin(np.abs(np.abs(lam) - 2 * math.pi * f)))
            fd[k] = lam[i].imag / (2 * math.pi)
            zeta[k] = -lam[i].real / abs(lam[i])
        return fd, zeta

    def dominant_dofs(self, k: int, n: int = 3) -> list[str]:
        s = np.abs(self.shapes[:, k] * np.sqrt(np.diag(self.M)))
        return [DOF_NAMES[i] for i in np.argsort(s)[::-1][:n]]


def check_inputs(u, n_max: float = N_MAX) -> None:
    """Validate the input vector [T_in, n_in, rho_1, rho_2] (n_in against ``n_max``); raises ParameterError
    naming the input, its value with its unit and the allowed range."""
    context = {"n_max": float(n_max)}
    for name, v in zip(INPUT_NAMES, u):
        check_value(name, float(v), context)


# central-difference steps of the linearisation: 1e-8 rad for the angles, 1e-10 m for the translations, 1e-6 per
# second for every velocity
FD_STEPS_Q = np.array([1e-8 if name.endswith("theta") else 1e-10 for name in DOF_NAMES])
FD_STEPS_V = np.full(N_DOF, 1e-6)


def stiffness_damping(variant: int, y0, P, u):
    """K = -df/dq and C = -df/dqdot at state y0 by central differences of the generalised forces of the
    base (variant kernel.KINEMATIC) or of the drivetrain variant (kernel.DRIVETRAIN): the linearisation of
    both models, compiled (kernel.force_jacobian_fd)."""
    y0 = np.ascontiguousarray(y0, dtype=float)
    u = np.asarray(u, dtype=float)
    return (kernel.force_jacobian_fd(y0, P, u, variant, FD_STEPS_Q, 0),
            kernel.force_jacobian_fd(y0, P, u, variant, FD_STEPS_V, N_DOF))


class GearStage:
    """One stage of the 22-DOF helical gear-rotor-bearing model with its solver."""

    def __init__(self, params: Parameters | None = None, solver: SolverSettings | None = None):
        self.params = params if params is not None else Parameters()
        self.solver = solver if solver is not None else SolverSettings()
        self.P = pack(self.params)
        # the static problem leaves out the torque fluctuation and the transmission error ripple
        self.params_static = self.params.replace({"torque.T_r": 0.0, "mesh.e_r": 0.0})
        self.P_static = pack(self.params_static)
        self.h_next = self.solver.h      # DP5 step memory (part of the solver state; <= 0: automatic first step)
        self.t_start = 0.0               # start of the clean-start ramp (set by static_equilibrium)
        self._h_stab = None              # RK4 stability limit [s] (stability_limit), and its fastest mode [Hz]
        self._f_max = None
        self._f_mesh_mode = None
        self._sbuf = np.empty(N_STAT)    # communication_step's statistics scratch (written only on success)
        self._life_pack = None           # life_online.pack_life of params, built on first use (life_pack)

    # ---- inputs and pure functions -------------------------------------------------------------
    def inputs(self, **override) -> np.ndarray:
        """Input vector u from the parameters' start values; keywords override (e.g. n_in=700)."""
        vals = {n: float(self.params[n]) for n in INPUT_NAMES}
        vals.update(override)
        return np.array([vals[n] for n in INPUT_NAMES], dtype=float)

    def rhs(self, t: float, y: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        return kernel.rhs(float(t), y, self.P, self.inputs() if u is None else u)

    def outputs(self, t: float, y: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        return kernel.outputs(float(t), y, self.P, self.inputs() if u is None else u)

    def frequencies(self, n_in: float | None = None) -> dict[str, float]:
        return self.params.frequencies(n_in)

    # ---- static equilibrium -------------------------------------------------------------------
    def static_equilibrium(self, u: np.ndarray | None = None, t: float = 0.0, tol: float = 1e-7,
                           maxiter: int = 50) -> StaticState:
        """Equilibrium of the mean loads (T_in, gravity, e_0), with input.theta pinned to 0, zero
        velocities and every phase 0: the potential energy minimised from rest by Levenberg-damped Newton
        steps (statics.py, compiled; the bearings start out of contact, so the force Jacobian is singular
        there), then Newton on the forces to a residual below ``tol``; scipy's trust region is the fallback."""
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        self.t_start = float(t)
        us = u.copy()
        us[U_RHO1] = us[U_RHO2] = 0.0
        P = self.P_static
        free = np.array([i for i in range(N_DOF) if i != TH_D])
        scale = np.array([1e-2 if DOF_NAMES[i].endswith("theta") else 1e-4 for i in free])
        fscale = 1e4

        def state(x):
            y = np.zeros(N_STATE)
            y[free] = x * scale
            return y

        def resid(x):
            return kernel.generalized_forces(t, state(x), P, us)[free] / fscale

        steps = np.zeros(N_DOF)
        steps[free] = 1e-5 * scale            # central differences of 1e-5 in x (forces are C1: Hertz delta^1.5)
        steps[TH_D] = 1.0                     # (pinned: its column is not used)

        def jac(x):   # d resid / dx, compiled (kernel.force_jacobian_fd)
            K = kernel.force_jacobian_fd(state(x), P, us, kernel.KINEMATIC, steps, 0)
            return -K[np.ix_(free, free)] * (scale / fscale)[None, :]

        # The static state minimises the total potential energy, which is convex here (springs, mesh,
        # Hertz contacts of convex gap functions, linear gravity and torque work).  A trust region on the
        # energy is used rather than a least-squares root: at rest every bearing is out of contact, the
        # structure floats, and the force residual has no gradient along that free translation.
        from .reference import energy_ref
        p_static = self.params_static

        def energy(x):
            return energy_ref(p_static, t, state(x), us) / fscale

        def grad(x):
            return -resid(x) * scale

        def hess(x):
            H = -jac(x) * scale[:, None]
            return 0.5 * (H + H.T)

        def newton(x):
            """Newton on the force residual to ``tol``: (x, iterations), x None when it does not converge."""
            for k in range(maxiter):
                r = resid(x)
                if np.max(np.abs(r)) * fscale < tol:
                    return x, k
                try:
                    x = x - np.linalg.solve(jac(x), r)
                except np.linalg.LinAlgError:
                    return None, k
                if not np.all(np.isfinite(x)):
                    return None, k
            return None, maxiter

        # First the compiled damped-Newton minimisation of the energy (statics.py, well under 1 ms) to a
        # gradient of 1e-6 (the Hertz contacts settled), Newton on the forces from there.  Should either not
        # converge: scipy's trust region on the energy from rest, to 1e-6 and then, if Newton still does not
        # converge, to 1e-10 (the former path, ~5 ms).
        x, it, ok = statics.minimise_static_energy(np.zeros(free.size), free, scale, fscale, float(t), P, us,
                                                   steps, 1e-6, 200)
        if ok and np.all(np.isfinite(x)):
            xn, k = newton(x)
            if xn is not None:
                y = state(xn)
                res = float(np.max(np.abs(kernel.generalized_forces(t, y, P, us))))
                return StaticState(y=y, residual=res, iterations=it + k, P=P, u=us)
        x, it = np.zeros(free.size), 0
        for gtol in (1e-6, 1e-10):
            sol = scipy.optimize.minimize(energy, x, jac=grad, hess=hess, method="trust-exact",
                                          options={"initial_trust_radius": 0.5, "gtol": gtol, "maxiter": 500})
            x = sol.x
            it += int(sol.nit)
            xn, k = newton(x)
            it += k
            if xn is not None:
                x = xn
                break
        y = state(x)
        res = float(np.max(np.abs(kernel.generalized_forces(t, y, P, us))))
        return StaticState(y=y, residual=res, iterations=it, P=P, u=us)

    def static_outputs(self, static: StaticState) -> np.ndarray:
        """Outputs of the static problem (mean loads only) at its equilibrium."""
        return kernel.outputs(0.0, static.y, static.P, static.u)

    # ---- linearisation --------------------------------------------------------------------------
    def linearize(self, static: StaticState | None = None) -> Modes:
        """Natural frequencies and mode shapes at the static state (cage angles as at that state):
        K = -df/dq (symmetric part), C = -df/dqdot, M the mass matrix; eigh(K, M)."""
        st = static if static is not None else self.static_equilibrium()
        P, u, y0 = st.P, st.u, st.y
        K, C = stiffness_damping(kernel.KINEMATIC, y0, P, u)
        from .reference import mass_matrix
        M = mass_matrix(self.params, y0, u)
        Ks = 0.5 * (K + K.T)
        lam, V = scipy.linalg.eigh(Ks, M)
        freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
        return Modes(freqs, V, K, M, C)

    # ---- the step: stability limit, check, automatic step ----------------------------------------------
    def stability_limit(self, static: StaticState | None = None) -> float:
        """RK4's stability limit h_stab = RK4_STABILITY / omega_max [s], omega_max the largest natural
        angular frequency of the linearisation at the static state (computed when None).  It moves with the
        parameters (mesh.k, the bearings' contact stiffness at the static load, ...).  Kept for step_size."""
        st = static if static is not None else self.static_equilibrium()
        modes = self.linearize(st)
        f_max = float(np.max(modes.frequencies))
        self._f_max = f_max
        self._h_stab = RK4_STABILITY / (2 * math.pi * f_max)
        # the mesh mode: the largest share of the mesh's strain energy k_m (g phi)^2 in phi^T K phi
        g = kernel.mesh_deflection_gradient(st.y, st.P, st.u, 1e-8)
        V = modes.shapes
        lam = (2 * math.pi * modes.frequencies) ** 2
        share = np.where(lam > 0, self.params["mesh.k"] * (g @ V) ** 2 / np.where(lam > 0, lam, 1.0), 0.0)
        self._f_mesh_mode = float(modes.frequencies[int(np.argmax(share))])
        return self._h_stab

    def check_static(self, static: StaticState) -> None:
        """Refuse a static state outside the divergence guard's bounds (statistics.MAX_DISPLACEMENT of every
        translational DOF, MAX_CONTACT_DEFLECTION of every ball): a static overload, which the first step
        would otherwise report as a diverging integration.  A ParameterError naming T_in, its value, the
        bound and how far the reference T_in lies."""
        y = static.y
        status, i, v = model_check(GEAR_STAGE, y)
        what = None
        if status == _st.NOT_FINITE:
            what = f"{_state_name(i)} is not finite"
        elif status == _st.DISPLACEMENT_BOUND:
            what = (f"{_state_name(i)} at {v * 1e3:.4g} mm, beyond MAX_DISPLACEMENT = "
                    f"{_st.MAX_DISPLACEMENT * 1e3:g} mm")
        else:
            st = self.initial_statistics(y, static.u, 0.0)
            for j in range(4):
                q = st[_st.STAT[f"bearing{j + 1}.Q_max"]]
                d = (q / self.params[f"bearing{j + 1}.K_c"]) ** (2.0 / 3.0)
                if d > _st.MAX_CONTACT_DEFLECTION:
                    what = (f"a ball of bearing{j + 1} deflected by {d * 1e3:.4g} mm (Q = {q:.4g} N), beyond "
                            f"MAX_CONTACT_DEFLECTION = {_st.MAX_CONTACT_DEFLECTION * 1e3:g} mm")
                    break
        if what is not None:
            T_in, T_ref = float(static.u[0]), float(Parameters()["T_in"])
            raise ParameterError("T_in", T_in, "a load whose static state stays inside the divergence guard's "
                                 "bounds", "a static overload", unit="N.m", causality="input",
                                 note=f"(its static state puts {what}; T_in is {T_in / T_ref:.3g}x the reference "
                                      f"{T_ref:.6g} N.m)")

    def check_step(self, static: StaticState | None = None) -> float:
        """The check for exitInitializationMode: refuses a static overload (``check_static``), computes the
        stability limit (``stability_limit``) and, for RK4 with a fixed step, refuses a ``solver.h`` above
        STABILITY_MARGIN * h_stab with a ParameterError naming solver.h, its value and the limit.  Returns
        h_stab."""
        static = static if static is not None else self.static_equilibrium()
        self.check_static(static)
        hs = self.stability_limit(static)
        h = self.solver.h
        if self.solver.method == "RK4" and h > STABILITY_MARGIN * hs:
            raise ParameterError("solver.h", h, f"0 (automatic step) or (0, {STABILITY_MARGIN * hs:.4g}]",
                                 "above the RK4 stability limit", unit="s",
                                 note=f"({STABILITY_MARGIN:g} h_stab, h_stab = {RK4_STABILITY}/omega_max = "
                                      f"{hs:.4g} s: fastest mode {self._f_max:.0f} Hz at the static state of "
                                      "these parameters)")
        return hs

    def step_size(self, u: np.ndarray | None = None) -> float:
        """The RK4 internal step for inputs u: solver.h when positive, else the automatic step
        h = H_GRID / k, the largest such value <= min(AUTO_MARGIN h_stab, T_mesh / STEPS_PER_MESH_PERIOD,
        1 / (f_mm STEPS_PER_MESH_MODE)), T_mesh = 60 / (n_in z1) at the current speed, f_mm the mesh mode
        (h_stab and f_mm from the static state of u if not yet known)."""
        h = self.solver.h
        if h > 0.0:
            return h
        u = self.inputs() if u is None else u
        return auto_step(self.step_cap(u), float(u[1]), float(self.params["gear1.teeth"]))

    def step_cap(self, u: np.ndarray | None = None) -> float:
        """The automatic step's speed-independent bound min(AUTO_MARGIN h_stab, 1 / (f_mm STEPS_PER_MESH_MODE))
        [s] (h_stab and f_mm from the static state of u if not yet known)."""
        if self._h_stab is None:
            u = self.inputs() if u is None else u
            self.stability_limit(self.static_equilibrium(u, t=self.t_start))
        return min(AUTO_MARGIN * self._h_stab, 1.0 / (self._f_mesh_mode * STEPS_PER_MESH_MODE))

    # ---- stepping -------------------------------------------------------------------------------
    def new_statistics(self) -> np.ndarray:
        """An array for ``advance(..., stats=)``: N_STAT floats in the order of statistics.STATISTICS."""
        return np.zeros(N_STAT)

    def initial_statistics(self, y: np.ndarray, u: np.ndarray | None = None, t: float = 0.0,
                           stats: np.ndarray | None = None, model: int = GEAR_STAGE) -> np.ndarray:
        """The statistics at one instant (initialization mode, a zero-length step): every statistic is the
        value at (t, y) (max = min = the value, rms = |value|).  ``model``: the integrators' model id (the
        drivetrain variant passes its own)."""
        u = self.inputs() if u is None else u
        stats = self.new_statistics() if stats is None else stats
        rk4_run(model, y, float(t), float(t), 1e-4, self.P, u, stats, True, self.t_start, self.solver.ramp,
                _NO_TRACE)
        return stats

    def excitation(self, t: float, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, u) as the right-hand side sees them at time t: with a clean start (solver.ramp > 0) under way,
        copies with e_r, T_r, rho_1, rho_2 scaled by the ramp factor; otherwise self.P and u themselves.  For
        outputs consistent with the ramped run: kernel.outputs_into(t, y, *model.excitation(t, u), ...)."""
        from .integrators import _ramp_factor
        r = _ramp_factor(float(t), self.t_start, self.solver.ramp)
        if r >= 1.0:
            return self.P, u
        P, uu = self.P.copy(), np.array(u, dtype=float)
        kernel.ramp_into(r, self.P, np.asarray(u, dtype=float), P, uu)
        return P, uu

    def advance(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray | None = None,
                stats: np.ndarray | None = None) -> np.ndarray:
        """Integrate from t to exactly t_end with the configured method; inputs u held constant.
        stats: an array of N_STAT (``new_statistics``) filled with the interval statistics of (t, t_end]
        (statistics.STATISTICS order), or None.  Raises IntegrationError (and changes nothing: neither y,
        stats nor the DP5 step memory) when the state stops being finite or leaves its bounds."""
        u = self.inputs() if u is None else u
        return self.integrate(GEAR_STAGE, y, t, t_end, u, stats, self.step_size(u))

    def integrate(self, model: int, y: np.ndarray, t: float, t_end: float, u: np.ndarray,
                  stats: np.ndarray | None, h: float) -> np.ndarray:
        """The one stepping call of the 22-DOF stage models (``model``: an integrators model id, the base or
        the drivetrain variant): RK4 at step h, or DP5 from its step memory; guarded, with the statistics and
        the clean-start ramp.  See ``advance``."""
        s = self.solver
        want = stats is not None
        buf = np.empty(N_STAT) if want else _NO_STATS
        t, t_end = float(t), float(t_end)
        if s.method == "RK4":
            ynew, n, st, tf, i, v, _ = rk4_run(model, y, t, t_end, h, self.P, u, buf, want, self.t_start, s.ramp,
                                               _NO_TRACE)
        else:
            ynew, hn, n, nrej, st, tf, i, v, _ = dp5_run(model, y, t, t_end, self.h_next, s.rtol, s.atol,
                                                         s.hmax, self.P, u, buf, want, self.t_start, s.ramp,
                                                         _NO_TRACE)
            if st == _st.OK:
                self.h_next = hn
        if st != _st.OK:
            raise _failure(st, t, t_end, tf, i, v, s.method, model)
        if want:
            stats[:] = buf
        return ynew

    @property
    def life_pack(self) -> np.ndarray:
        """The packed constants of the online damage sums (life_online.pack_life), built on first use."""
        if self._life_pack is None:
            from .life_online import pack_life
            self._life_pack = pack_life(self.params)
        return self._life_pack

    def communication_step(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray, out: np.ndarray,
                           stats: np.ndarray, model: int = GEAR_STAGE, life: np.ndarray | None = None) -> bool:
        """One communication step IN PLACE, as an FMU's doStep: y <- the state at t_end, out <- the outputs
        at t_end (kernel.outputs_into order, the ramped excitation while a clean start is under way), stats
        <- the interval statistics of (t, t_end].  RK4: one compiled call (integrators.rk4_communication_step,
        the automatic step chosen inside at the speed of the step's start); DP5: ``integrate`` and the
        outputs.  Raises IntegrationError and writes nothing when the step fails.  ``model``: the
        integrators' model id (the drivetrain variant passes its own and is rebased at t_end).  ``life``
        (life_online.N_LACC): the damage sums since the start, carried on at every internal step (RK4 only:
        returns False, leaving them alone, for DP5)."""
        s = self.solver
        if s.method == "RK4":
            t, t_end = float(t), float(t_end)
            cap = self.step_cap(u) if s.h <= 0.0 else 0.0
            if life is None:
                st, tf, i, v, _ = rk4_communication_step(model, y, t, t_end, s.h, cap, self.P, u, out, stats,
                                                         self._sbuf, self.t_start, s.ramp)
            else:
                st, tf, i, v, _ = rk4_communication_step_life(model, y, t, t_end, s.h, cap, self.P, u, out,
                                                              stats, self._sbuf, self.t_start, s.ramp,
                                                              self.life_pack, life)
            if st != _st.OK:
                raise _failure(st, t, t_end, tf, i, v, "RK4", model)
            return True
        ynew = self.integrate(model, y, t, t_end, u, stats, 0.0)
        ratio = self.P[P_RATIO]
        phi0 = (kernel.terminal_angle_in(y), kernel.terminal_angle_out(y, ratio))
        if model == GEAR_STAGE_DRIVETRAIN:
            kernel.rebase(ynew, ratio)
        y[:] = ynew
        P, uu = self.excitation(t_end, u)
        f, fb = np.empty(N_DOF), np.empty(12)
        if model == GEAR_STAGE_DRIVETRAIN:
            kernel.outputs_drivetrain_into(t_end, y, P, uu, out, f, fb)
            kernel.interval_means_into(phi0[0], phi0[1], y, float(t_end) - float(t), ratio, out)
        else:
            kernel.outputs_into(t_end, y, P, uu, out, f, fb)
        return life is None

    def simulate(self, t_end: float, dt_out: float = 1e-4, u: np.ndarray | None = None,
                 y0: np.ndarray | None = None, t0: float = 0.0, progress=None):
        """Run from the static equilibrium (or y0) and record every output at each dt_out."""
        from .results import Result
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        check_inputs(u)
        if y0 is None:
            st = self.static_equilibrium(u, t=t0)
            y = st.y
            if self.solver.h <= 0.0 and self._h_stab is None:
                self.stability_limit(st)
        else:
            y = y0.copy()
        n = int(round((t_end - t0) / dt_out))
        times = t0 + dt_out * np.arange(n + 1)
        out = np.empty((n + 1, len(OUTPUT_NAMES)))
        if self.solver.method == "RK4":
            # compiled through all output points in chunks (a chunk per progress report)
            h = self.step_size(u)
            chunk = max(1, n // 50) if progress is not None else n
            for k0 in range(0, n, chunk):
                k1 = min(n, k0 + chunk)
                y, done, st, tf, i, v = rk4_record(GEAR_STAGE, y, times[k0:k1 + 1], h, self.P, u,
                                                   out[k0:k1 + 1], self.t_start, self.solver.ramp)
                if st != _st.OK:
                    raise _failure(st, times[k0 + done], times[k0 + done + 1], tf, i, v, "RK4")
                if progress is not None:
                    progress(k1, n)
        else:
            f, fb = np.empty(N_DOF), np.empty(12)
            kernel.outputs_into(times[0], y, *self.excitation(times[0], u), out[0], f, fb)
            for k in range(n):
                y = self.advance(y, times[k], times[k + 1], u)
                kernel.outputs_into(times[k + 1], y, *self.excitation(times[k + 1], u), out[k + 1], f, fb)
                if progress is not None:
                    progress(k + 1, n)
        return Result(times, out, OUTPUT_NAMES, self.params, u, y_final=y)


_NO_TRACE = np.empty((0, 1))
_NO_STATS = np.empty(0)
