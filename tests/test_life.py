"""Life of the stage's bearings and gears (hgrbs.life): ISO 281 C by hand, L10 and Miner, the ball-load
(Lundberg-Palmgren) life against its closed form, ISO 6336 factors by hand, bad input refused."""
import math

import numpy as np
import pytest

from hgrbs import Parameters
from hgrbs import life
from hgrbs.layout import pack

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def p():
    return Parameters()


def test_dynamic_load_rating_by_hand(p):
    # bearing 1 (7226 size): D_w = 33.338 mm > 25.4 mm -> C = 3.647 b_m f_c (cos a)^0.7 Z^(2/3) D_w^1.4
    Dw, Dpw, a, Z = 33.338, 180.0, math.radians(25.0), 15
    x = Dw * math.cos(a) / Dpw                                    # 0.16786
    fc = 59.6 + (x - 0.16) / 0.02 * (59.9 - 59.6)                 # ISO 281 Table 2 rows 0.16 / 0.18
    C1 = 3.647 * 1.3 * fc * math.cos(a) ** 0.7 * Z ** (2 / 3) * Dw ** 1.4
    # bearing 3 (7220 size): D_w = 25.4 mm, not above 25.4 -> D_w^1.8
    Dw3, Dpw3, Z3 = 25.4, 140.0, 14
    x3 = Dw3 * math.cos(a) / Dpw3
    fc3 = 59.6 + (x3 - 0.16) / 0.02 * (59.9 - 59.6)
    C3 = 1.3 * fc3 * math.cos(a) ** 0.7 * Z3 ** (2 / 3) * Dw3 ** 1.8
    g = [life.BearingGeometry.of(p, j) for j in range(4)]
    print(f"\nC by hand: bearing 1/2 {C1:.1f} N, bearing 3/4 {C3:.1f} N; module {g[0].C:.1f}, {g[2].C:.1f}")
    assert g[0].C == pytest.approx(C1, rel=1e-12) and g[1].C == pytest.approx(C1, rel=1e-12)
    assert g[2].C == pytest.approx(C3, rel=1e-12) and g[3].C == pytest.approx(C3, rel=1e-12)
    # the two formulas meet at 25.4 mm (25.4^0.4 = 3.647 to 4 digits)
    lo = life.dynamic_load_rating(25.4e-3, 0.14, a, 14)
    hi = life.dynamic_load_rating(25.4e-3 * (1 + 1e-12), 0.14, a, 14)
    assert hi == pytest.approx(lo, rel=2e-4)


def test_dynamic_load_rating_against_catalogue(p):
    """NSK 7322A (d 110, D 240 mm, 30 deg): C_r = 220 kN (NSK bearing table, as listed at
    bearing-online.net, 'NSK Angular Contact Ball Bearings, A: contact angle of 30 deg, 7322A').  Its ball set
    is not published there; bearing 1 (D 230 mm class, 15 x 33.338 mm balls) at the same 30 deg is the
    nearest like-sized bearing we have: within 10 %."""
    C30 = life.dynamic_load_rating(p["bearing1.d_b"], p["bearing1.d_m"], math.radians(30.0), 15)
    print(f"\nbearing 1 geometry at 30 deg: C = {C30 / 1e3:.1f} kN vs NSK 7322A 220 kN ({C30 / 220e3 - 1:+.1%})")
    assert abs(C30 / 220e3 - 1) < 0.10


def test_equivalent_load_table():
    a = math.radians(25)
    P = life.equivalent_load([10e3, 10e3], [5e3, 10e3], a)      # F_a/F_r 0.5 <= e = 0.68; 1.0 > e
    assert P[0] == 10e3
    assert P[1] == pytest.approx(0.41 * 10e3 + 0.87 * 10e3, rel=1e-12)


def test_constant_load_l10_and_miner():
    C, P = 217_897.7, 31_856.1
    L10 = (C / P) ** 3
    assert life.l10(C, P) == pytest.approx(L10, rel=1e-12)
    # exactly L10 million revolutions at P consume 1
    assert life.miner_l10(C, np.full(4, P), np.full(4, L10 * 1e6 / 4)) == pytest.approx(1.0, rel=1e-12)


