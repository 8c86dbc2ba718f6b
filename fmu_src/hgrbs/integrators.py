"""Explicit Runge-Kutta integrators as data (Butcher tableaus) and their compiled stepping loops: ONE
fixed-step explicit RK (``erk_fixed_advance``, any tableau; ``rk4_advance`` is it with the RK4 tableau) and
ONE Dormand-Prince 5(4) with error control (``dp5_advance``), for every model of the package.

numba caches no function that takes a jitted function as an argument, so the model is a runtime integer
(``GEAR_STAGE``, ``ROTOR``, ...) that ``model_rhs`` dispatches on; the branch is predicted and costs nothing
next to a right-hand side.  Fixed steps of ``h`` (the last one shortened so that it lands on ``t_end``);
DP5 follows scipy's ``_ivp/rk.py`` conventions (RMS norm of the error scaled by ``atol + rtol * max(|y|,
|y_new|)``, safety factor, bounded growth and shrink).  Neither ever steps past ``t_end``: the FMU's
communication point and a library run's output point are hit exactly.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dofs import N_DOF
from .kernel import outputs_drivetrain_into, outputs_into, rhs_drivetrain_into, rhs_into
from .numerics import JIT, JIT_INLINE
from .rotor import rotor_after_step, rotor_rhs_into

# ---- models ---------------------------------------------------------------------------------------
GEAR_STAGE = 0        # the 22-DOF gear stage (kernel.py): U = [T_in, n_in, rho_1, rho_2], P = layout.pack
ROTOR = 1             # the drivetrain rotor (rotor.py): 5 states, U = [v, T_gen], P = layout.pack_rotor
GEAR_STAGE_DRIVETRAIN = 2   # the gear stage's drivetrain variant (kernel.rhs_drivetrain_into): the same 22 DOFs
#                             plus frame speed and energy states (dofs.N_STATE_DRIVETRAIN), U = [T_in, T_load,
#                             rho_1, rho_2], P = layout.pack; the frame is rebased between calls (kernel.rebase)
MODEL_IDS = (GEAR_STAGE, ROTOR, GEAR_STAGE_DRIVETRAIN)


@njit(**JIT_INLINE)
def model_rhs(model, t, y, P, U, dy, f, fb):
    """dy = fun_model(t, y; P, U); f, fb are the gear stage's scratch (generalised forces, bearing loads)."""
    if model == GEAR_STAGE:
        rhs_into(t, y, P, U, dy, f, fb)
    elif model == ROTOR:
        rotor_rhs_into(t, y, P, U, dy)
    elif model == GEAR_STAGE_DRIVETRAIN:
        rhs_drivetrain_into(t, y, P, U, dy, f, fb)
    else:
        raise ValueError("unknown model id")


@njit(**JIT_INLINE)
def model_after_step(model, y, P):
    """What a model does to its state after each accepted step (the rotor's pitch end stops)."""
    if model == ROTOR:
        rotor_after_step(y, P)


@njit(**JIT_INLINE)
def model_outputs(model, t, y, P, U, out, f, fb):
    if model == GEAR_STAGE:
        outputs_into(t, y, P, U, out, f, fb)
    elif model == GEAR_STAGE_DRIVETRAIN:
        outputs_drivetrain_into(t, y, P, U, out, f, fb)
    else:
        raise ValueError("model has no compiled outputs")


# ---- tableaus --------------------------------------------------------------------------------------
RK4_C = np.array([0.0, 0.5, 0.5, 1.0])
RK4_A = np.array([[0.0, 0.0, 0.0, 0.0],
                  [0.5, 0.0, 0.0, 0.0],
                  [0.0, 0.5, 0.0, 0.0],
                  [0.0, 0.0, 1.0, 0.0]])
RK4_B = np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6])

DP5_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
DP5_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0, 0.0],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0],
])
DP5_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])       # order 5
DP5_BHAT = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])  # 4
DP5_E = DP5_B - DP5_BHAT          # error estimate weights
DP5_ERROR_ORDER = 4

