"""Plain numpy reference of the right-hand side, written apart from the compiled kernel: the tests check the
kernel against it, and the linearisation (``GearStage.linearize``) and the energy outputs take its mass matrix
and energies (run once per linearisation, not per step, so its speed does not matter).

It reads the :class:`Parameters` directly (not the packed vector), assembles the full 22x22 mass matrix and
solves it with ``numpy.linalg.solve``, and evaluates all balls of a bearing as arrays: the same equations
(MODEL.md) by a different route, so an error in one is unlikely to be repeated in the other.  It also gives
the total mechanical energy used by the energy-balance test.
"""
from __future__ import annotations

import math

import numpy as np

from .dofs import (BEARING_ORBIT, DOF, DRIVETRAIN_INPUT_NAMES, E_BALL, E_DISS, E_PORT, N_DOF, N_STATE_DRIVETRAIN,
                   RS_ELOSS, RS_TW, RS_W, RS_WAERO,
                   OMEGA, PHI, INPUT_NAMES)
from .params import Parameters

_SPANS = [  # (bearing, gear) pairs joined by a shaft span
    (1, 1), (2, 1), (3, 2), (4, 2)]


def _geometry(p: Parameters):
    psi = p["mesh.alpha_1"] - p.alpha_t
    tb = math.tan(p.beta_b) if p["mesh.base_helix"] == 1 else math.tan(p["mesh.beta"])
    return p.base_radius(1), p.base_radius(2), math.cos(psi), math.sin(psi), tb


def ball_angles(p: Parameters, j: int, y, variant: bool = False) -> np.ndarray:
    """Eq. 12: angles phi_k of the balls of bearing j (1..4) at state y, sigma_j r/(R + r) times the angle of
    the bearing's shaft plus the ball offsets; sigma_j = dofs.BEARING_ORBIT[j - 1] (the balls orbit in their
    own shaft's sense: -1 on the driven shaft, which turns clockwise).  The shaft's angle is the nominal one
    (base model) or, in the drivetrain variant, the absolute angle of its gear (Phi + theta1, i Phi + theta2)."""
    shaft_phase = y[PHI] if j <= 2 else y[PHI] * p.ratio
    if variant:
        shaft_phase = shaft_phase + y[DOF["gear1.theta" if j <= 2 else "gear2.theta"]]
    nb = p[f"bearing{j}.N_b"]
    return BEARING_ORBIT[j - 1] * p.cage_ratio(j) * shaft_phase + 2.0 * np.pi * np.arange(nb) / nb


def bearing_load_ref(p: Parameters, j: int, phi, xyz) -> np.ndarray:
    """Eq. 20 for bearing j (1..4), all balls (at the angles phi, ball_angles) at once."""
    b = f"bearing{j}."
    d_b, a0, g0 = p[b + "d_b"], p[b + "alpha_0"], p[b + "gamma_0"]
    A0 = p[b + "f_i"] * d_b + p[b + "f_o"] * d_b - d_b
    A = A0 if p["clearance_model"] == 0 else A0 + g0
    s = p[b + "axial_sense"]
    x, y, z = xyz
    u = A * math.sin(a0) + s * z
    v = A * math.cos(a0) + x * np.cos(phi) + y * np.sin(phi)
    S = np.hypot(u, v)
    d = S - A0 - g0
    Q = p[b + "K_c"] * np.where(d > 0, np.abs(d) ** 1.5, 0.0)
    cosa, sina = v / S, u / S
    return np.array([np.sum(Q * cosa * np.cos(phi)), np.sum(Q * cosa * np.sin(phi)), s * np.sum(Q * sina)])


def _phases(p, y, u, variant=False):
    """Nominal (frame) speeds and the two gears' absolute angles; the variant's frame speed is the state."""
    w1 = y[OMEGA] if variant else 2 * math.pi * u[1] / 60.0
    w2 = w1 * p.ratio
    ph1 = y[PHI] + y[DOF["gear1.theta"]]
    ph2 = y[PHI] * p.ratio + y[DOF["gear2.theta"]]
    return w1, w2, ph1, ph2