def test_two_level_miner_by_hand():
    C = 150e3
    P1, P2, n1, n2 = 20e3, 40e3, 3e8, 5e7
    by_hand = n1 / (1e6 * (C / P1) ** 3) + n2 / (1e6 * (C / P2) ** 3)
    assert life.miner_l10(C, [P1, P2], [n1, n2]) == pytest.approx(by_hand, rel=1e-12)


def _constant_history(p, st_out, t, n_in):
    from hgrbs.dofs import OUTPUT_NAMES
    return {n: np.full(t.shape, st_out[i]) for i, n in enumerate(OUTPUT_NAMES)}


def test_speed_step_weights_revolutions(p, ref_model, ref_static):
    """Constant loads, the speed stepping from 300 to 600 rpm halfway: the damage equals the revolutions at
    each speed over L10 (shaft 2 z1/z2 times faster)."""
    out = ref_model.outputs(0.0, ref_static.y)
    t = np.linspace(0.0, 2.0, 2001)
    n = np.where(t < 1.0 - 1e-12, 300.0, 600.0)
    sig = _constant_history(p, out, t, n)
    r = life.history_damage(p, t, sig, n, with_balls=False)
    rev1 = (300.0 * 1.0 + 600.0 * 1.0) / 60.0                      # the interval closed at t = 1 runs at 300
    for j in range(4):
        g = life.BearingGeometry.of(p, j)
        b = f"bearing{j + 1}."
        Peq = life.equivalent_load(math.hypot(sig[b + "F_x"][0], sig[b + "F_y"][0]), sig[b + "F_z"][0],
                                   g.alpha_0)
        revs = rev1 * (1 if j < 2 else p.ratio)
        assert r[f"bearing{j + 1}"]["damage"] == pytest.approx(revs / (1e6 * (g.C / Peq) ** 3), rel=1e-9)


def test_pure_axial_ball_life_closed_form(p):
    """x = y = 0 and an axial displacement: every ball carries the same load at the same angle; the ring
    lives from the balls equal the closed form, and the ISO 281 figure for the same axial force is reported
    beside it."""
    P = pack(p)
    geo = life.BearingGeometry.of(p, 0)
    Q, al = life.ball_loads(P, 0, [0.0], [0.0], [200e-6], [0.3])
    assert np.ptp(Q) < 1e-9 * Q.max() and np.ptp(al) < 1e-12
    Fa = float(geo.Z * Q[0, 0] * math.sin(al[0, 0]))
    at = life.BearingGeometry(0, geo.D_w, geo.D_pw, float(al[0, 0]), geo.Z, geo.f_i, geo.f_o)
    rate, _, _ = life.ring_life_rates(geo, Q, al)
    L_closed = life.pure_axial_life(at, Fa)
    assert 1.0 / rate[0] == pytest.approx(L_closed, rel=1e-12)
    L_iso = float(life.l10(geo.C, life.equivalent_load(0.0, Fa, geo.alpha_0)))
    print(f"\npure axial F_a = {Fa / 1e3:.1f} kN at loaded angle {math.degrees(al[0, 0]):.2f} deg: "
          f"balls {L_closed:.4g} vs ISO 281 {L_iso:.4g} million rev (ratio {L_closed / L_iso:.3f})")
    assert 0.3 < L_closed / L_iso < 3.0


def test_reference_case_ball_life_vs_iso281(p, ref_model, ref_static):
    """The static reference state held for 1 s: the ball-load life against ISO 281 (reported; the ratio is
    the load zone and the loaded contact angle, which P = X F_r + Y F_a only approximates)."""
    out = ref_model.outputs(0.0, ref_static.y)
    t = np.linspace(0.0, 1.0, 1001)
    sig = _constant_history(p, out, t, 500.0)
    r = life.history_damage(p, t, sig, 500.0)
    for j in range(1, 5):
        b = r[f"bearing{j}"]
        ratio = b["damage_balls"] / b["damage"]
        print(f"\nbearing{j}: L10h ISO 281 {b['L10h']:.0f} h, from the balls {b['L10h_balls']:.0f} h "
              f"(damage ratio balls/ISO {ratio:.3f}, load-weighted loaded angle "
              f"{math.degrees(b['alpha_loaded']):.1f} deg)")
        assert 0.2 < ratio < 5.0 and b["damage"] > 0


