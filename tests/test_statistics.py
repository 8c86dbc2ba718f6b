"""Interval statistics (hgrbs.statistics): what the integrators compute at every internal step of a
communication interval equals the statistics of the same run recorded at every internal step, for RK4 (fixed
and automatic step) and DP5; inside the clean-start ramp a 1 ms communication step gives the statistics of the same run stepped at
the internal step (base and drivetrain variant); their table (their cost: benchmarks/bench_model.py, side by
side)."""
import math

import numpy as np
import pytest

from _compare import assert_ulps

from hgrbs import GearStage, Parameters, SolverSettings
from hgrbs.dofs import BEARING_X, DOF, N_DOF, OUTPUT
from hgrbs.integrators import GEAR_STAGE, dp5_run, rk4_run
from hgrbs.reference import ball_angles
from hgrbs.statistics import N_STAT, STAT, STAT_NAMES, STATISTICS

H_COMM = 1e-3


def ball_loads(p: Parameters, j: int, y) -> np.ndarray:
    """Q_k of every ball of bearing j (1..4), written out independently (MODEL.md Eqs. 13-18)."""
    b = f"bearing{j}."
    d_b, a0, g0 = p[b + "d_b"], p[b + "alpha_0"], p[b + "gamma_0"]
    A0 = (p[b + "f_i"] + p[b + "f_o"] - 1.0) * d_b
    A = A0 if p["clearance_model"] == 0 else A0 + g0
    phi = ball_angles(p, j, y)
    i = BEARING_X[j - 1]
    u = A * math.sin(a0) + p[b + "axial_sense"] * y[i + 2]
    v = A * math.cos(a0) + y[i] * np.cos(phi) + y[i + 1] * np.sin(phi)
    d = np.hypot(u, v) - A0 - g0
    return p[b + "K_c"] * np.where(d > 0, np.abs(d) ** 1.5, 0.0)


def recorded_statistics(m: GearStage, u, t0, trace):
    """The statistics of the internal-step record (t_i, y_i), i = 1..n, of the interval (t0, t_n]."""
    t = trace[:, 0]
    ys = trace[:, 1:]
    w = np.diff(np.concatenate([[t0], t]))
    out = np.array([m.outputs(ti, yi, u) for ti, yi in zip(t, ys)])
    H = w.sum()
    F = out[:, OUTPUT["mesh.F"]]
    ref = {"mesh.F_max": F.max(), "mesh.F_min": F.min(), "mesh.F_rms": math.sqrt(np.sum(w * F ** 2) / H)}
    p = m.params
    for j in range(1, 5):
        fx, fy, fz = (out[:, OUTPUT[f"bearing{j}.F_{c}"]] for c in "xyz")
        fr = np.hypot(fx, fy)
        Q = np.array([ball_loads(p, j, yi) for yi in ys])
        ref[f"bearing{j}.F_r"] = fr[-1]
        ref[f"bearing{j}.F_r_max"] = fr.max()
        ref[f"bearing{j}.F_r_rms"] = math.sqrt(np.sum(w * fr ** 2) / H)
        ref[f"bearing{j}.F_z_max"] = np.abs(fz).max()
        ref[f"bearing{j}.Q_max"] = Q.max()
        ref[f"bearing{j}.n_loaded"] = int(np.sum(Q[-1] > 0))
    T = np.array([p["shaft1.k_t"] * (yi[DOF["input.theta"]] - yi[DOF["gear1.theta"]])
                  + p["shaft1.c_t"] * (yi[N_DOF + DOF["input.theta"]] - yi[N_DOF + DOF["gear1.theta"]])
                  for yi in ys])
    ref["shaft1.T_max"], ref["shaft1.T_min"] = T.max(), T.min()
    return ref


def _compare(stats, ref):
    for name in STAT_NAMES:
        got, want = stats[STAT[name]], ref[name]
        if name.endswith("n_loaded"):
            assert got == want, name
        else:
            assert got == pytest.approx(want, rel=1e-12, abs=0.0), name


@pytest.fixture(scope="module")
def start():
    """A state 2 ms into a run with eccentricities (all excitations on: no clean-start ramp), and its inputs."""
    m = GearStage(Parameters({"rho_1": 1e-4, "rho_2": 5e-5}), SolverSettings(ramp=0.0))
    u = m.inputs()
    st = m.static_equilibrium(u)
    y = m.advance(st.y, 0.0, 2e-3, u)
    return u, y


@pytest.mark.parametrize("h", [2e-5, 0.0], ids=["rk4-fixed", "rk4-auto"])
def test_rk4_statistics_equal_the_record_of_every_internal_step(start, h):
    u, y0 = start
    m = GearStage(Parameters({"rho_1": 1e-4, "rho_2": 5e-5}), SolverSettings(h=h, ramp=0.0))
    t0 = 2e-3
    stats = m.new_statistics()
    y1 = m.advance(y0, t0, t0 + H_COMM, u, stats=stats)
    hk = m.step_size(u)
    trace = np.empty((200, y0.size + 1))
    y2, n, st, *_, ntr = rk4_run(GEAR_STAGE, y0, t0, t0 + H_COMM, hk, m.P, u, np.empty(N_STAT), True, 0.0, 0.0,
                                 trace)
    assert st == 0 and ntr == n == round(H_COMM / hk)
    assert_ulps(y1, y2)                                  # the statistics do not change the run
    _compare(stats, recorded_statistics(m, u, t0, trace[:ntr]))
    assert stats[STAT["mesh.F_min"]] < stats[STAT["mesh.F_rms"]] < stats[STAT["mesh.F_max"]]
    assert y1[-1] == pytest.approx(y0[-1] + 500 * math.pi / 30 * H_COMM, rel=1e-12)