def mass_matrix(p: Parameters, y, u, variant: bool = False) -> np.ndarray:
    _, _, ph1, ph2 = _phases(p, y, u, variant)
    rho1, rho2 = u[2], u[3]
    M = np.zeros((N_DOF, N_DOF))
    M[DOF["input.theta"], DOF["input.theta"]] = p["input.J"]
    M[DOF["load.theta"], DOF["load.theta"]] = p["load.J"]
    for j in range(1, 5):
        for c in "xyz":
            M[DOF[f"bearing{j}.{c}"], DOF[f"bearing{j}.{c}"]] = p[f"bearing{j}.m"]
    for g, rho, ph, sgn in ((1, rho1, ph1, 1.0), (2, rho2, ph2, -1.0)):
        m, J = p[f"gear{g}.m"], p[f"gear{g}.J"]
        ix, iy, iz, it = (DOF[f"gear{g}.{c}"] for c in ("x", "y", "z", "theta"))
        M[ix, ix] = M[iy, iy] = M[iz, iz] = m
        M[it, it] = J + m * rho * rho
        # kinetic energy of the centroid x_g = x + rho cos(phi), y_g = y + sgn rho sin(phi)
        M[ix, it] = M[it, ix] = -m * rho * math.sin(ph)
        M[iy, it] = M[it, iy] = sgn * m * rho * math.cos(ph)
    return M


def _mesh(p, t, y, u, variant=False):
    rb1, rb2, cpsi, spsi, tb = _geometry(p)
    w1, w2, ph1, ph2 = _phases(p, y, u, variant)
    rho1, rho2 = u[2], u[3]
    q, v = y[:N_DOF], y[N_DOF:2 * N_DOF]
    D, V = (lambda n: q[DOF[n]]), (lambda n: v[DOF[n]])
    xg1, yg1 = D("gear1.x") + rho1 * math.cos(ph1), D("gear1.y") + rho1 * math.sin(ph1)
    xg2, yg2 = D("gear2.x") + rho2 * math.cos(ph2), D("gear2.y") - rho2 * math.sin(ph2)
    W1, W2 = w1 + V("gear1.theta"), w2 + V("gear2.theta")
    vxg1, vyg1 = V("gear1.x") - rho1 * math.sin(ph1) * W1, V("gear1.y") + rho1 * math.cos(ph1) * W1
    vxg2, vyg2 = V("gear2.x") - rho2 * math.sin(ph2) * W2, V("gear2.y") - rho2 * math.cos(ph2) * W2
    z1 = p["gear1.teeth"]
    # the variant's transmission error turns with gear 1's absolute angle phi1 = Phi + theta1
    mesh_phase = z1 * (ph1 if variant else y[PHI]) + p["mesh.phi_e"]
    e = p["mesh.e_0"] + p["mesh.e_r"] * math.sin(mesh_phase)
    edot = p["mesh.e_r"] * math.cos(mesh_phase) * z1 * (W1 if variant else w1)
    delta = (rb1 * D("gear1.theta") - rb2 * D("gear2.theta") + (xg1 - xg2) * cpsi + (yg1 - yg2) * spsi
             + (D("gear1.z") - D("gear2.z")) * tb - e)
    ddelta = (rb1 * V("gear1.theta") - rb2 * V("gear2.theta") + (vxg1 - vxg2) * cpsi + (vyg1 - vyg2) * spsi
              + (V("gear1.z") - V("gear2.z")) * tb - edot)
    return delta, ddelta


