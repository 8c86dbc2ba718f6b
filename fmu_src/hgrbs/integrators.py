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

from .dofs import N_DOF, OMEGA, TH1, TH2, TH_D, TH_L, U_N_IN
from .kernel import (N_PT, RPM, cage_cs, cage_cs_drivetrain, interval_means_into, outputs_drivetrain_into,
                     outputs_into, ramp_into, rebase, terminal_angle_in, terminal_angle_out, rhs_drivetrain_into, rhs_into, rhs_mesh_into, sample_deflection, sample_point,
                     shaft1_torque, stats_add, stats_finish, stats_reset)
from .layout import B_CAGE, B_OFF, NBP, P_B0, P_RATIO, P_RB1, P_Z1
from .statistics import (BALL_LOAD_BOUND, DISPLACEMENT_BOUND, MAX_CONTACT_DEFLECTION, MAX_DISPLACEMENT,
                         NOT_FINITE, OK, STEP_COLLAPSED, TOO_MANY_STEPS)
from .numerics import JIT, JIT_INLINE
from .turbine.rotor_model import rotor_after_step, rotor_rhs_into   # the one import of the turbine (turbine/rotor_model.py says why)
from .life_online import N_SP, SPARSE_EVERY, fold_sparse, keep_sparse, life_add


# ---- models ---------------------------------------------------------------------------------------
GEAR_STAGE = 0        # the 22-DOF gear stage (kernel.py): U = [T_in, n_in, rho_1, rho_2], P = layout.pack
ROTOR = 1             # the turbine's rotor (turbine/rotor_model.py): 5 states, U = [v, n_in, pitch], P = pack_rotor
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


@njit(**JIT_INLINE)
def model_rhs_mesh(model, t, y, P, U, dy, f, fb):
    """model_rhs that also returns the mesh force F of the evaluation (the statistics' sample).  A 22-DOF
    stage model without its own entry here gets F from its torque balance on gear 1, f[TH1] = T_s1 - F r_b1
    (MODEL.md §5; the variant's too), exact to rounding."""
    if model == GEAR_STAGE:
        return rhs_mesh_into(t, y, P, U, dy, f, fb)
    model_rhs(model, t, y, P, U, dy, f, fb)
    if model == ROTOR:
        raise ValueError("the rotor model has no interval statistics")
    return (shaft1_torque(y, P) - f[TH1]) / P[P_RB1]


@njit(**JIT_INLINE)
def model_cage_cs(model, y, P, cs):
    """cos/sin of ball 1's angle of each of the four bearings into cs[2 j], cs[2 j + 1], as the model's
    right-hand side places the balls (the base stage: kernel.cage_cs; the drivetrain variant, whose cages
    follow their gears' absolute angles: kernel.cage_cs_drivetrain)."""
    for j in range(4):
        if j % 2 == 1 and P[P_B0 + j * NBP + B_CAGE] == P[P_B0 + (j - 1) * NBP + B_CAGE]:
            cs[2 * j] = cs[2 * j - 2]          # the shaft's two bearings alike: one angle (the usual case)
            cs[2 * j + 1] = cs[2 * j - 1]
        else:
            c, s = cage_cs_drivetrain(y, P, j) if model == GEAR_STAGE_DRIVETRAIN else cage_cs(y, P, j)
            cs[2 * j] = c
            cs[2 * j + 1] = s


# translational DOFs of the 22-DOF layout (1.0) vs angles (0.0): the displacement bound's mask
_TRANSLATION = np.array([0.0 if i in (TH_D, TH1, TH2, TH_L) else 1.0 for i in range(N_DOF)])


@njit(**JIT_INLINE)
def model_check(model, y):
    """The divergence guard on an accepted state: (status, index, value).  Every model: finite; the 22-DOF
    stage models: |q| <= MAX_DISPLACEMENT for every translational DOF (statistics.py)."""
    if not _all_finite(y):
        for i in range(y.shape[0]):
            if not math.isfinite(y[i]):
                return NOT_FINITE, i, y[i]
    if model == GEAR_STAGE or model == GEAR_STAGE_DRIVETRAIN:
        big = 0.0
        for i in range(N_DOF):
            a = abs(y[i]) * _TRANSLATION[i]
            big = a if a > big else big
        if big > MAX_DISPLACEMENT:
            for i in range(N_DOF):
                if abs(y[i]) * _TRANSLATION[i] > MAX_DISPLACEMENT:
                    return DISPLACEMENT_BOUND, i, y[i]
    return OK, -1, 0.0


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
MAX_STEPS = 2_000_000    # DP5 steps (accepted + rejected) per advance call: a few seconds at most, never a hang
MAX_REJECTS = 60         # DP5 rejections in a row (each shrinks the step >= 1/0.9x): the error is not controllable
H_MIN = 1e-15       # [s] DP5 gives up (STEP_COLLAPSED) when the step collapses below this ...
H_MIN_REL = 1e-12   # ... or below this fraction of the time (a step that no longer moves t)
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