def test_dp5_statistics_equal_the_record_of_every_accepted_step(start):
    u, y0 = start
    m = GearStage(Parameters({"rho_1": 1e-4, "rho_2": 5e-5}), SolverSettings(method="DP5", h=0.0, ramp=0.0))
    t0 = 2e-3
    stats = m.new_statistics()
    y1 = m.advance(y0, t0, t0 + H_COMM, u, stats=stats)
    trace = np.empty((2000, y0.size + 1))
    y2, h, nacc, nrej, st, *_, ntr = dp5_run(GEAR_STAGE, y0, t0, t0 + H_COMM, 0.0, m.solver.rtol, m.solver.atol,
                                             m.solver.hmax, m.P, u, np.empty(N_STAT), True, 0.0, 0.0, trace)
    assert st == 0 and ntr == nacc > 5
    assert_ulps(y1, y2)
    _compare(stats, recorded_statistics(m, u, t0, trace[:ntr]))


def test_statistics_with_the_ramp_and_without_stats_give_the_same_run(start):
    u, y0 = start
    m = GearStage(solver=SolverSettings(ramp=0.1))
    s = m.new_statistics()
    a = m.advance(y0, 2e-3, 3e-3, u, stats=s)
    b = m.advance(y0, 2e-3, 3e-3, u)
    assert_ulps(a, b)


def test_initial_statistics_are_the_static_values(ref_model, ref_static):
    u = ref_model.inputs()
    s = ref_model.initial_statistics(ref_static.y, u)
    from hgrbs import kernel
    out = kernel.outputs(0.0, ref_static.y, *ref_model.excitation(0.0, u))     # the clean start's excitation
    F = out[OUTPUT["mesh.F"]]
    assert s[STAT["mesh.F_max"]] == s[STAT["mesh.F_min"]] == pytest.approx(F, rel=1e-14)
    assert s[STAT["mesh.F_rms"]] == pytest.approx(abs(F), rel=1e-14)
    for j in range(1, 5):
        fr = math.hypot(out[OUTPUT[f"bearing{j}.F_x"]], out[OUTPUT[f"bearing{j}.F_y"]])
        assert s[STAT[f"bearing{j}.F_r"]] == s[STAT[f"bearing{j}.F_r_max"]] == pytest.approx(fr, rel=1e-14)
        Q = ball_loads(ref_model.params, j, ref_static.y)
        assert s[STAT[f"bearing{j}.Q_max"]] == pytest.approx(Q.max(), rel=1e-12)
        assert s[STAT[f"bearing{j}.n_loaded"]] == np.sum(Q > 0) > 0
    # a zero-length step gives the same
    s0 = ref_model.new_statistics()
    ref_model.advance(ref_static.y, 0.0, 0.0, u, stats=s0)
    np.testing.assert_allclose(s0, s, rtol=1e-15)


def test_the_table_is_the_single_source():
    assert len(STATISTICS) == N_STAT == 29 and len(set(STAT_NAMES)) == N_STAT
    for s in STATISTICS:
        assert s.type in ("Real", "Integer") and s.unit and s.description, s
        assert (s.type == "Integer") == s.name.endswith("n_loaded")
    assert [s.name for s in STATISTICS[:3]] == ["mesh.F_max", "mesh.F_min", "mesh.F_rms"]
    assert STATISTICS[STAT["bearing3.Q_max"]].unit == "N"


# ---- a clean start by default ------------------------------------------------------------------------------
def _mesh_force_extremes(variant: bool, ramp: float | None, T: float = 1.5):
    """mesh.F_max of every 1 ms interval of a default run (the FMU's step), and the static mesh force."""
    from hgrbs import GearStageDrivetrain
    solver = SolverSettings() if ramp is None else SolverSettings(ramp=ramp)
    m = GearStageDrivetrain(solver=solver) if variant else GearStage(solver=solver)
    u = m.inputs()
    y = m.start(None, u) if variant else m.static_equilibrium(u).y.copy()
    out = np.zeros(len(m.OUTPUT_NAMES if variant else OUTPUT))
    st = m.new_statistics()
    m.initial_statistics(y, u, 0.0, st)
    F_start = st[STAT["mesh.F_max"]]
    n = int(round(T / H_COMM))
    fmax = np.empty(n)
    for k in range(n):
        m.communication_step(y, k * H_COMM, (k + 1) * H_COMM, u, out, st)
        fmax[k] = st[STAT["mesh.F_max"]]
    base = m.base if variant else m
    F_static = base.static_outputs(base.static_equilibrium(base.inputs(rho_1=0.0, rho_2=0.0)))[OUTPUT["mesh.F"]]
    return F_start, F_static, fmax, m.solver.ramp