def test_iso6336_factors_by_hand(p):
    gf = life.gear_factors(p)
    mn, an, beta, b = 8e-3, math.radians(20), math.radians(10), 0.21
    at = math.atan(math.tan(an) / math.cos(beta))                           # 20.284 deg
    bb = math.atan(math.tan(beta) * math.cos(at))
    d1, d2 = mn * 100 / math.cos(beta), mn * 25 / math.cos(beta)            # 812.3, 203.1 mm
    rb1, rb2 = d1 / 2 * math.cos(at), d2 / 2 * math.cos(at)
    ra1, ra2 = d1 / 2 + mn, d2 / 2 + mn
    a = (d1 + d2) / 2
    eps_a = (math.sqrt(ra1 ** 2 - rb1 ** 2) + math.sqrt(ra2 ** 2 - rb2 ** 2) - a * math.sin(at)) \
        / (math.pi * mn / math.cos(beta) * math.cos(at))
    eps_b = b * math.sin(beta) / (math.pi * mn)
    Z_H = math.sqrt(2 * math.cos(bb) / (math.cos(at) * math.sin(at)))      # x = 0: alpha_wt = alpha_t
    Z_E = 189.8e3                                                            # sqrt(Pa): 189.8 sqrt(N/mm^2)
    Z_eps = math.sqrt(1 / eps_a)                                             # eps_beta >= 1
    Z_beta = 1 / math.sqrt(math.cos(beta))
    bh = b / (2.25 * mn)
    K_Fb = 1.15 ** (bh ** 2 / (1 + bh + bh ** 2))
    Y_beta = 1 - 1.0 * 10 / 120
    for k, v in dict(eps_alpha=eps_a, eps_beta=eps_b, Z_H=Z_H, Z_eps=Z_eps, Z_beta=Z_beta, K_Fbeta=K_Fb,
                     Y_beta=Y_beta).items():
        assert gf[k] == pytest.approx(v, rel=1e-10), k
    assert gf["Z_E"] == pytest.approx(Z_E, rel=2e-4)
    assert gf["K_v"] == 1.0 and gf["K_A"] == 1.0
    # the root form factors (ISO 6336-3 method B, iterative): Y_S by hand from the form's s_Fn, h_Fe, rho_F
    for k in range(2):
        f = gf["forms"][k]
        L = f["s_Fn"] / f["h_Fe"]
        qs = f["s_Fn"] / (2 * f["rho_F"])
        assert gf["Y_S"][k] == pytest.approx((1.2 + 0.13 * L) * qs ** (1 / (1.21 + 2.3 / L)), rel=1e-12)
        # the 30-degree tangent: theta solves theta = 2 G/z_n tan(theta) - H
        assert 1.0 < gf["Y_F"][k] < 2.0 and 1.5 < gf["Y_S"][k] < 2.6
    # the contact and root stress at the reference torque, from the factors above
    Ft = 28647.89 / (d1 / 2)
    sH = Z_H * gf["Z_E"] * Z_eps * Z_beta * math.sqrt(Ft / (d2 * b) * 5 / 4) * math.sqrt(1.15)
    sF2 = Ft / (b * mn) * gf["Y_F"][1] * gf["Y_S"][1] * Y_beta * K_Fb
    Fm = 28647.89 / p.base_radius(1)                                        # the static mesh force
    assert life.contact_stress(life.tangential_force(Fm, gf), gf, 1) == pytest.approx(sH, rel=1e-12)
    assert life.root_stress(life.tangential_force(Fm, gf), gf, 1) == pytest.approx(sF2, rel=1e-12)
    print(f"\nISO 6336 at the reference torque: F_t {Ft / 1e3:.2f} kN, eps_alpha {eps_a:.4f}, eps_beta {eps_b:.4f},"
          f" Z_H {Z_H:.4f}, Z_eps {Z_eps:.4f}, Z_beta {Z_beta:.4f}, K_Fbeta {K_Fb:.4f}, Y_F {gf['Y_F']},"
          f" Y_S {gf['Y_S']}; sigma_H {sH / 1e6:.1f} MPa, sigma_F pinion {sF2 / 1e6:.1f} MPa")
    m = gf["material"]
    assert m.p_H == pytest.approx(13.22, abs=0.005) and m.p_F == pytest.approx(8.738, abs=0.001)