# ---- step-size control constants (as scipy's RK45) ------------------------------------------------
SAFETY = 0.9        # fraction of the optimal step actually taken
MIN_FACTOR = 0.2    # never shrink a step by more than 5x at once
MAX_FACTOR = 10.0   # never grow a step by more than 10x at once
ERR_EXP = -1.0 / (DP5_ERROR_ORDER + 1)
MAX_STEPS = 10_000_000   # per advance call: stops a runaway step-size collapse
H_MIN = 1e-15       # [s] DP5 gives up (ok False) when the step collapses below this
TIME_EPS = 1e-12    # relative tolerance of "landed on t_end" (a step shorter than this is merged)


@njit(**JIT_INLINE)
def _stage_state(y, h, A, K, s, ytmp):
    """ytmp = y + h sum_j A[s, j] K[j], one pass per nonzero entry (zero entries are skipped: RK4 costs one
    pass per stage); returns False, leaving ytmp alone, when the row is zero (the stage is evaluated at y)."""
    n = y.shape[0]
    first = True
    for j in range(s):
        a = A[s, j] * h
        if a != 0.0:
            if first:
                for i in range(n):
                    ytmp[i] = y[i] + a * K[j, i]
                first = False
            else:
                for i in range(n):
                    ytmp[i] += a * K[j, i]
    return not first


@njit(**JIT_INLINE)
def _combine(y, h, B, K, yout):
    """yout = y + h sum_s B[s] K[s], two nonzero weights per pass (RK4: two passes)."""
    n = y.shape[0]
    started = False
    p = -1
    for s in range(B.shape[0]):
        if B[s] == 0.0:
            continue
        if p < 0:
            p = s
            continue
        b1 = B[p] * h
        b2 = B[s] * h
        if started:
            for i in range(n):
                yout[i] += b1 * K[p, i] + b2 * K[s, i]
        else:
            for i in range(n):
                yout[i] = y[i] + (b1 * K[p, i] + b2 * K[s, i])
            started = True
        p = -1
    if p >= 0:
        b1 = B[p] * h
        if started:
            for i in range(n):
                yout[i] += b1 * K[p, i]
        else:
            for i in range(n):
                yout[i] = y[i] + b1 * K[p, i]
            started = True
    if not started:
        for i in range(n):
            yout[i] = y[i]


@njit(**JIT)
def _all_finite(y):
    acc = 0.0
    for i in range(y.shape[0]):
        acc += y[i] * 0.0
    return acc == 0.0     # NaN or Inf anywhere makes acc NaN


@njit(**JIT)
def _scratch(y0, nstages):
    """Working arrays of a stepping loop (allocated once per call, never per step): the state (a copy of
    y0), the next state, the stage derivatives, the stage state and the gear stage's scratch."""
    n = y0.shape[0]
    return y0.copy(), np.empty(n), np.empty((nstages, n)), np.empty(n), np.empty(N_DOF), np.empty(12)


@njit(**JIT)
def _step_count(t0, t_end, h):
    """Steps of h to cover [t0, t_end], the last one shortened; a remainder below TIME_EPS of a step is
    merged into the previous step rather than taken as a step of its own."""
    span = t_end - t0
    return int(math.ceil(span / h - TIME_EPS * (1.0 + span / h))) if span > 0 else 0


@njit(**JIT)
def erk_fixed_advance(model, y0, t0, t_end, h, A, B, C, P, U):
    """Fixed-step explicit RK with tableau (A, B, C) from t0 to exactly t_end (the last step shortened).
    Returns (y, n_steps, ok); ok is False when the state stopped being finite (y is then the last finite
    state)."""
    ns = B.shape[0]
    y, ynew, K, ytmp, f, fb = _scratch(y0, ns)
    nsteps = _step_count(t0, t_end, h)
    for k in range(nsteps):
        t = t0 + k * h
        hk = h if k < nsteps - 1 else t_end - t
        for s in range(ns):
            if _stage_state(y, hk, A, K, s, ytmp):
                model_rhs(model, t + C[s] * hk, ytmp, P, U, K[s], f, fb)
            else:
                model_rhs(model, t + C[s] * hk, y, P, U, K[s], f, fb)
        _combine(y, hk, B, K, ynew)
        model_after_step(model, ynew, P)
        if not _all_finite(ynew):
            return y, k, False
        y, ynew = ynew, y
    return y, nsteps, True