@pytest.mark.parametrize("variant", [False, True], ids=["base", "drivetrain"])
def test_a_default_run_starts_clean(variant):
    """The default solver.ramp (0.2 s) ramps the excitations in: the first interval is the static state and
    the first 0.5 s hold no extreme above the steady maximum (1.0-1.5 s) by more than 0.5 %; the same run
    without the ramp starts at another mesh force and exceeds it by more than 4 %."""
    F_start, F_static, fmax, ramp = _mesh_force_extremes(variant, None)
    assert ramp == pytest.approx(0.2)
    steady = fmax[1000:].max()
    print(f"\n{'drivetrain' if variant else 'base'}: start {F_start:.1f} N (static {F_static:.1f}), first 0.5 s max "
          f"{fmax[:500].max():.1f}, steady max {steady:.1f} ({fmax[:500].max() / steady - 1:+.2%})")
    assert F_start == pytest.approx(F_static, rel=1e-9)
    assert fmax[0] == pytest.approx(F_static, rel=1e-3)
    assert fmax[:500].max() < 1.005 * steady
    F0_off, _, fmax_off, _ = _mesh_force_extremes(variant, 0.0)
    print(f"  without the ramp: start {F0_off:.1f} N, first 0.5 s max {fmax_off[:500].max():.1f} "
          f"({fmax_off[:500].max() / fmax_off[1000:].max() - 1:+.2%} over its steady max)")
    assert abs(F0_off / F_static - 1.0) > 0.02
    assert fmax_off[:500].max() > 1.04 * fmax_off[1000:].max()


# ---- the clean-start ramp: the statistics do not depend on the communication step --------------------------
def _fine_statistics(fine: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The statistics of one interval from those of its sub-intervals (lengths w), as the table defines them:
    max of the maxima, min of the minima, the time-weighted rms, the values at the point of the last one."""
    s = np.empty(N_STAT)
    for i, name in enumerate(STAT_NAMES):
        col = fine[:, i]
        if name.endswith("_max"):
            s[i] = col.max()
        elif name.endswith("_min"):
            s[i] = col.min()
        elif name.endswith("_rms"):
            s[i] = math.sqrt(np.sum(w * col ** 2) / w.sum())
        else:
            s[i] = col[-1]
    return s


@pytest.mark.parametrize("variant", [False, True], ids=["base", "drivetrain"])
def test_ramp_statistics_do_not_depend_on_the_communication_step(variant):
    """Inside the clean-start ramp (solver.ramp, here 10 ms so that the factor changes fast) the statistics of
    a 1 ms communication step equal those of the same run stepped at the internal step h and folded into 1 ms
    (1e-9 relative): each sample point sees the excitation of its own instant, as the state at a fine run's
    communication point does, not the factor the integrator holds over the step that starts there."""
    from hgrbs import GearStageDrivetrain
    from hgrbs.dofs import DRIVETRAIN_OUTPUT_NAMES, OUTPUT_NAMES
    runs = []
    for fine in (False, True):
        solver = SolverSettings(ramp=0.01)
        m = GearStageDrivetrain(solver=solver) if variant else GearStage(Parameters({"rho_1": 1e-4}), solver)
        u = m.inputs()
        y = m.start(None, u) if variant else m.static_equilibrium(u).y.copy()
        h = m.step_size(y, u) if variant else m.step_size(u)
        q = int(round(H_COMM / h))
        assert q * h == pytest.approx(H_COMM, rel=1e-12) and q > 10
        out = np.zeros(len(DRIVETRAIN_OUTPUT_NAMES if variant else OUTPUT_NAMES))
        st = m.new_statistics()
        S = []
        for k in range(10):
            if not fine:
                m.communication_step(y, k * H_COMM, (k + 1) * H_COMM, u, out, st)
                S.append(st.copy())
                continue
            sub = np.empty((q, N_STAT))
            for j in range(q):
                m.communication_step(y, k * H_COMM + j * h, k * H_COMM + (j + 1) * h if j < q - 1
                                     else (k + 1) * H_COMM, u, out, st)
                sub[j] = st
            S.append(_fine_statistics(sub, np.full(q, h)))
        runs.append((np.array(S), y.copy()))
    (coarse, y_c), (fine, y_f) = runs
    if not variant:     # the same run, to the rounding of the step times (k h against k H + j h) over 10 ms
        np.testing.assert_allclose(y_c, y_f, rtol=1e-9, atol=1e-12 * np.abs(y_f).max())   # (the variant's
    #                                                   state moves with its frame, rebased at every step end)
    for k in range(10):
        for name in STAT_NAMES:
            got, want = coarse[k, STAT[name]], fine[k, STAT[name]]
            if name.endswith("n_loaded"):
                assert got == want, (k, name)
            else:
                assert got == pytest.approx(want, rel=1e-9, abs=0.0), (k, name, got / want - 1.0)
