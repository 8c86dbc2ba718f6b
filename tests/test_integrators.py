"""Integrators on the real 22-DOF system: convergence order, tolerance, landing on the output point."""
import numpy as np
import pytest

from _compare import assert_ulps

from hgrbs import GearStage, SolverSettings, ParameterError
from hgrbs.dofs import N_DOF
from hgrbs.integrators import (DP5_A, DP5_B, DP5_C, GEAR_STAGE, RK4_A, RK4_B, RK4_C, dp5_advance,
                               erk_fixed_advance, rk4_advance)

T = 1e-2   # 10 ms from the static state: mesh, bearing and torsion modes all move


@pytest.fixture(scope="module")
def setup(ref_model, ref_static):
    u = ref_model.inputs()
    y0 = ref_static.y.copy()
    ref, _, ok = erk_fixed_advance(GEAR_STAGE, y0, 0.0, T, 1e-6, DP5_A, DP5_B, DP5_C, ref_model.P, u)
    assert ok
    return ref_model.P, u, y0, ref


def _orders(P, u, y0, ref, tab, hs):
    errs = []
    for h in hs:
        y, _, ok = erk_fixed_advance(GEAR_STAGE, y0, 0.0, T, h, *tab, P, u)
        assert ok
        errs.append(np.max(np.abs(y[:N_DOF] - ref[:N_DOF])))
    errs = np.array(errs)
    return np.log2(errs[:-1] / errs[1:]), errs


def test_rk4_converges_with_order_4(setup):
    orders, errs = _orders(*setup, (RK4_A, RK4_B, RK4_C), (4e-5, 2e-5, 1e-5))
    print("RK4 errors", errs, "orders", orders)
    assert np.all(np.abs(orders - 4.0) < 0.35)


def test_dp5_converges_with_order_5(setup):
    """Least-squares slope of log(RMS error) over four steps (a single halving of the max error is erratic
    here: error components of different modes peak at different steps); the floor is ~1e-13 m."""
    P, u, y0, ref = setup
    hs = np.array([6e-5, 4e-5, 3e-5, 2e-5])
    errs = []
    for h in hs:
        y, _, ok = erk_fixed_advance(GEAR_STAGE, y0, 0.0, T, h, DP5_A, DP5_B, DP5_C, P, u)
        assert ok
        errs.append(np.sqrt(np.mean((y[:N_DOF] - ref[:N_DOF]) ** 2)))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    print("DP5 RMS errors", errs, "fitted order", slope)
    assert abs(slope - 5.0) < 0.4


def test_rk4_advance_is_the_fixed_step_rk4(setup):
    """rk4_advance is the tableau-driven fixed-step RK with the RK4 tableau, not a second copy: the same to
    the rounding of two compiled paths (tests/_compare.py)."""
    P, u, y0, _ = setup
    a, n, ok = rk4_advance(GEAR_STAGE, y0, 0.0, 1e-3, 2e-5, P, u)
    b, _, _ = erk_fixed_advance(GEAR_STAGE, y0, 0.0, 1e-3, 2e-5, RK4_A, RK4_B, RK4_C, P, u)
    assert ok and n == 50
    assert_ulps(a, b)


def test_rotor_runs_through_the_same_rk4():
    """The drivetrain rotor (model ROTOR) steps with the package's RK4: one step of it equals the classic RK4
    formula applied to the rotor's right-hand side by hand (in numpy), pitch end stops included."""
    from hgrbs import turbine as tb
    from hgrbs.integrators import ROTOR
    r = tb.Rotor()
    x0 = r.initialize(12.0).copy()
    U = np.array([12.0, 8000.0])
    h = 1e-3

    def f(x):
        return r.rhs(x, *U)

    k1 = f(x0)
    k2 = f(x0 + 0.5 * h * k1)
    k3 = f(x0 + 0.5 * h * k2)
    k4 = f(x0 + h * k3)
    want = x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    want[3] = min(max(want[3], 0.0), r.p["pitch_max"])
    got, n, ok = rk4_advance(ROTOR, x0, 0.0, h, h, r.P, U)
    assert ok and n == 1
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)
    x1 = r.advance(0.0, 2.5e-3, *U)          # Rotor.advance: equal sub-steps no longer than h
    assert np.all(np.isfinite(x1)) and x1[0] != x0[0]


def test_steps_never_pass_the_output_point_for_any_model():
    """The rotor's RK4 also lands exactly on t_end (its theta integrates omega_r - omega_g exactly when they
    are held: a pure check of where the integrator stopped).  State [omega_r, theta, pitch, integral], the
    gearbox side's speed omega_g = n_in / ratio_up an input (the loop closed through the gear stage)."""
    import math
    from hgrbs import turbine as tb
    from hgrbs.integrators import ROTOR
    r = tb.Rotor()
    x0 = np.array([2.0, 0.0, 0.0, 0.0, 0.0])
    P = r.P.copy()
    from hgrbs.turbine.rotor_model import R_AR3, R_KSHAFT, R_CSHAFT, R_KP, R_KI
    P[[R_AR3, R_KSHAFT, R_CSHAFT, R_KP, R_KI]] = 0.0          # nothing accelerates: omega held
    n_in = 1.5 * r.p["ratio_up"] * 30.0 / math.pi              # omega_g = 1.5 rad/s
    y, n, ok = rk4_advance(ROTOR, x0, 0.0, 1.234567e-3, 5e-4, P, np.array([0.0, n_in]))
    assert ok and n == 3
    assert y[1] == pytest.approx(0.5 * 1.234567e-3, rel=1e-12)


def test_unknown_model_id_is_refused(setup):
    P, u, y0, _ = setup
    with pytest.raises(ValueError, match="model"):
        rk4_advance(7, y0, 0.0, 1e-4, 2e-5, P, u)