def test_gear_miner_constant_stress(p):
    """A constant mesh force over N cycles: D = N (sigma/sigma_ref)^p / N_ref, and S = D^(-1/p)."""
    gf = life.gear_factors(p)
    F = np.full(11, 80e3)
    rev = np.full(11, 1e6)
    g = life.gear_damage(F, rev, gf)
    m = gf["material"]
    sH = float(life.contact_stress(life.tangential_force(80e3, gf), gf, 0))
    D = 11e6 * (sH / 1500e6) ** m.p_H / 5e7
    assert g["damage_H"][0] == pytest.approx(D, rel=1e-12)
    assert g["S_H"][0] == pytest.approx(D ** (-1 / m.p_H), rel=1e-12)
    assert g["damage_H"][1] == pytest.approx(4 * D, rel=1e-12)                # the pinion: 4x the cycles


def test_bad_input_refused(p, ref_model, ref_static):
    out = ref_model.outputs(0.0, ref_static.y)
    t = np.linspace(0.0, 1.0, 11)
    sig = _constant_history(p, out, t, 500.0)
    del sig["mesh.F"]
    with pytest.raises(life.LifeInputError, match="mesh.F"):
        life.history_damage(p, t, sig, 500.0)
    sig = _constant_history(p, out, t, 500.0)
    with pytest.raises(life.LifeInputError, match="n_in.*-5"):
        life.history_damage(p, t, sig, np.full(t.shape, -5.0))
    with pytest.raises(life.LifeInputError, match="revolutions"):
        life.miner_l10(1e5, [1e4], [-1.0])


# ---------------------------------------------------------------------------------------------------------
# ISO 281:2007 9.3: kappa, e_C, C_u, a_ISO, L_nm
# ---------------------------------------------------------------------------------------------------------
def _a_iso_by_hand(kappa, e_C, C_u, P):
    """ISO 281:2007 eq. (16)-(18), radial ball bearings, written out once more from the standard."""
    if kappa < 0.4:
        c = 2.5671 - 2.2649 / kappa ** 0.054381
    elif kappa < 1.0:
        c = 2.5671 - 1.9987 / kappa ** 0.19087
    else:
        c = 2.5671 - 1.9987 / kappa ** 0.071739
    return min(0.1 * (1 - c ** 0.83 * (e_C * C_u / P) ** (1 / 3)) ** -9.3, 50.0)