def forces_ref(p: Parameters, t: float, y, u, variant: bool = False):
    """Generalised forces, bearing loads (4x3), mesh force, deflection and input torque; ``variant``: the
    drivetrain variant (u = [T_in, T_load, rho_1, rho_2], no torque fluctuation, -T_load on the output
    terminal, frame speed y[OMEGA], excitation phases from absolute angles)."""
    rb1, rb2, cpsi, spsi, tb = _geometry(p)
    w1, w2, ph1, ph2 = _phases(p, y, u, variant)
    rho1, rho2 = u[2], u[3]
    q, v = y[:N_DOF], y[N_DOF:2 * N_DOF]
    f = np.zeros(N_DOF)
    delta, ddelta = _mesh(p, t, y, u, variant)
    F = p["mesh.k"] * delta + p["mesh.c"] * ddelta
    # mesh: generalised force -F d(delta)/dq (delta is linear in q except through the centroids)
    grad = np.zeros(N_DOF)
    grad[DOF["gear1.theta"]], grad[DOF["gear2.theta"]] = rb1, -rb2
    grad[DOF["gear1.x"]], grad[DOF["gear2.x"]] = cpsi, -cpsi
    grad[DOF["gear1.y"]], grad[DOF["gear2.y"]] = spsi, -spsi
    grad[DOF["gear1.z"]], grad[DOF["gear2.z"]] = tb, -tb
    f -= F * grad
    if variant:
        T1, T_load = u[0], u[1]
    else:
        T1 = u[0] + p["torque.T_r"] * math.sin(p["torque.omega"] * t + p["torque.phi"])
        T_load = T1 / p.ratio
    f[DOF["input.theta"]] += T1
    f[DOF["load.theta"]] -= T_load
    for (a, b, k, c) in (("input.theta", "gear1.theta", "shaft1.k_t", "shaft1.c_t"),
                         ("gear2.theta", "load.theta", "shaft2.k_t", "shaft2.c_t")):
        s = p[k] * (q[DOF[a]] - q[DOF[b]]) + p[c] * (v[DOF[a]] - v[DOF[b]])
        f[DOF[a]] -= s
        f[DOF[b]] += s
    g = p["g"]
    for gi, rho, ph, W, sgn in ((1, rho1, ph1, w1 + v[DOF["gear1.theta"]], 1.0),
                                (2, rho2, ph2, w2 + v[DOF["gear2.theta"]], -1.0)):
        m = p[f"gear{gi}.m"]
        f[DOF[f"gear{gi}.y"]] -= m * g
        f[DOF[f"gear{gi}.x"]] += m * rho * W * W * math.cos(ph)
        f[DOF[f"gear{gi}.y"]] += sgn * m * rho * W * W * math.sin(ph)
    Fb = np.zeros((4, 3))
    for j, gi in _SPANS:
        ib = [DOF[f"bearing{j}.{c}"] for c in "xyz"]
        ig = [DOF[f"gear{gi}.{c}"] for c in "xyz"]
        Fb[j - 1] = bearing_load_ref(p, j, ball_angles(p, j, y, variant), q[ib])
        for n, c in enumerate("xyz"):
            s = (p[f"bearing{j}.k_s{c}"] * (q[ib[n]] - q[ig[n]])
                 + p[f"bearing{j}.c_s{c}"] * (v[ib[n]] - v[ig[n]]))
            f[ib[n]] -= s + p[f"bearing{j}.c"] * v[ib[n]] + Fb[j - 1, n]
            f[ig[n]] += s
        f[ib[1]] -= p[f"bearing{j}.m"] * g
    return f, Fb, F, delta, T1


def rhs_ref(p: Parameters, t: float, y, u) -> np.ndarray:
    """dy/dt at (t, y) for inputs u = [T_in, n_in, rho_1, rho_2] (dofs.INPUT_NAMES)."""
    assert len(u) == len(INPUT_NAMES)
    f, *_ = forces_ref(p, t, y, u)
    dy = np.empty_like(y, dtype=float)
    dy[:N_DOF] = y[N_DOF:2 * N_DOF]
    dy[N_DOF:2 * N_DOF] = np.linalg.solve(mass_matrix(p, y, u), f)
    dy[PHI] = 2 * math.pi * u[1] / 60.0
    return dy


def potential_ref(p: Parameters, t: float, y, u, variant: bool = False) -> float:
    """Elastic and gravity potential: springs, mesh 1/2 k_m delta^2, Hertz contacts 2/5 K_c delta^5/2 and the
    weights (the base's or, with ``variant``, the drivetrain variant's ball and mesh phases)."""
    q = y[:N_DOF]
    delta, _ = _mesh(p, t, y, u, variant=variant)
    V = 0.5 * p["mesh.k"] * delta ** 2
    V += 0.5 * p["shaft1.k_t"] * (q[DOF["input.theta"]] - q[DOF["gear1.theta"]]) ** 2
    V += 0.5 * p["shaft2.k_t"] * (q[DOF["gear2.theta"]] - q[DOF["load.theta"]]) ** 2
    g = p["g"]
    for j, gi in _SPANS:
        for c in "xyz":
            V += 0.5 * p[f"bearing{j}.k_s{c}"] * (q[DOF[f"bearing{j}.{c}"]] - q[DOF[f"gear{gi}.{c}"]]) ** 2
        V += p[f"bearing{j}.m"] * g * q[DOF[f"bearing{j}.y"]]
        b = f"bearing{j}."
        d_b, a0, g0 = p[b + "d_b"], p[b + "alpha_0"], p[b + "gamma_0"]
        A0 = (p[b + "f_i"] + p[b + "f_o"] - 1.0) * d_b
        A = A0 if p["clearance_model"] == 0 else A0 + g0
        phi = ball_angles(p, j, y, variant=variant)
        x, yy, z = (q[DOF[f"bearing{j}.{c}"]] for c in "xyz")
        S = np.hypot(A * math.sin(a0) + p[b + "axial_sense"] * z, A * math.cos(a0) + x * np.cos(phi) + yy * np.sin(phi))
        V += 0.4 * p[b + "K_c"] * np.sum(np.maximum(S - A0 - g0, 0.0) ** 2.5)
    for gi in (1, 2):
        V += p[f"gear{gi}.m"] * g * q[DOF[f"gear{gi}.y"]]
    return float(V)


