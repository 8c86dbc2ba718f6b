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

from . import kernel
from .dofs import (DOF_NAMES, INPUT_NAMES, N_DOF, N_STATE, OUTPUT_NAMES, PHI, TH_D, U_RHO1, U_RHO2)
from .integrators import GEAR_STAGE, dp5_advance, rk4_advance, rk4_record
from .layout import pack
from .params import DEFAULT_H, N_MAX, SETTING, SOLVER_METHODS, ParameterError, Parameters, check_value

# DEFAULT_H (2e-5 s, rules.csv solver.h): mesh force and bearing-load p-p within 1 % of h/4 (benchmarks/);
# RK4 is stable below ~9.4e-5 s here (fastest mode 4.7 kHz, MODEL.md)
METHODS = SOLVER_METHODS          # ("RK4", "DP5"), rules.csv solver.method


class IntegrationError(RuntimeError):
    """The state stopped being finite (or DP5 could not meet its tolerance)."""


@dataclass
class SolverSettings:
    """The solver settings; defaults and valid ranges are the ``solver.*`` rows of rules.csv."""
    method: str = SETTING["solver.method"].default
    h: float = DEFAULT_H                             # RK4 step; DP5 first step guess
    rtol: float = SETTING["solver.rtol"].default
    atol: float = SETTING["solver.atol"].default
    hmax: float = SETTING["solver.hmax"].default     # DP5 largest step

    # derived view of the numeric rules (read by the FMU slave's variable table)
    RULES = {k: SETTING[f"solver.{k}"].rule for k in ("h", "rtol", "atol", "hmax")}

    def __post_init__(self):
        for k in ("method", "h", "rtol", "atol", "hmax"):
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


class GearStage:
    """One stage of the 22-DOF helical gear-rotor-bearing model with its solver."""

    def __init__(self, params: Parameters | None = None, solver: SolverSettings | None = None):
        self.params = params if params is not None else Parameters()
        self.solver = solver if solver is not None else SolverSettings()
        self.P = pack(self.params)
        # the static problem leaves out the torque fluctuation and the transmission error ripple
        self.params_static = self.params.replace({"torque.T_r": 0.0, "mesh.e_r": 0.0})
        self.P_static = pack(self.params_static)
        self.h_next = self.solver.h      # DP5 step memory (part of the solver state)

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
        velocities and every phase 0: Levenberg-Marquardt from rest (the bearings start out of contact,
        so the Jacobian is singular there), then Newton to a residual below ``tol``."""
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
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

        def jac(x):   # central differences (forces are C1: Hertz delta^1.5)
            J = np.empty((free.size, free.size))
            for k in range(free.size):
                d = 1e-5
                xp, xm = x.copy(), x.copy()
                xp[k] += d
                xm[k] -= d
                J[:, k] = (resid(xp) - resid(xm)) / (2 * d)
            return J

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

        sol = scipy.optimize.minimize(energy, np.zeros(free.size), jac=grad, hess=hess, method="trust-exact",
                                      options={"initial_trust_radius": 0.5, "gtol": 1e-10, "maxiter": 500})
        x = sol.x
        it = int(sol.nit)
        for _ in range(maxiter):
            r = resid(x)
            if np.max(np.abs(r)) * fscale < tol:
                break
            x = x - np.linalg.solve(jac(x), r)
            it += 1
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
        K = np.empty((N_DOF, N_DOF))
        C = np.empty((N_DOF, N_DOF))
        for k in range(N_DOF):
            for mat, off, d in ((K, 0, 1e-8 if DOF_NAMES[k].endswith("theta") else 1e-10), (C, N_DOF, 1e-6)):
                yp, ym = y0.copy(), y0.copy()
                yp[off + k] += d
                ym[off + k] -= d
                mat[:, k] = -(kernel.generalized_forces(0.0, yp, P, u)
                              - kernel.generalized_forces(0.0, ym, P, u)) / (2 * d)
        from .reference import mass_matrix
        M = mass_matrix(self.params, y0, u)
        Ks = 0.5 * (K + K.T)
        lam, V = scipy.linalg.eigh(Ks, M)
        freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
        return Modes(freqs, V, K, M, C)

    # ---- stepping -------------------------------------------------------------------------------
    def advance(self, y: np.ndarray, t: float, t_end: float, u: np.ndarray | None = None) -> np.ndarray:
        """Integrate from t to exactly t_end with the configured method; inputs u held constant."""
        u = self.inputs() if u is None else u
        s = self.solver
        if s.method == "RK4":
            ynew, n, ok = rk4_advance(GEAR_STAGE, y, float(t), float(t_end), s.h, self.P, u)
        else:
            ynew, h, n, nrej, ok = dp5_advance(GEAR_STAGE, y, float(t), float(t_end), self.h_next, s.rtol, s.atol,
                                               s.hmax, self.P, u)
            if ok:
                self.h_next = h
        if not ok:
            raise IntegrationError(f"state stopped being finite (or the step collapsed) between t = {t:.9g} s "
                                   f"and t = {t_end:.9g} s with {s.method}; check the inputs and solver.h")
        return ynew

    def simulate(self, t_end: float, dt_out: float = 1e-4, u: np.ndarray | None = None,
                 y0: np.ndarray | None = None, t0: float = 0.0, progress=None):
        """Run from the static equilibrium (or y0) and record every output at each dt_out."""
        from .results import Result
        u = self.inputs() if u is None else np.asarray(u, dtype=float)
        check_inputs(u)
        y = self.static_equilibrium(u, t=t0).y if y0 is None else y0.copy()
        n = int(round((t_end - t0) / dt_out))
        times = t0 + dt_out * np.arange(n + 1)
        out = np.empty((n + 1, len(OUTPUT_NAMES)))
        if self.solver.method == "RK4":
            # compiled through all output points in chunks (a chunk per progress report)
            chunk = max(1, n // 50) if progress is not None else n
            for k0 in range(0, n, chunk):
                k1 = min(n, k0 + chunk)
                y, done, ok = rk4_record(GEAR_STAGE, y, times[k0:k1 + 1], self.solver.h, self.P, u, out[k0:k1 + 1])
                if not ok:
                    raise IntegrationError(f"state stopped being finite near t = {times[k0 + done]:.9g} s")
                if progress is not None:
                    progress(k1, n)
        else:
            f, fb = np.empty(N_DOF), np.empty(12)
            kernel.outputs_into(times[0], y, self.P, u, out[0], f, fb)
            for k in range(n):
                y = self.advance(y, times[k], times[k + 1], u)
                kernel.outputs_into(times[k + 1], y, self.P, u, out[k + 1], f, fb)
                if progress is not None:
                    progress(k + 1, n)
        return Result(times, out, OUTPUT_NAMES, self.params, u, y_final=y)