def test_dp5_meets_its_tolerance(setup):
    """The global error stays within a small multiple of the requested tolerance and falls with it."""
    P, u, y0, ref = setup
    atol = 1e-12
    errs = []
    for rtol in (1e-5, 1e-7):
        y, h, nacc, nrej, ok = dp5_advance(GEAR_STAGE, y0, 0.0, T, 1e-5, rtol, atol, 1e-3, P, u)
        assert ok and nacc > 10
        scaled = np.abs(y - ref)[:N_DOF] / (atol + rtol * np.abs(ref[:N_DOF]))
        print(f"rtol={rtol}: steps {nacc} (+{nrej} rejected), max scaled global error {scaled.max():.3g}")
        assert scaled.max() < 20.0
        errs.append(np.max(np.abs(y - ref)[:N_DOF]))
    assert errs[1] < errs[0] / 20.0


def test_steps_never_pass_the_output_point(ref_model, ref_static):
    """A span that is not a multiple of h ends exactly at t_end; DP5 likewise."""
    u = ref_model.inputs()
    m0 = GearStage(solver=SolverSettings(ramp=0.0))      # rk4_advance has no clean-start ramp
    y1 = m0.advance(ref_static.y, 0.0, 1.234567e-4, u)
    h = m0.step_size(u)                 # solver.h = 0: the automatic step, 5e-5 s at 500 r/min
    assert h == 5e-5
    y2, n, _ = rk4_advance(GEAR_STAGE, ref_static.y, 0.0, 1.234567e-4, h, m0.P, u)
    assert n == 3
    assert_ulps(y1, y2)
    # the phase integrates omega_1 exactly (constant input): it tells where the integrator stopped
    assert y1[-1] == pytest.approx(500 * np.pi / 30 * 1.234567e-4, rel=1e-13)
    m = GearStage(solver=SolverSettings(method="DP5", rtol=1e-6))
    y3 = m.advance(ref_static.y, 0.0, 1.234567e-4, u)
    assert y3[-1] == pytest.approx(500 * np.pi / 30 * 1.234567e-4, rel=1e-13)


def test_non_finite_state_is_reported(ref_model, ref_static):
    from hgrbs import IntegrationError
    u = ref_model.inputs()
    y = ref_static.y.copy()
    y[30] = np.inf
    with pytest.raises(IntegrationError, match="finite"):
        ref_model.advance(y, 0.0, 1e-4, u)


def test_solver_settings_are_validated():
    with pytest.raises(ParameterError, match="solver.method"):
        SolverSettings(method="Euler")
    with pytest.raises(ParameterError, match=r"solver\.h.*-1"):
        SolverSettings(h=-1.0)


def test_library_run_equals_stepwise_advance(ref_model, ref_static):
    """simulate() records through a compiled loop; it must equal advance() called at every output point."""
    u = ref_model.inputs()
    res = ref_model.simulate(0.01, 1e-4, u=u, y0=ref_static.y)
    y = ref_static.y.copy()
    t = res.t
    for k in range(len(t) - 1):
        y = ref_model.advance(y, t[k], t[k + 1], u)
    assert_ulps(res.y_final, y)
    from hgrbs import kernel
    assert_ulps(res.data[-1], kernel.outputs(t[-1], y, *ref_model.excitation(t[-1], u)))   # the clean start's


@pytest.mark.parametrize("variant", [False, True])
@pytest.mark.parametrize("solver", [SolverSettings(), SolverSettings(method="DP5"), SolverSettings(ramp=2e-3)])
def test_the_one_call_communication_step_is_advance_outputs_and_statistics(variant, solver):
    """communication_step (the FMU's doStep) writes in place exactly what advance, the outputs and the
    statistics of the same step give, to the rounding of two compiled paths (tests/_compare.py), for both
    models (automatic RK4, DP5, a clean start); the variant's interval-mean speeds are the terminal angles'
    increments over the step / H."""
    from hgrbs import GearStageDrivetrain, kernel
    from hgrbs.statistics import N_STAT
    if variant:
        m = GearStageDrivetrain(solver=solver)
        u = m.inputs()
        y = m.start(500.0, u)
        base, outputs = m.base, kernel.outputs_drivetrain_into
    else:
        m = GearStage(solver=solver)
        u = m.inputs()
        y = m.static_equilibrium(u).y
        base, outputs = m, kernel.outputs_into
    n_out = len(m.OUTPUT_NAMES) if variant else len(m.outputs(0.0, y, u))
    ya, out_a, st_a = y.copy(), np.empty(n_out), np.empty(N_STAT)
    yb, out_b, st_b = y.copy(), np.empty(n_out), np.empty(N_STAT)
    h_next = base.h_next
    for k in range(4):
        t, t_end = k * 1e-3, (k + 1) * 1e-3
        m.communication_step(ya, t, t_end, u, out_a, st_a)
        base.h_next, h_after = h_next, base.h_next          # the same DP5 step memory for the second path
        phi0 = kernel.terminal_angle_in(yb), kernel.terminal_angle_out(yb, base.params.ratio)
        yb = m.advance(yb, t, t_end, u, st_b)
        h_next = base.h_next
        assert h_next == h_after
        outputs(t_end, yb, *base.excitation(t_end, u), out_b, np.empty(N_DOF), np.empty(12))
        if variant:                     # the interval-mean speeds over the step (phi_in, phi_out increments / H)
            kernel.interval_means_into(*phi0, yb, t_end - t, base.params.ratio, out_b)
        assert_ulps(ya, yb)
        assert_ulps(out_a, out_b)
        assert_ulps(st_a, st_b)
        yb = ya.copy()                       # the next step from one state: the rounding does not add up