@njit(**JIT)
def rk4_advance(model, y0, t0, t_end, h, P, U):
    """Classic RK4 with fixed step h from t0 to exactly t_end: (y, n_steps, ok).  It is
    ``erk_fixed_advance`` with the RK4 tableau (no second implementation)."""
    return erk_fixed_advance(model, y0, t0, t_end, h, RK4_A, RK4_B, RK4_C, P, U)


@njit(**JIT)
def rk4_record(model, y0, times, h, P, U, out):
    """RK4 through the output times (each interval stepped exactly as ``rk4_advance`` steps it), writing
    the outputs at every time into out[k].  Returns (y_final, n_done, ok): a library run in one call."""
    f = np.empty(N_DOF)
    fb = np.empty(12)
    y = y0.copy()
    model_outputs(model, times[0], y, P, U, out[0], f, fb)
    for k in range(times.shape[0] - 1):
        y, n, ok = rk4_advance(model, y, times[k], times[k + 1], h, P, U)
        if not ok:
            return y, k, False
        model_outputs(model, times[k + 1], y, P, U, out[k + 1], f, fb)
    return y, times.shape[0] - 1, True


@njit(**JIT)
def _rms_error(y, ynew, K, h, rtol, atol, err):
    """RMS over the state of h sum_s E[s] K[s] / (atol + rtol max(|y|, |y_new|)); err is scratch."""
    n = y.shape[0]
    for i in range(n):
        err[i] = 0.0
    for s in range(7):
        e = DP5_E[s] * h
        if e != 0.0:
            for i in range(n):
                err[i] += e * K[s, i]
    acc = 0.0
    for i in range(n):
        r = err[i] / (atol + rtol * max(abs(y[i]), abs(ynew[i])))
        acc += r * r
    return math.sqrt(acc / n)


@njit(**JIT)
def dp5_advance(model, y0, t0, t_end, h0, rtol, atol, hmax, P, U):
    """Dormand-Prince 5(4) with error control from t0 to exactly t_end, first trying step h0.
    Returns (y, h_next, n_accepted, n_rejected, ok)."""
    n = y0.shape[0]
    y, ynew, K, ytmp, f, fb = _scratch(y0, DP5_B.shape[0])
    errv = np.empty(n)
    t = t0
    h = min(h0, hmax)
    nacc = 0
    nrej = 0
    fsal = False
    while t_end - t > TIME_EPS * max(1.0, abs(t_end)):
        if nacc + nrej > MAX_STEPS:
            return y, h, nacc, nrej, False
        hh = min(h, t_end - t)
        last = hh == t_end - t
        if not fsal:
            model_rhs(model, t, y, P, U, K[0], f, fb)
        for s in range(1, 7):
            _stage_state(y, hh, DP5_A, K, s, ytmp)       # every DP5 row past the first is nonzero
            model_rhs(model, t + DP5_C[s] * hh, ytmp, P, U, K[s], f, fb)
        # stage 7 is evaluated at y_new (its A row is B), so ytmp holds y_new
        for i in range(n):
            ynew[i] = ytmp[i]
        model_after_step(model, ynew, P)
        err = _rms_error(y, ynew, K, hh, rtol, atol, errv)
        if err <= 1.0 and _all_finite(ynew):
            fac = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXP)
            t = t_end if last else t + hh
            y, ynew = ynew, y
            for i in range(n):
                K[0, i] = K[6, i]
            fsal = True
            nacc += 1
            # a final step shortened to land on t_end says little about the step the next call can take
            h = min(hmax, max(h, hh * fac)) if (last and hh < h) else min(hmax, hh * fac)
        else:
            if not (err == err) or not _all_finite(ynew):
                fac = MIN_FACTOR
            else:
                fac = max(MIN_FACTOR, SAFETY * err ** ERR_EXP)
            h = hh * fac
            fsal = True
            nrej += 1
            if h < H_MIN:
                return y, h, nacc, nrej, False
    return y, h, nacc, nrej, True