def test_a_iso_against_the_standards_formula():
    """Given kappa, e_C, C_u and P: a_ISO as ISO 281 writes it; the three kappa branches meet; the limit 50."""
    # kappa = 2, e_C = 0.6, C_u = 7.5 kN, P = 30 kN:
    # c = 2.5671 - 1.9987 / 2^0.071739 = 0.665356, c^0.83 = 0.713075, (0.6 * 7500 / 30000)^(1/3) = 0.531329,
    # a_ISO = 0.1 (1 - 0.378877)^-9.3 = 8.3840
    c = 2.5671 - 1.9987 / 2 ** 0.071739
    hand = 0.1 * (1 - c ** 0.83 * (0.6 * 7500.0 / 30000.0) ** (1 / 3)) ** -9.3
    print(f"\na_ISO(kappa 2, e_C 0.6, C_u 7.5 kN, P 30 kN) = {hand:.5f}")
    assert hand == pytest.approx(8.3840, rel=1e-4)
    assert float(life.a_iso_ball(2.0, 0.6, 7500.0, 30000.0)) == pytest.approx(hand, rel=1e-13)
    for kappa, e_C, Cu, P in [(0.15, 0.1, 5000.0, 80e3), (0.5, 0.3, 7546.9, 40e3), (1.0, 0.6, 7546.9, 50e3),
                              (3.9, 0.8, 4657.8, 20e3), (0.25, 0.0, 5000.0, 1e4)]:
        assert float(life.a_iso_ball(kappa, e_C, Cu, P)) == pytest.approx(_a_iso_by_hand(kappa, e_C, Cu, P), rel=1e-13)
    # the branches meet at kappa 0.4 and 1 (to the standard's rounding of the coefficients: 4.5e-4 at 0.4)
    for k in (0.4, 1.0):
        lo, hi = (float(life.a_iso_ball(k * (1 + s), 0.6, 7500.0, 30e3)) for s in (-1e-9, 1e-9))
        assert hi == pytest.approx(lo, rel=1e-3)
    # kappa above 4 counts as 4; a light load reaches the limit 50; e_C = 0 gives 0.1 (the bracket is 1)
    assert float(life.a_iso_ball(9.0, 0.6, 7500.0, 30e3)) == float(life.a_iso_ball(4.0, 0.6, 7500.0, 30e3))
    assert float(life.a_iso_ball(4.0, 1.0, 7500.0, 2e3)) == 50.0
    assert float(life.a_iso_ball(2.0, 0.0, 7500.0, 30e3)) == pytest.approx(0.1, rel=1e-15)


def test_viscosity_ratio_by_hand():
    """nu at the operating temperature (ASTM D341 through the oil's 40 and 100 C points) and nu_1 (ISO 281
    eq. 21/22) by hand: VG 320 / 24 mm^2/s at 70 C, bearing 1 (D_pw 180 mm) at 500 r/min."""
    w = lambda nu: math.log10(math.log10(nu + 0.7))
    B = (w(320.0) - w(24.0)) / (math.log10(373.15) - math.log10(313.15))
    A = w(320.0) + B * math.log10(313.15)
    nu70 = 10 ** (10 ** (A - B * math.log10(343.15))) - 0.7
    print(f"\nnu(70 C) of VG 320 / 24 mm2/s: {nu70:.3f} mm2/s")
    assert life.oil_viscosity(70.0, 320.0, 24.0) == pytest.approx(nu70, rel=1e-12)
    assert nu70 == pytest.approx(69.18, abs=0.01)
    assert life.oil_viscosity(40.0, 320.0, 24.0) == pytest.approx(320.0, rel=1e-12)
    assert life.oil_viscosity(100.0, 320.0, 24.0) == pytest.approx(24.0, rel=1e-12)
    nu1 = 45000 * 500.0 ** -0.83 * 180.0 ** -0.5                  # n < 1000 r/min
    assert float(life.reference_viscosity(500.0, 0.18)) == pytest.approx(nu1, rel=1e-13)
    assert nu1 == pytest.approx(19.294, abs=1e-3)                 # kappa = 69.18 / 19.29 = 3.59
    assert float(life.reference_viscosity(2000.0, 0.14)) == pytest.approx(4500 * 2000 ** -0.5 * 140 ** -0.5, rel=1e-13)
    assert float(life.reference_viscosity(0.0, 0.14)) == math.inf
    with pytest.raises(life.LifeInputError, match="oil viscosities"):
        life.oil_viscosity(70.0, 24.0, 320.0)