@njit(**JIT_INLINE)
def _ramp_factor(t, ramp_t0, ramp_T):
    """Clean-start factor 0.5 (1 - cos(pi (t - t0)/T)) on [t0, t0 + T], 1 after (and for T = 0)."""
    if ramp_T <= 0.0 or t >= ramp_t0 + ramp_T:
        return 1.0
    x = (t - ramp_t0) / ramp_T
    if x <= 0.0:
        return 0.0
    return 0.5 * (1.0 - math.cos(math.pi * x))


@njit(**JIT_INLINE)
def _eval(model, t, y, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, dy, f, fb, mesh):
    """One right-hand side at (t, y), the excitations ramped when a clean start is under way; with mesh
    True it returns the mesh force of the evaluation (model_rhs_mesh), else 0."""
    if ramping:
        r = _ramp_factor(t, ramp_t0, ramp_T)
        if r < 1.0:
            ramp_into(r, P, U, Pr, Ur)
            if mesh:
                return model_rhs_mesh(model, t, y, Pr, Ur, dy, f, fb)
            model_rhs(model, t, y, Pr, Ur, dy, f, fb)
            return 0.0
    if mesh:
        return model_rhs_mesh(model, t, y, P, U, dy, f, fb)
    model_rhs(model, t, y, P, U, dy, f, fb)
    return 0.0


@njit(**JIT_INLINE)
def _sample(model, y, P, F, fb, cs, pt, s2_bound):
    """Point values at y (kernel.sample_point) with the model's cage angles; returns the guard's status
    (BALL_LOAD_BOUND when a contact deflection passes MAX_CONTACT_DEFLECTION, i.e. S^2 passes s2_bound[j])
    and the bearing."""
    model_cage_cs(model, y, P, cs)
    sample_point(y, P, F, fb, cs, pt)
    for j in range(4):
        if not pt[10 + j] <= s2_bound[j]:
            return BALL_LOAD_BOUND, j
    return OK, -1


@njit(**JIT_INLINE)
def _s2_bounds(P):
    """S^2 of a ball deflected by MAX_CONTACT_DEFLECTION, per bearing (A0 + gamma_0 + MAX_CONTACT_DEFLECTION)^2."""
    b = np.empty(4)
    for j in range(4):
        r = P[P_B0 + j * NBP + B_OFF] + MAX_CONTACT_DEFLECTION
        b[j] = r * r
    return b


@njit(**JIT_INLINE)
def _run_scratch(t0, P, U, stats, want_stats, ramp_t0, ramp_T):
    """What both stepping loops set up besides the state: whether a clean start is under way and the copies of
    P, U it scales, the statistics' point and cage scratch, the guard's ball bounds; the statistics reset."""
    ramping = ramp_T > 0.0 and t0 < ramp_t0 + ramp_T
    Pr = P.copy() if ramping else P
    Ur = U.copy() if ramping else U
    if want_stats:
        stats_reset(stats)
    return ramping, Pr, Ur, np.empty(N_PT), np.empty(8), _s2_bounds(P)