def energy_ref(p: Parameters, t: float, y, u) -> float:
    """Total mechanical energy for the conservative case (n_in = 0, no damping, no excitation):
    kinetic energy of the vibration, springs, mesh, Hertz contacts (2/5 K_c delta^2.5), gravity and the
    potential of the constant end torques."""
    q, v = y[:N_DOF], y[N_DOF:2 * N_DOF]
    T = 0.5 * v @ mass_matrix(p, y, u) @ v
    V = potential_ref(p, t, y, u)
    T1 = u[0] + p["torque.T_r"] * math.sin(p["torque.omega"] * t + p["torque.phi"])
    V += -T1 * q[DOF["input.theta"]] + T1 / p.ratio * q[DOF["load.theta"]]
    return float(T + V)


# ---- the drivetrain variant -----------------------------------------------------------------------------
_DAMPERS_T = (("input.theta", "gear1.theta", "shaft1.c_t"), ("gear2.theta", "load.theta", "shaft2.c_t"))


def absolute_speeds(p: Parameters, y) -> dict[str, float]:
    """Absolute angular speeds [rad/s] of the variant's four torsional DOFs, r Omega + theta'."""
    v = y[N_DOF:2 * N_DOF]
    r = {"input.theta": 1.0, "gear1.theta": 1.0, "gear2.theta": p.ratio, "load.theta": p.ratio}
    return {n: r[n] * y[OMEGA] + v[DOF[n]] for n in r}


def _ball_pass_power_ref(p: Parameters, y) -> float:
    """sum_j sum_k dV_j/dphi_k phi_k', ball by ball (V_j = sum_k 2/5 K_c delta_k^5/2)."""
    q = y[:N_DOF]
    w = absolute_speeds(p, y)
    total = 0.0
    for j in range(1, 5):
        b = f"bearing{j}."
        d_b, a0, g0 = p[b + "d_b"], p[b + "alpha_0"], p[b + "gamma_0"]
        A0 = p[b + "f_i"] * d_b + p[b + "f_o"] * d_b - d_b
        A = A0 if p["clearance_model"] == 0 else A0 + g0
        x, yy, z = (q[DOF[f"{b}{c}"]] for c in "xyz")
        phi = ball_angles(p, j, y, variant=True)
        u = A * math.sin(a0) + p[b + "axial_sense"] * z
        v = A * math.cos(a0) + x * np.cos(phi) + yy * np.sin(phi)
        S = np.hypot(u, v)
        d = np.maximum(S - A0 - g0, 0.0)
        dV_dphi = p[b + "K_c"] * d ** 1.5 * (v / S) * (-x * np.sin(phi) + yy * np.cos(phi))
        phidot = BEARING_ORBIT[j - 1] * p.cage_ratio(j) * w["gear1.theta" if j <= 2 else "gear2.theta"]
        total += float(np.sum(dV_dphi)) * phidot
    return total


def _dissipation_ref(p: Parameters, t, y, u) -> float:
    v = y[N_DOF:2 * N_DOF]
    _, ddelta = _mesh(p, t, y, u, variant=True)
    D = p["mesh.c"] * ddelta ** 2
    for a, b, c in _DAMPERS_T:
        D += p[c] * (v[DOF[a]] - v[DOF[b]]) ** 2
    for j, gi in _SPANS:
        for c in "xyz":
            vb = v[DOF[f"bearing{j}.{c}"]]
            D += p[f"bearing{j}.c_s{c}"] * (vb - v[DOF[f"gear{gi}.{c}"]]) ** 2 + p[f"bearing{j}.c"] * vb ** 2
    return float(D)