def test_static_rating_fatigue_limit_and_cleanliness_by_hand(p):
    """C0 = f_0 Z D_w^2 cos a (ISO 76, f_0 of Table 1 between rows), C_u = C0/22 (100/D_pw)^0.5 (ISO 281
    Annex B), P0 = max(X0 F_r + Y0 F_a, F_r) (ISO 76 Table 3), e_C of ISO 281 Table 13's levels."""
    a = math.radians(25.0)
    x = 33.338 * math.cos(a) / 180.0                                  # 0.16786: rows 0.16 (14.9) and 0.17 (14.7)
    f0 = 14.9 + (x - 0.16) / 0.01 * (14.7 - 14.9)
    C0 = f0 * 15 * 33.338 ** 2 * math.cos(a)
    g = life.BearingGeometry.of(p, 0)
    print(f"\nbearing 1: f_0 {f0:.4f}, C0 {C0:.1f} N, C_u {C0 / 22 * (100 / 180) ** 0.5:.1f} N")
    assert life.static_load_rating(g.D_w, g.D_pw, g.alpha_0, g.Z) == pytest.approx(C0, rel=1e-12)
    assert C0 == pytest.approx(222.75e3, rel=1e-4)
    assert life.fatigue_load_limit(C0, 0.18) == pytest.approx(C0 / 22 * (100 / 180) ** 0.5, rel=1e-14)
    assert life.fatigue_load_limit(C0, 0.08) == pytest.approx(C0 / 22, rel=1e-14)
    # catalogue check: SKF 6205 (9 balls of 7.94 mm on a 39.04 mm pitch circle, the CWRU bearing data's
    # geometry), catalogue C0 = 7.8 kN: ISO 76 gives 7.89 kN (+1.1 %)
    C0_6205 = life.static_load_rating(7.94e-3, 39.04e-3, 0.0, 9)
    assert C0_6205 == pytest.approx(7.8e3, rel=0.03)
    # P0 at 25 deg: X0 0.5, Y0 0.38
    assert float(life.static_equivalent_load(10e3, 20e3, a)) == pytest.approx(0.5 * 10e3 + 0.38 * 20e3, rel=1e-14)
    assert float(life.static_equivalent_load(10e3, 2e3, a)) == 10e3              # X0 F_r + Y0 F_a < F_r
    assert life.contamination_factor("normal", 0.18) == 0.6 and life.contamination_factor("normal", 0.05) == 0.5
    assert life.contamination_factor("typical", 0.14) == 0.2
    with pytest.raises(life.LifeInputError, match="cleanliness"):
        life.contamination_factor("clean", 0.1)


def test_modified_life_of_a_constant_load_by_hand(p):
    """One hour at P = 30 kN and 500 r/min on bearing 1: D_nm = revs P^3 / (10^6 a_ISO C^3), a_ISO from the
    stated oil (VG 320, 24 mm^2/s at 100 C, 70 C) and cleanliness (normal: e_C 0.6)."""
    g = life.BearingGeometry.of(p, 0)
    t = np.linspace(0.0, 3600.0, 3601)
    revs = life.interval_weights(t) * 500.0 / 60.0
    P = np.full(t.shape, 30e3)
    r = life.modified_life_damage(g, P, revs, np.full(t.shape, 500.0), life.Lubrication())
    C0 = life.static_load_rating(g.D_w, g.D_pw, g.alpha_0, g.Z)
    Cu = C0 / 22 * (100 / 180) ** 0.5
    kappa = life.oil_viscosity(70.0, 320.0, 24.0) / (45000 * 500.0 ** -0.83 * 180.0 ** -0.5)
    a = _a_iso_by_hand(kappa, 0.6, Cu, 30e3)
    D = 30000.0 * 30e3 ** 3 / (1e6 * a * g.C ** 3)
    print(f"\nbearing 1, 30 kN, 500 r/min: kappa {kappa:.3f}, a_ISO {a:.4f}, L_nmh {1 / D:.1f} h "
          f"(L10h {1 / (D * a):.1f} h)")
    assert r["damage"] == pytest.approx(D, rel=1e-12)
    assert r["a_ISO"] == pytest.approx(a, rel=1e-12) and r["kappa"] == pytest.approx(kappa, rel=1e-12)
    assert life.required_capacity(g.C, 8.0) == pytest.approx(2 * g.C, rel=1e-15)