@njit(**JIT)
def erk_fixed_run(model, y0, t0, t_end, h, A, B, C, P, U, stats, want_stats, ramp_t0, ramp_T, trace, LP, lacc):
    """THE fixed-step explicit RK loop (tableau A, B, C) from t0 to exactly t_end, the last step shortened,
    guarded, with the interval statistics and the clean-start ramp.

    stats (N_STAT, statistics.py) is filled when want_stats: the forces at y_k are those of the first stage
    of step k + 1 (one extra evaluation at t_end).  ramp_T > 0 scales the excitations by the ramp factor of
    each step's middle, held over its stages (clean start from ramp_t0); while it ramps, a sample's forces are
    evaluated once more with the factor of the sample's own instant, so the statistics are those of a run
    stepped at every internal step, whatever the communication step (one evaluation a step, in the ramp only).  trace (m x (1 + n), m may be 0): a test hook, the time and
    state at the end of each of the first m steps.  LP (life_online.pack_life, length > 0; needs want_stats):
    the damage sums lacc take the statistics' samples, the forces of the same evaluations: the reversals and
    the engagement peaks at every one (life_online.life_add), the sparse sums' samples kept in the loop
    (life_online.keep_sparse) and folded after it (fold_sparse); lacc is written as the loop goes (the
    caller passes a copy).
    Returns (y, n_steps, status, t_fail, i_fail, v_fail, n_trace): status OK, or NOT_FINITE /
    DISPLACEMENT_BOUND (i_fail the state index, v_fail its value) / BALL_LOAD_BOUND (i_fail the bearing,
    v_fail the contact deflection [m]), t_fail the time of the offending state; y is then meaningless.

    Speed (measured, benchmarks/bench_model.py): the model's right-hand side is called straight from this
    loop body, one call site per model and stage kind.  Behind a dispatch helper (``model_rhs``, inlined
    or not) the same RK4 step ran ~15 % slower, so the helpers serve the cold paths only."""
    if not h > 0.0:
        raise ValueError("fixed-step RK: the step h must be positive")
    if want_stats and model == ROTOR:
        raise ValueError("the rotor model has no interval statistics")
    want_life = LP.shape[0] > 0
    if want_life and not want_stats:
        raise ValueError("the online damage sums take the interval statistics' samples")
    ns = B.shape[0]
    y, ynew, K, ytmp, f, fb = _scratch(y0, ns)
    ramping, Pr, Ur, pt, cs, s2b = _run_scratch(t0, P, U, stats, want_stats, ramp_t0, ramp_T)
    wsum = 0.0
    ntr = 0
    nsteps = _step_count(t0, t_end, h)
    rm = 1.0
    # the damage sums' sparse samples: the ends of the internal steps whose index on the grid of step h from
    # ramp_t0 (the run's start) is a multiple of SPARSE_EVERY; ``phase`` is the index of y (now t0) modulo it
    phase = round((t0 - ramp_t0) / h) % SPARSE_EVERY if want_life else 0
    # they are kept in the loop and folded after it (life_online.keep_sparse says why)
    spbuf = np.empty((nsteps // SPARSE_EVERY + 2 if want_life else 0, N_SP))
    nsp = 0
    rps0 = 0.0
    for k in range(nsteps):
        t = t0 + k * h
        hk = h if k < nsteps - 1 else t_end - t
        if ramping:
            # the clean start's factor at the step's middle, held over the step: the stages then call the
            # right-hand side plainly (a ramp test at every stage made every step ~9 % slower)
            rm = _ramp_factor(t + 0.5 * hk, ramp_t0, ramp_T)
            ramp_into(rm, P, U, Pr, Ur)
        # stage 0 of every explicit tableau (c_0 = 0, A[0, :] = 0): f(t_k, y_k), whose forces are the
        # statistics' sample of the end of step k - 1 (length h)
        if model == GEAR_STAGE:
            F = rhs_mesh_into(t, y, Pr, Ur, K[0], f, fb)
        elif model == GEAR_STAGE_DRIVETRAIN:
            rhs_drivetrain_into(t, y, Pr, Ur, K[0], f, fb)
            F = (shaft1_torque(y, P) - f[TH1]) / P[P_RB1]
        else:
            model_rhs(model, t, y, Pr, Ur, K[0], f, fb)
            F = 0.0
        if want_stats and k > 0:
            if ramping and _ramp_factor(t, ramp_t0, ramp_T) < rm:
                # during the ramp the sample y_k takes the forces with the excitation of its own instant t_k,
                # as a communication point's sample does (below) -- not the factor held over step k, which
                # made the statistics depend on the communication step; then the step's factor again
                F = _eval(model, t, y, P, U, Pr, Ur, True, ramp_t0, ramp_T, K[1], f, fb, True)
                ramp_into(rm, P, U, Pr, Ur)
            st, j = _sample(model, y, P, F, fb, cs, pt, s2b)
            if st != OK:
                return y, k, st, t, j, sample_deflection(P, pt, j), ntr
            stats_add(stats, pt, h)
            wsum += h
            if want_life:
                life_add(LP, F, h, rps0, lacc)
                if phase == 0:
                    nsp = keep_sparse(spbuf, nsp, y, cs, fb, F, model_speed(model, y, U) / 60.0, lacc)
        if want_life:
            rps0 = model_speed(model, y, U) / 60.0      # the speed of step k's start (its sample's mesh phase)
        for s in range(1, ns):
            src = ytmp if _stage_state(y, hk, A, K, s, ytmp) else y
            ts = t + C[s] * hk
            if model == GEAR_STAGE:
                rhs_into(ts, src, Pr, Ur, K[s], f, fb)
            elif model == GEAR_STAGE_DRIVETRAIN:
                rhs_drivetrain_into(ts, src, Pr, Ur, K[s], f, fb)
            else:
                model_rhs(model, ts, src, Pr, Ur, K[s], f, fb)
        _combine(y, hk, B, K, ynew)
        model_after_step(model, ynew, P)
        st, i, v = model_check(model, ynew)
        if st != OK:
            return y, k, st, t + hk, i, v, ntr
        y, ynew = ynew, y
        phase = phase + 1 if phase < SPARSE_EVERY - 1 else 0
        if ntr < trace.shape[0]:
            trace[ntr, 0] = t + hk
            trace[ntr, 1:] = y
            ntr += 1
    if want_stats:
        F = _eval(model, t_end, y, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, K[0], f, fb, True)
        st, j = _sample(model, y, P, F, fb, cs, pt, s2b)
        if st != OK:
            return y, nsteps, st, t_end, j, sample_deflection(P, pt, j), ntr
        w = t_end - (t0 + (nsteps - 1) * h) if nsteps > 0 else 1.0       # H = 0: the value at the point
        stats_add(stats, pt, w)
        wsum += w
        if want_life and nsteps > 0:
            life_add(LP, F, w, rps0, lacc)
            if phase == 0:
                nsp = keep_sparse(spbuf, nsp, y, cs, fb, F, model_speed(model, y, U) / 60.0, lacc)
        if want_life:
            fold_sparse(LP, P, spbuf, nsp, lacc)
        stats_finish(stats, wsum, pt, y, P, cs)
    return y, nsteps, OK, t_end, -1, 0.0, ntr


@njit(**JIT)
def erk_fixed_advance(model, y0, t0, t_end, h, A, B, C, P, U):
    """Fixed-step explicit RK with tableau (A, B, C) from t0 to exactly t_end (the last step shortened).
    Returns (y, n_steps, ok); ok is False when the state stopped being finite or left its bounds
    (statistics.py; y is then the last good state).  ``erk_fixed_run`` without statistics or ramp."""
    y, n, st, tf, i, v, _ = erk_fixed_run(model, y0, t0, t_end, h, A, B, C, P, U, np.empty(0), False, 0.0, 0.0,
                                          np.empty((0, 1)), np.empty(0), np.empty(0))
    return y, n, st == OK


@njit(**JIT)
def rk4_advance(model, y0, t0, t_end, h, P, U):
    """Classic RK4 with fixed step h from t0 to exactly t_end: (y, n_steps, ok).  It is
    ``erk_fixed_advance`` with the RK4 tableau (no second implementation)."""
    return erk_fixed_advance(model, y0, t0, t_end, h, RK4_A, RK4_B, RK4_C, P, U)


@njit(**JIT)
def rk4_run(model, y0, t0, t_end, h, P, U, stats, want_stats, ramp_t0, ramp_T, trace):
    """``erk_fixed_run`` with the RK4 tableau (GearStage.advance's entry)."""
    return erk_fixed_run(model, y0, t0, t_end, h, RK4_A, RK4_B, RK4_C, P, U, stats, want_stats, ramp_t0,
                         ramp_T, trace, np.empty(0), np.empty(0))


# ---- the automatic RK4 step (solver.h = 0): constants and rule (GearStage.step_size, communication_step) --------
RK4_STABILITY = 2.785     # RK4's stability interval on the negative real axis: h_stab = RK4_STABILITY / omega_max
STABILITY_MARGIN = 0.9    # a solver.h above STABILITY_MARGIN * h_stab is refused (GearStage.check_step)
AUTO_MARGIN = 0.6         # the automatic step is at most AUTO_MARGIN * h_stab ...
STEPS_PER_MESH_PERIOD = 10  # ... and at most T_mesh / STEPS_PER_MESH_PERIOD at the current speed: mesh force
                          # and bearing-load p-p within 1 % of a quarter-step run (benchmarks/bench_model.py)
STEPS_PER_MESH_MODE = 6   # ... and at most 1 / (f_mm STEPS_PER_MESH_MODE), f_mm the mode of the largest mesh strain
                          # energy (2.34 kHz here, limit 7.1e-5 s, inactive; it sets the step of a stiffer mesh:
                          # mesh.k = 5e10 puts that mode at 7.9 kHz, where 0.6 h_stab = 3.3e-5 s is 4.8 % off)
H_GRID = 1e-4             # [s] the automatic step divides it (H_GRID / k): the usual communication steps
                          # (k' * 1e-4 s) are whole numbers of internal steps, so the grid does not move with H


@njit(**JIT)
def auto_step(h_cap, n_in, z1):
    """The automatic RK4 step H_GRID / k, the largest such value <= min(h_cap, T_mesh / STEPS_PER_MESH_PERIOD),
    T_mesh = 60 / (n_in z1) the mesh period at input speed n_in [rpm] (none at n_in <= 0); h_cap =
    min(AUTO_MARGIN h_stab, 1 / (f_mm STEPS_PER_MESH_MODE)), the speed-independent part (GearStage)."""
    h = h_cap
    if n_in > 0.0:
        h = min(h, 60.0 / (n_in * z1) / STEPS_PER_MESH_PERIOD)
    k = max(1, math.ceil(H_GRID / h - 1e-9))
    return H_GRID / k


@njit(**JIT_INLINE)
def model_speed(model, y, U):
    """The input speed [rpm] the automatic step follows: the base's input n_in, the variant's input terminal
    (frame speed plus theta_d'), not below 0."""
    if model == GEAR_STAGE_DRIVETRAIN:
        n = (y[OMEGA] + y[N_DOF + TH_D]) / RPM
        return n if n > 0.0 else 0.0
    return U[U_N_IN]


@njit(**JIT)
def rk4_communication_step(model, y, t, t_end, h, h_cap, P, U, out, stats, sbuf, ramp_t0, ramp_T):
    """``rk4_communication_step_life`` without the damage sums."""
    return rk4_communication_step_life(model, y, t, t_end, h, h_cap, P, U, out, stats, sbuf, ramp_t0, ramp_T,
                                       np.empty(0), np.empty(0))


@njit(**JIT)
def rk4_communication_step_life(model, y, t, t_end, h, h_cap, P, U, out, stats, sbuf, ramp_t0, ramp_T, LP, lacc):
    """One communication step of a 22-DOF stage model IN PLACE, what an FMU's doStep does in one compiled call:
    RK4 from t to exactly t_end, inputs U held, at the fixed step h (> 0) or the automatic step (h <= 0:
    ``auto_step(h_cap, ...)`` at the speed of the step's start), guarded, with the interval statistics and the
    clean-start ramp (``erk_fixed_run``); then the drivetrain variant's frame is rebased (kernel.rebase) and
    the model's outputs at t_end (with the ramped excitation while a clean start is under way) go to out
    (the variant's interval-mean terminal speeds over (t, t_end]: kernel.interval_means_into), the statistics
    to stats.  sbuf: N_STAT scratch.  With LP (life_online.pack_life, length > 0) the damage sums lacc
    (life_online.N_LACC, since the start) take the statistics' sample at the end of every internal step, the
    forces of the evaluation the step already makes there (no evaluation of its own), weighted by the step's
    length; the ISO 281, ball-load and time-weighted ISO 6336 sums every SPARSE_EVERY-th step (life_online's
    docstring).  On a failure nothing is
    written: y, out, stats and lacc keep the values of t.  Returns (status, t_fail, i_fail, v_fail, n_steps)
    as ``erk_fixed_run``."""
    if not h > 0.0:
        h = auto_step(h_cap, model_speed(model, y, U), P[P_Z1])
    want_life = LP.shape[0] > 0
    lw = lacc.copy()                            # the sums of this step, written back when it succeeds
    if want_life:
        for j in range(5):
            lw[13 + j] = 0.0                    # the interval's ISO 281 damage and its samples' weights
    ynew, n, st, tf, i, v, ntr = erk_fixed_run(model, y, t, t_end, h, RK4_A, RK4_B, RK4_C, P, U, sbuf, True,
                                               ramp_t0, ramp_T, np.empty((0, 1)), LP, lw)
    if st != OK:
        return st, tf, i, v, n
    phi_in0 = terminal_angle_in(y)              # the variant's terminal angles at the step's start
    phi_out0 = terminal_angle_out(y, P[P_RATIO])
    if want_life:
        if lw[17] == 0.0:                       # no sparse sample in this interval: L10h stays the last one's
            for k in range(13, 18):
                lw[k] = lacc[k]
        for k in range(lacc.shape[0]):
            lacc[k] = lw[k]
    for k in range(y.shape[0]):
        y[k] = ynew[k]
    if model == GEAR_STAGE_DRIVETRAIN:
        rebase(y, P[P_RATIO])
    f = np.empty(N_DOF)
    fb = np.empty(12)
    r = _ramp_factor(t_end, ramp_t0, ramp_T)
    if r < 1.0:
        Pr = P.copy()
        Ur = U.copy()
        ramp_into(r, P, U, Pr, Ur)
        model_outputs(model, t_end, y, Pr, Ur, out, f, fb)
    else:
        model_outputs(model, t_end, y, P, U, out, f, fb)
    if model == GEAR_STAGE_DRIVETRAIN:
        interval_means_into(phi_in0, phi_out0, y, t_end - t, P[P_RATIO], out)
    for k in range(stats.shape[0]):
        stats[k] = sbuf[k]
    return OK, t_end, -1, 0.0, n


@njit(**JIT_INLINE)
def _ramped_outputs(model, t, y, P, U, Pr, Ur, ramp_t0, ramp_T, out, f, fb):
    r = _ramp_factor(t, ramp_t0, ramp_T)
    if r < 1.0:
        ramp_into(r, P, U, Pr, Ur)
        model_outputs(model, t, y, Pr, Ur, out, f, fb)
    else:
        model_outputs(model, t, y, P, U, out, f, fb)


@njit(**JIT)
def rk4_record(model, y0, times, h, P, U, out, ramp_t0=0.0, ramp_T=0.0):
    """RK4 through the output times (each interval stepped exactly as ``rk4_run`` steps it), writing
    the outputs at every time into out[k].  Returns (y_final, n_done, status, t_fail, i_fail, v_fail):
    a library run in one call (status as ``erk_fixed_run``)."""
    f = np.empty(N_DOF)
    fb = np.empty(12)
    y = y0.copy()
    Pr = P.copy()
    Ur = U.copy()
    _ramped_outputs(model, times[0], y, P, U, Pr, Ur, ramp_t0, ramp_T, out[0], f, fb)
    nostats = np.empty(0)
    notrace = np.empty((0, 1))
    for k in range(times.shape[0] - 1):
        # the same stepping as advance(); inlined here, its fast-math arithmetic may round differently by an
        # ulp (tests compare the two paths within tests/_compare.py's ULPS, not bit for bit)
        y, n, st, tf, i, v, _ = rk4_run(model, y, times[k], times[k + 1], h, P, U, nostats, False, ramp_t0,
                                        ramp_T, notrace)
        if st != OK:
            return y, k, st, tf, i, v
        _ramped_outputs(model, times[k + 1], y, P, U, Pr, Ur, ramp_t0, ramp_T, out[k + 1], f, fb)
    return y, times.shape[0] - 1, OK, times[-1], -1, 0.0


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
def _dp5_first_step(model, t0, y0, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, rtol, atol, hmax, f0, y1, f1, f, fb):
    """Automatic first step (E. Hairer, S. P. Norsett, G. Wanner, Solving ODEs I, II.4; scipy's
    select_initial_step): h from the scaled norms of y0, f(y0) and the change of f over a trial Euler step."""
    n = y0.shape[0]
    _eval(model, t0, y0, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, f0, f, fb, False)
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(y0[i])
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, hmax)
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    _eval(model, t0 + h0, y1, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, f1, f, fb, False)
    d2 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(y0[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (DP5_ERROR_ORDER + 1))
    return min(100.0 * h0, h1, hmax)


@njit(**JIT)
def dp5_run(model, y0, t0, t_end, h0, rtol, atol, hmax, P, U, stats, want_stats, ramp_t0, ramp_T, trace):
    """THE Dormand-Prince 5(4) loop with error control from t0 to exactly t_end, first trying step h0
    (h0 <= 0: an automatic first step), guarded, with the interval statistics (over the accepted steps: the
    forces at y_new are those of the last, FSAL stage) and the clean-start ramp (as ``erk_fixed_run``).
    A step below H_MIN_REL of the time (at least H_MIN), MAX_REJECTS rejections in a row or MAX_STEPS
    steps end the call with STEP_COLLAPSED / TOO_MANY_STEPS rather than a hang.
    Returns (y, h_next, n_accepted, n_rejected, status, t_fail, i_fail, v_fail, n_trace)."""
    n = y0.shape[0]
    y, ynew, K, ytmp, f, fb = _scratch(y0, DP5_B.shape[0])
    errv = np.empty(n)
    ramping, Pr, Ur, pt, cs, s2b = _run_scratch(t0, P, U, stats, want_stats, ramp_t0, ramp_T)
    wsum = 0.0
    ntr = 0
    t = t0
    if not h0 > 0.0:
        h0 = _dp5_first_step(model, t0, y, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, rtol, atol, hmax, K[0],
                             ytmp, K[1], f, fb)
    h = min(h0, hmax)
    nacc = 0
    nrej = 0
    nrow = 0
    fsal = False
    while t_end - t > TIME_EPS * max(1.0, abs(t_end)):
        if nacc + nrej >= MAX_STEPS:
            return y, h, nacc, nrej, TOO_MANY_STEPS, t, -1, float(nacc + nrej), ntr
        hh = min(h, t_end - t)
        last = hh == t_end - t
        if not fsal:
            _eval(model, t, y, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, K[0], f, fb, False)
        for s in range(1, 7):
            _stage_state(y, hh, DP5_A, K, s, ytmp)       # every DP5 row past the first is nonzero
            if s == 6 and want_stats:
                F = _eval(model, t + DP5_C[s] * hh, ytmp, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, K[s], f, fb,
                          True)
            else:
                _eval(model, t + DP5_C[s] * hh, ytmp, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, K[s], f, fb,
                      False)
        # stage 7 is evaluated at y_new (its A row is B), so ytmp holds y_new
        for i in range(n):
            ynew[i] = ytmp[i]
        model_after_step(model, ynew, P)
        err = _rms_error(y, ynew, K, hh, rtol, atol, errv)
        if err <= 1.0 and _all_finite(ynew):
            st, i, v = model_check(model, ynew)
            if st != OK:
                return y, h, nacc, nrej, st, t + hh, i, v, ntr
            if want_stats:
                st, j = _sample(model, ynew, P, F, fb, cs, pt, s2b)
                if st != OK:
                    return y, h, nacc, nrej, st, t + hh, j, sample_deflection(P, pt, j), ntr
                stats_add(stats, pt, hh)
                wsum += hh
            fac = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXP)
            t = t_end if last else t + hh
            y, ynew = ynew, y
            for i in range(n):
                K[0, i] = K[6, i]
            fsal = True
            nacc += 1
            nrow = 0
            if ntr < trace.shape[0]:
                trace[ntr, 0] = t
                trace[ntr, 1:] = y
                ntr += 1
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
            nrow += 1
            if h < max(H_MIN, H_MIN_REL * abs(t)):
                return y, h, nacc, nrej, STEP_COLLAPSED, t, -1, h, ntr
            if nrow >= MAX_REJECTS:
                return y, h, nacc, nrej, TOO_MANY_STEPS, t, -1, float(nrow), ntr
    if want_stats:
        if wsum == 0.0:          # H = 0: the values at the point
            F = _eval(model, t_end, y, P, U, Pr, Ur, ramping, ramp_t0, ramp_T, K[1], f, fb, True)
            st, j = _sample(model, y, P, F, fb, cs, pt, s2b)
            stats_add(stats, pt, 1.0)
            wsum = 1.0
        else:
            model_cage_cs(model, y, P, cs)
        stats_finish(stats, wsum, pt, y, P, cs)
    return y, h, nacc, nrej, OK, t_end, -1, 0.0, ntr


@njit(**JIT)
def dp5_advance(model, y0, t0, t_end, h0, rtol, atol, hmax, P, U):
    """Dormand-Prince 5(4) with error control from t0 to exactly t_end, first trying step h0 (<= 0:
    automatic).  Returns (y, h_next, n_accepted, n_rejected, ok): ``dp5_run`` without statistics or ramp."""
    y, h, nacc, nrej, st, tf, i, v, _ = dp5_run(model, y0, t0, t_end, h0, rtol, atol, hmax, P, U, np.empty(0),
                                                False, 0.0, 0.0, np.empty((0, 1)))
    return y, h, nacc, nrej, st == OK
