"""The compiled kernel agrees with the plain numpy reference; the Butcher tableaus have their identities."""
import numpy as np
import pytest

from hgrbs import GearStage, Parameters
from hgrbs.dofs import N_DOF, N_STATE, PHI
from hgrbs.integrators import (DP5_A, DP5_B, DP5_BHAT, DP5_C, DP5_E, RK4_A, RK4_B, RK4_C)
from hgrbs.reference import rhs_ref, forces_ref


def _random_states(static_y, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        y = static_y.copy()
        y[:N_DOF] += rng.normal(0.0, 3e-5, N_DOF)
        y[N_DOF:2 * N_DOF] += rng.normal(0.0, 2e-2, N_DOF)
        y[PHI] = rng.uniform(0.0, 200.0)
        yield y, rng.uniform(0.0, 3.0)


@pytest.mark.parametrize("overrides", [
    {},
    {"clearance_model": 1, "mesh.base_helix": 0},
    {"rho_1": 1e-4, "rho_2": 0.0, "n_in": 700.0, "bearing2.gamma_0": 0.0, "mesh.alpha_1": 0.3},
    {"bearing3.N_b": 16, "bearing1.N_b": 3, "mesh.e_0": 2e-6, "torque.phi": 0.4},
])
def test_kernel_equals_numpy_reference(ref_static, overrides):
    p = Parameters(overrides)
    m = GearStage(p)
    u = m.inputs()
    for y, t in _random_states(ref_static.y, 5, seed=len(overrides)):
        a = m.rhs(t, y, u)
        b = rhs_ref(p, t, y, u)
        scale = np.abs(b) + 1e-10 * np.max(np.abs(b[N_DOF:]))
        assert np.max(np.abs(a - b) / scale) < 1e-10
        out = m.outputs(t, y, u)
        f, Fb, F, delta, T1 = forces_ref(p, t, y, u)
        np.testing.assert_allclose(out[22:34], Fb.ravel(), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(out[34:37], [F, delta, T1 / p.ratio], rtol=1e-10)
        # the shaft torques and the dynamic transmission error (appended outputs), from the DOFs by name
        from hgrbs.dofs import DOF, OUTPUT
        q, v = y[:N_DOF], y[N_DOF:2 * N_DOF]
        th = {n: (q[DOF[n]], v[DOF[n]]) for n in ("input.theta", "gear1.theta", "gear2.theta", "load.theta")}
        T_s1 = (p["shaft1.k_t"] * (th["input.theta"][0] - th["gear1.theta"][0])
                + p["shaft1.c_t"] * (th["input.theta"][1] - th["gear1.theta"][1]))
        T_s2 = (p["shaft2.k_t"] * (th["gear2.theta"][0] - th["load.theta"][0])
                + p["shaft2.c_t"] * (th["gear2.theta"][1] - th["load.theta"][1]))
        dte = p.base_radius(1) * th["gear1.theta"][0] - p.base_radius(2) * th["gear2.theta"][0]
        for name, want in (("shaft1.T", T_s1), ("shaft2.T", T_s2), ("mesh.DTE", dte)):
            assert out[OUTPUT[name]] == pytest.approx(want, rel=1e-10), name
        # and they agree with the reference's torsional forces: f_theta_d = T1 - T_s1, f_theta_l = T_s2 - T1/i
        assert out[OUTPUT["shaft1.T"]] == pytest.approx(T1 - f[DOF["input.theta"]], rel=1e-9)
        assert out[OUTPUT["shaft2.T"]] == pytest.approx(f[DOF["load.theta"]] + T1 / p.ratio, rel=1e-9)


def test_new_outputs_are_appended():
    """Value references are append-only: the three outputs added with the drivetrain variant come last."""
    from hgrbs.dofs import OUTPUT_NAMES, OUTPUT_UNITS
    assert OUTPUT_NAMES[-3:] == ("shaft1.T", "shaft2.T", "mesh.DTE")
    assert OUTPUT_NAMES[34:38] == ("mesh.F", "mesh.delta", "T_out", "n_out")
    assert [OUTPUT_UNITS[n] for n in OUTPUT_NAMES[-3:]] == ["N.m", "N.m", "m"]


def test_eccentric_mass_matrix_is_solved_not_dropped(ref_static):
    """With rho > 0 the theta accelerations feed the lateral ones: dropping the coupling changes them."""
    p = Parameters({"rho_1": 1e-3, "rho_2": 1e-3})
    m = GearStage(p)
    u = m.inputs()
    y = ref_static.y.copy()
    y[PHI] = 0.7
    a = m.rhs(0.0, y, u)
    b = rhs_ref(p, 0.0, y, u)
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12 * np.max(np.abs(b)))
    u0 = u.copy()
    u0[2:] = 0.0
    assert np.max(np.abs(a - m.rhs(0.0, y, u0))) > 1e-3 * np.max(np.abs(a[N_DOF:]))


def _check_tableau(A, b, c, order):
    s = len(b)
    assert A.shape == (s, s)
    assert np.allclose(np.triu(A), 0.0), "explicit: A strictly lower triangular"
    np.testing.assert_allclose(A.sum(axis=1), c, atol=1e-15)   # row-sum condition
    # order conditions up to 4 (the ones that exist for 1..4), plus the bushy trees for 5
    conds = {1: [(b.sum(), 1.0)],
             2: [(b @ c, 1 / 2)],
             3: [(b @ c ** 2, 1 / 3), (b @ A @ c, 1 / 6)],
             4: [(b @ c ** 3, 1 / 4), (b @ (c * (A @ c)), 1 / 8), (b @ A @ c ** 2, 1 / 12), (b @ A @ A @ c, 1 / 24)],
             5: [(b @ c ** 4, 1 / 5), (b @ A @ c ** 3, 1 / 20), (b @ A @ A @ A @ c, 1 / 120),
                 (b @ (c ** 2 * (A @ c)), 1 / 10), (b @ ((A @ c) ** 2), 1 / 20)]}
    for k in range(1, order + 1):
        for got, want in conds[k]:
            assert got == pytest.approx(want, abs=1e-14), f"order-{k} condition"


def test_rk4_tableau():
    _check_tableau(RK4_A, RK4_B, RK4_C, 4)
    # and not of order 5: the bushy condition fails
    assert RK4_B @ RK4_C ** 4 != pytest.approx(1 / 5, abs=1e-6)


def test_dp5_tableau():
    _check_tableau(DP5_A, DP5_B, DP5_C, 5)
    _check_tableau(DP5_A, DP5_BHAT, DP5_C, 4)
    np.testing.assert_allclose(DP5_A[-1], DP5_B, atol=0)   # FSAL: the last stage is f(t + h, y_new)
    np.testing.assert_allclose(DP5_E, DP5_B - DP5_BHAT)
    assert abs(DP5_E.sum()) < 1e-15


def test_balls_of_the_driven_shaft_orbit_backwards():
    """Eq. 12 with sigma: bearing 1's ball angle grows with the phase, bearing 3's falls (the driven shaft turns
    clockwise in the x-y frame); the ball-pass rate |d phi / d Phi| is r/(R + r) (times the ratio) either way."""
    from hgrbs.dofs import BEARING_ORBIT
    from hgrbs.reference import ball_angles
    p = Parameters()
    assert BEARING_ORBIT == (1.0, 1.0, -1.0, -1.0)
    y0 = np.zeros(N_STATE)
    y1 = y0.copy()
    y1[PHI] = 0.1
    for j, sense, rate in ((1, 1, p.cage_ratio(1)), (2, 1, p.cage_ratio(2)),
                           (3, -1, p.ratio * p.cage_ratio(3)), (4, -1, p.ratio * p.cage_ratio(4))):
        d = ball_angles(p, j, y1) - ball_angles(p, j, y0)
        np.testing.assert_allclose(d, sense * rate * 0.1, rtol=1e-12)


@pytest.mark.parametrize("j", [1, 3])
def test_kernel_ball_sense_matches_reference(ref_static, j):
    """The kernel's bearing load at a nonzero phase equals the reference's with sigma, and differs from the
    load with the balls orbiting the other way (so the comparison above could fail on sigma)."""
    from hgrbs.dofs import BEARING_X
    from hgrbs.reference import bearing_load_ref, ball_angles
    p = Parameters({"bearing1.N_b": 5, "bearing3.N_b": 5})   # few balls: the load ripples strongly with phi
    m = GearStage(p)
    u = m.inputs()
    rng = np.random.default_rng(j)
    for _ in range(5):
        y = ref_static.y.copy()
        y[PHI] = rng.uniform(0.3, 50.0)
        out = m.outputs(0.0, y, u)
        got = out[22 + 3 * (j - 1):22 + 3 * j]
        xyz = y[BEARING_X[j - 1]:BEARING_X[j - 1] + 3]
        phi = ball_angles(p, j, y)
        np.testing.assert_allclose(got, bearing_load_ref(p, j, phi, xyz), rtol=1e-10, atol=1e-6)
        nb = p[f"bearing{j}.N_b"]
        flipped = 2 * (2 * np.pi * np.arange(nb) / nb) - phi        # the orbit angle with the other sign
        other = bearing_load_ref(p, j, flipped, xyz)
        assert np.max(np.abs(got - other)) > 1e-3 * np.max(np.abs(got))