# ---------------------------------------------------------------------------------------------------------
# ISO 6336 per engagement peak
# ---------------------------------------------------------------------------------------------------------
def _mesh_history(peaks, n=600.0, z1=100, per=20):
    """A mesh force with a known peak in each mesh period: peak_k sin^2(pi psi) in period k (psi the phase
    within it), sampled `per` times a period at constant speed, so the middle sample is the peak itself."""
    T = 60.0 / (n * z1)
    j = np.arange(len(peaks) * per + 1)
    t = j * T / per
    F = np.repeat(peaks, per)
    F = np.append(F, 0.0) * np.sin(np.pi * (j % per) / per) ** 2
    return t, F


def test_engagement_peaks_of_a_synthetic_mesh_force(p):
    """200 mesh periods at 600 r/min (z1 = 100: 1 ms each), each with a known peak: the count is 200, every
    peak comes back, and the damage is (1/z_k) sum (sigma(peak)/sigma_ref)^p / N_ref by hand."""
    rng = np.random.default_rng(3)
    peaks = 60e3 + 40e3 * rng.random(200)
    t, F = _mesh_history(peaks)
    r = life.engagement_peaks(t, F, 600.0, 100)
    assert r["periods"] == 200 and r["samples_per_period"] == pytest.approx(20.0, rel=1e-9)
    assert np.allclose(r["peaks"], peaks, rtol=1e-12, atol=0)
    gf = life.gear_factors(p)
    g = life.gear_damage_peaks(r["peaks"], gf)
    m = gf["material"]
    for k in range(2):
        Ft = peaks * math.cos(gf["alpha_t"])
        sH = np.array([float(life.contact_stress(f, gf, k)) for f in Ft])
        sF = np.array([float(life.root_stress(f, gf, k)) for f in Ft])
        DH = np.sum((sH / 1500e6) ** m.p_H) / 5e7 / gf["z"][k]
        DF = np.sum((sF / 1000e6) ** m.p_F) / 3e6 / gf["z"][k]
        assert g["damage_H"][k] == pytest.approx(DH, rel=1e-12) and g["damage_F"][k] == pytest.approx(DF, rel=1e-12)
        assert g["cycles"][k] == pytest.approx(200 / gf["z"][k], rel=1e-15)
    print(f"\n200 engagements: pinion flank {g['damage_H'][1]:.4e}, root {g['damage_F'][1]:.4e}")
    assert g["engagements"] == 200


def test_engagement_peaks_follow_the_speed_and_refuse_a_coarse_history(p):
    """At a speed that changes, the periods are the whole mesh phases of the integrated speed; a constant force
    gives the time-averaged damage of ``gear_damage``; a history coarser than the mesh is refused."""
    t = np.linspace(0.0, 0.5, 20001)
    n = 300.0 + 600.0 * t                                          # 300 -> 600 r/min
    r = life.engagement_peaks(t, np.full(t.shape, 50e3), n, 100)
    n_held = np.concatenate([[n[0]], n[:-1]])
    psi_end = np.sum(n_held / 60 * 100 * life.interval_weights(t))
    assert r["periods"] == math.floor(psi_end + 1e-9) and r["periods"] == 374
    gf = life.gear_factors(p)
    g = life.gear_damage_peaks(r["peaks"], gf)
    avg = life.gear_damage(np.full(t.shape, 50e3), n_held / 60 * life.interval_weights(t), gf)
    for k in range(2):            # same stress, cycles = whole periods / z_k against revolutions: psi_end / z_k
        assert g["damage_H"][k] == pytest.approx(avg["damage_H"][k] * 374 / psi_end, rel=1e-9)
    tc = np.linspace(0.0, 0.5, 501)                                 # 1 ms samples: 1.7 a mesh period at 1000 r/min
    with pytest.raises(life.LifeInputError, match="history interval.*samples a mesh period"):
        life.engagement_peaks(tc, np.full(tc.shape, 50e3), 1000.0, 100)