def rotor_side_torque_ref(rs: dict, p: Parameters, y) -> tuple[float, float]:
    """(low-speed shaft torque, its gearbox side's speed) of the variant's rotor side (rotor.inside = 1),
    from the values by name: k theta_s + c (omega_r - omega_in / ratio_up)."""
    wg = absolute_speeds(p, y)["input.theta"] / rs["upstream.ratio"]
    return rs["lss.k"] * y[RS_TW] + rs["lss.c"] * (y[RS_W] - wg), wg


def rhs_drivetrain_ref(p: Parameters, t: float, y, u, rotor_side: dict | None = None) -> np.ndarray:
    """dy/dt of the drivetrain variant (state dofs.N_STATE_DRIVETRAIN, u = [T_in, T_load, rho_1, rho_2,
    T_aero]); ``rotor_side`` (variant_parameters.csv's rotor.inside, rotor.J, lss.k, lss.c, upstream.ratio,
    upstream.eta by name) with rotor.inside = 1: the rotor side inside, T_in the shaft's torque through the
    upstream stages, eta T_s / ratio_up."""
    assert len(u) == len(DRIVETRAIN_INPUT_NAMES) and len(y) == N_STATE_DRIVETRAIN
    u = np.array(u, dtype=float)
    inside = rotor_side is not None and int(rotor_side["rotor.inside"]) == 1
    if inside:
        Ts, wg = rotor_side_torque_ref(rotor_side, p, y)
        u[0] = rotor_side["upstream.eta"] * Ts / rotor_side["upstream.ratio"]
    f, *_ = forces_ref(p, t, y, u, variant=True)
    dy = np.zeros_like(y, dtype=float)
    dy[:N_DOF] = y[N_DOF:2 * N_DOF]
    dy[N_DOF:2 * N_DOF] = np.linalg.solve(mass_matrix(p, y, u, variant=True), f)
    dy[PHI] = y[OMEGA]
    w = absolute_speeds(p, y)
    dy[E_PORT] = u[0] * w["input.theta"] - u[1] * w["load.theta"]
    dy[E_DISS] = _dissipation_ref(p, t, y, u)
    dy[E_BALL] = _ball_pass_power_ref(p, y)
    if inside:
        dy[RS_W] = (u[4] - Ts) / rotor_side["rotor.J"]
        dy[RS_TW] = y[RS_W] - wg
        dy[RS_WAERO] = u[4] * y[RS_W]
        dy[RS_ELOSS] = rotor_side["lss.c"] * (y[RS_W] - wg) ** 2 + (1 - rotor_side["upstream.eta"]) * Ts * wg
    return dy


def energy_drivetrain_ref(p: Parameters, t: float, y, u) -> float:
    """Mechanical energy of the variant: kinetic energy with the absolute speeds (each gear's centroid and its
    rotation about it), springs, mesh 1/2 k_m delta^2, Hertz contacts 2/5 K_c delta^5/2 and gravity.  The port
    torques are not potentials here: their work is the state E_PORT.  Balance (rho = e_r = 0):
    W_port + W_ball = Delta(energy) + E_diss."""
    v = y[N_DOF:2 * N_DOF]
    w = absolute_speeds(p, y)
    _, _, ph1, ph2 = _phases(p, y, u, variant=True)
    T = 0.5 * p["input.J"] * w["input.theta"] ** 2 + 0.5 * p["load.J"] * w["load.theta"] ** 2
    for j in range(1, 5):
        T += 0.5 * p[f"bearing{j}.m"] * sum(v[DOF[f"bearing{j}.{c}"]] ** 2 for c in "xyz")
    for gi, rho, ph, sgn in ((1, u[2], ph1, 1.0), (2, u[3], ph2, -1.0)):
        m, J = p[f"gear{gi}.m"], p[f"gear{gi}.J"]
        W = w[f"gear{gi}.theta"]
        vx = v[DOF[f"gear{gi}.x"]] - rho * W * math.sin(ph)
        vy = v[DOF[f"gear{gi}.y"]] + sgn * rho * W * math.cos(ph)
        T += 0.5 * m * (vx ** 2 + vy ** 2 + v[DOF[f"gear{gi}.z"]] ** 2) + 0.5 * J * W ** 2
    # the potential: the base's, without the end torques' work, at the variant's ball and mesh phases
    V = potential_ref(p, t, y, u, variant=True)
    return float(T + V)
