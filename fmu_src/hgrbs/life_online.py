"""The damage of ``life.py`` integrated online inside the FMU's compiled communication step
(integrators.rk4_communication_step_life): ONE table of the outputs, the packed constants (``pack_life``) and the
compiled rate of every damage sum at one state (``life_add``; ``keep_sparse`` and ``fold_sparse``).  The
formulas are those of ``life.py`` term by term (tests/test_life_online.py: online = ``life.history_damage``
of the same run on the same samples, to 1e-9).

Accumulator vector (``N_LACC`` floats, part of the FMU state)::

    0-3   bearingJ.damage        ISO 281 Miner sum of L10 since the start
    4-7   bearingJ.damage_balls  the same from every ball's load (Lundberg-Palmgren ring lives)
    8-9   gearK.damage_F         ISO 6336 root, one tooth of gear K
    10-11 gearK.damage_H         ISO 6336 flank, one tooth of gear K
    12    mesh.reversals         internal steps that ended with a negative mesh force (life.history_damage's
                                 proxy of a negative deflection: the evaluation gives F, not delta)
    13-16 the ISO 281 damage of each bearing in the last communication interval with a sparse sample
    17    the weights of that interval's samples [s]   (bearingJ.L10h = weights / 3600 / damage of the interval)
    18    the time since the last sparse sample [s] (the weight of the next one)
    19    the mesh phase inside the current mesh period [periods, 0..1)
    20    the largest mesh force of the current mesh period's samples so far [N] (0 at the start: a negative
          peak is no tooth load either way)
    21-22 gearK.damage_F_peaks   ISO 6336 root damage of one tooth of gear K counted per engagement
    23-24 gearK.damage_H_peaks   ISO 6336 flank damage, likewise
    25    mesh.engagements       mesh periods completed since the start (each one peak in the sums 21-24)
    26    mesh.coarse_steps      internal steps longer than 1/life.MIN_SAMPLES_PER_MESH_PERIOD of a mesh period

**Per engagement** (``life_add``, every internal step; life.engagement_peaks and life.gear_damage_peaks
online): the mesh phase advances by z1 times the input shaft's revolutions over each internal step (the speed
of the step's start, as ``life.history_damage`` holds an interval's speed), a period is the interval between two
whole phases (one new tooth pair in mesh), each sample belongs to the period its phase lies in, and when a
sample's phase passes a whole number the period before it closes: its largest mesh force is one load cycle
from zero of every tooth, 1/z_k of it on a tooth of gear k, folded into the S-N sums (one log and two exps a
mesh period: ~1/12 of the internal steps at the automatic step).  The periods start at the run's start, so
every one counted is complete; the open period at the end is not counted.  A step longer than a quarter mesh
period does not resolve the peaks: it is counted in mesh.coarse_steps (the slave logs it once) and the
sums go on with the samples they have.

The samples are the interval statistics' (integrators.erk_fixed_run): the state at the end of each internal
step with the mesh force and bearing loads of the right-hand-side evaluation the next RK4 step makes there
anyway (its stage 0), so the sums cost no evaluation of their own.  The reversals take every internal step.
The ISO 281, ball-load and ISO 6336 sums (a ball loop with two degree-12 polynomials and four pows per
bearing, one log and two exps: ~0.45 us a sample, a third of an RK4 step) take the end of every
SPARSE_EVERY-th internal step on the grid from the run's start, weighted by the time since the previous one:
the rectangle rule on a grid SPARSE_EVERY times coarser, whose sum lags the every-step one by at most
SPARSE_EVERY - 1 steps (counted at the next sample).  The loop keeps each sparse sample (``keep_sparse``: 35
floats) and ``fold_sparse`` folds them, in order, after it: the same sums bit for bit, without the ball loop's
code inside the RK4 loop.  Why 14: the sums at every step cost +8.6 % of the doStep (every 7th: +6-9 %),
issue 23 allows 5 %; at every 14th (0.7 ms at 5e-5 s), kept and folded after the loop, all the sums with the
engagement peaks cost +4.2 % an internal step (52 ns, of which the fold ~31).  Its error against the
every-step sum, measured (benchmarks/bench_life.py, 10 s of a turbulence-like input): <= 2.7e-4 at
500 r/min, <= 6.7e-4 (the gear sums) at 571 r/min, where the mesh period is 21 steps and the stride takes
two of its phases (every 11th: 4.4e-3 there; docs/benchmarks.md, 2026-12-23).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .dofs import BEARING_X
from . import life
from .layout import B_ACA, B_ASA, B_COS, B_KC, B_MASK, B_OFF, B_SENSE, B_SIN, NBP, P_B0
from .life import PHASE_TOL
from .numerics import JIT, JIT_INLINE
from .params import NB_MAX


class LifeOutput(NamedTuple):
    name: str
    unit: str
    description: str
    type: str
    since_start: bool = True     # a sum since the start (a record's share is its end value minus its start's)


LIFE_OUTPUTS: tuple[LifeOutput, ...] = (
    *(o for j in range(1, 5) for o in (
        LifeOutput(f"bearing{j}.damage", "1", f"ISO 281 Palmgren-Miner sum of bearing {j} since the start, "
                   "sum revolutions P^3 / (1e6 C^3), P = X F_r + Y F_a (1 = the basic rating life L10 consumed)",
                   "Real"),
        LifeOutput(f"bearing{j}.damage_balls", "1", f"Miner sum of bearing {j} since the start from every ball's "
                   "load (Lundberg-Palmgren ring lives, ISO/TS 16281's idea; 1 = L10 consumed)", "Real"),
        LifeOutput(f"bearing{j}.L10h", "h", f"ISO 281 basic rating life of bearing {j} at the last communication "
                   "interval's equivalent load and speed (interval length / its damage; 1e12 when the "
                   "bearing did not turn or carried nothing)", "Real", False),
    )),
    *(o for k in (1, 2) for o in (
        LifeOutput(f"gear{k}.damage_F", "1", f"ISO 6336-3/-6 root damage of one tooth of gear {k} since the "
                   "start (Miner, 18CrNiMo7-6 MQ, K_v = 1 with the dynamic mesh force)", "Real"),
        LifeOutput(f"gear{k}.damage_H", "1", f"ISO 6336-2/-6 flank damage of one tooth of gear {k} since the "
                   "start", "Real"),
    )),
    LifeOutput("mesh.reversals", "1", "Internal steps since the start that ended with a negative mesh "
               "force (torque reversal: the model has no back flank; logged once as a warning)", "Integer"),
    *(o for k in (1, 2) for o in (
        LifeOutput(f"gear{k}.damage_F_peaks", "1", f"ISO 6336-3/-6 root damage of one tooth of gear {k} since the "
                   "start counted per engagement: the mesh force's peak in every mesh period one load cycle "
                   f"from zero, 1/z{k} of it on a tooth (hgrbs.life.gear_damage_peaks)", "Real"),
        LifeOutput(f"gear{k}.damage_H_peaks", "1", f"ISO 6336-2/-6 flank damage of one tooth of gear {k} since "
                   "the start counted per engagement", "Real"),
    )),
    LifeOutput("mesh.engagements", "1", "Mesh periods completed since the start (whole mesh phases of the "
               "input shaft's integrated speed, z1 a revolution): the engagement peaks counted", "Real"),
    LifeOutput("mesh.coarse_steps", "1", "Internal steps since the start longer than a quarter of the mesh "
               "period: while > 0 the engagement peaks are not resolved (logged once as a warning)", "Real"),
)
LIFE_NAMES = tuple(o.name for o in LIFE_OUTPUTS)
N_LIFE = len(LIFE_OUTPUTS)
N_LACC = 27
SPARSE_EVERY = 14              # the ball-load and ISO 6336 sums take every 14th internal step (docstring above)
L10H_CAP = 1e12

# packed constants
NPOLY = 13                       # coefficients of each capacity polynomial in c = cos(alpha_k) (degree 12)
(LB_INVC3, LB_E, LB_X, LB_Y, LB_KI, LB_KO, LB_DD, LB_KCI, LB_KCO) = range(9)
LB_PI = 9                        # inner: (Kc / Q_ci)^3 = sum_n PI_n c^n  per unit d^4.5
LB_PO = LB_PI + NPOLY            # outer: (Kc / Q_co)^(10/3) = sum_n PO_n c^n  per unit d^5
NLB = LB_PO + NPOLY
LG = 4 * NLB                     # gear block
(LG_COSAT, LG_AH, LG_AF1, LG_AF2, LG_SHREF, LG_SFREF, LG_PH, LG_PF, LG_NHREF, LG_NFREF, LG_RATIO, LG_CH, LG_CF,
 LG_F21, LG_Z1, LG_INVZ1, LG_INVZ2, LG_COARSE) = range(18)
N_LP = LG + 18


def pack_life(p) -> np.ndarray:
    """The constants of ``life_rates`` from Parameters p (life.py's functions and values)."""
    from .layout import pack
    P = pack(p)
    LP = np.zeros(N_LP)
    for j in range(4):
        g = life.BearingGeometry.of(p, j)
        o = j * NLB
        LP[o + LB_INVC3] = 1.0 / (1e6 * g.C ** 3)
        LP[o + LB_E], LP[o + LB_X], LP[o + LB_Y] = g.e, g.X, g.Y
        # raceway capacity Q_c = K (1 -+ gamma)^1.39 / (1 +- gamma)^(1/3), gamma = (D/d_m) cos(a): K of
        # life.raceway_capacity with (gamma / cos a)^0.3 = (D/d_m)^0.3
        d = g.D_w * 1e3
        dpow = d ** 1.8 if g.D_w <= life.D_W_LARGE else 3.647 * d ** 1.4
        for slot, f in ((LB_KI, g.f_i), (LB_KO, g.f_o)):
            LP[o + slot] = (life.B_M_BALL * 98.1 * (2 * f / (2 * f - 1)) ** 0.41 * (g.D_w / g.D_pw) ** 0.3 * dpow
                            * g.Z ** (-1 / 3))
        LP[o + LB_DD] = g.D_w / g.D_pw
        kc = P[P_B0 + j * NBP + B_KC]
        LP[o + LB_KCI] = kc ** 3 / g.Z                  # K_c^3 / Z and K_c^(10/3) / Z (ball_rate: no pow)
        LP[o + LB_KCO] = kc ** (10 / 3) / g.Z
        # the capacities' dependence on the loaded angle as polynomials in c = cos(alpha_k) on [0, 1]: the
        # functions are analytic there (gamma <= D/d_m < 0.5), a degree-12 fit is exact to < 1e-13 (checked
        # here), and the ball loop then needs no pow per ball (5 per ball made the online damage 4x a doStep)
        c = np.linspace(0.0, 1.0, 400)
        gam = LP[o + LB_DD] * c
        fi = (1 + gam) / (LP[o + LB_KI] ** 3 * (1 - gam) ** 4.17)
        fo = (1 - gam) ** (10 / 9) / (LP[o + LB_KO] ** (10 / 3) * (1 + gam) ** (1.39 * 10 / 3))
        for slot, fun in ((LB_PI, fi), (LB_PO, fo)):
            ch = np.polynomial.chebyshev.Chebyshev.fit(c, fun, NPOLY - 1, domain=[0.0, 1.0])
            coef = ch.convert(kind=np.polynomial.Polynomial, domain=[0.0, 1.0], window=[0.0, 1.0]).coef
            LP[o + slot:o + slot + NPOLY] = 0.0
            LP[o + slot:o + slot + len(coef)] = coef
            fit = np.polynomial.polynomial.polyval(c, LP[o + slot:o + slot + NPOLY])
            assert np.max(np.abs(fit / fun - 1)) < 1e-12, "capacity polynomial not exact"

    gf = life.gear_factors(p)
    m = gf["material"]
    LP[LG + LG_COSAT] = math.cos(gf["alpha_t"])
    LP[LG + LG_AH] = float(life.contact_stress(1.0, gf, 0))        # sigma_H = A_H sqrt(F_t) (both gears)
    LP[LG + LG_AF1] = float(life.root_stress(1.0, gf, 0))          # sigma_F = A_F,k F_t
    LP[LG + LG_AF2] = float(life.root_stress(1.0, gf, 1))
    LP[LG + LG_SHREF] = life.flank_reference_stress(gf)
    LP[LG + LG_SFREF] = life.root_reference_stress(gf)
    LP[LG + LG_PH], LP[LG + LG_PF] = m.p_H, m.p_F
    LP[LG + LG_NHREF], LP[LG + LG_NFREF] = m.N_H_ref, m.N_F_ref
    LP[LG + LG_RATIO] = gf["z"][0] / gf["z"][1]
    # (A_H sqrt(F_t) / s_Href)^p_H / N_Href = exp(p_H/2 log F_t + CH); root of gear 1 likewise, gear 2 = F21 x it
    LP[LG + LG_CH] = m.p_H * math.log(LP[LG + LG_AH] / LP[LG + LG_SHREF]) - math.log(m.N_H_ref)
    LP[LG + LG_CF] = m.p_F * math.log(LP[LG + LG_AF1] / LP[LG + LG_SFREF]) - math.log(m.N_F_ref)
    LP[LG + LG_F21] = (LP[LG + LG_AF2] / LP[LG + LG_AF1]) ** m.p_F
    LP[LG + LG_Z1] = gf["z"][0]
    LP[LG + LG_INVZ1], LP[LG + LG_INVZ2] = 1.0 / gf["z"][0], 1.0 / gf["z"][1]
    LP[LG + LG_COARSE] = 1.0 / life.MIN_SAMPLES_PER_MESH_PERIOD      # the largest phase step that resolves a peak
    return LP


def sparse_steps(n: int) -> np.ndarray:
    """The indices (1..n, on the grid from the run's start; index i ends at t0 + i h) of the internal steps whose
    end the sparse sums take: the multiples of SPARSE_EVERY (the offline side of the online rule)."""
    return np.arange(SPARSE_EVERY, n + 1, SPARSE_EVERY)


@njit(**JIT_INLINE)
def ball_rate(P, LP, j, c0, s0, x, y, z):
    """Life consumed per revolution (1/L, L in 10^6 revolutions, divided by 10^6) of bearing j from every
    ball's load at its loaded angle (life.ring_life_rates at one state).

    One branch-free pass over the NB_MAX padded balls (padding masked to 0, an unloaded ball's deflection
    selected to 0), the projection hoisted as in bearing.bearing_s2_max: the compiler vectorises it (the
    former loop with a ``continue`` per unloaded ball did not, ~4x slower)."""
    o = P_B0 + j * NBP
    ol = j * NLB
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    uu = u * u
    aca = P[o + B_ACA]
    off = P[o + B_OFF]
    # x cos(phi_k) + y sin(phi_k) with the ball offsets: a = x c0 + y s0, b = y c0 - x s0
    a = x * c0 + y * s0
    b = y * c0 - x * s0
    # the two capacity polynomials' coefficients as scalars (loaded one by one, not unpacked from a slice):
    # the ball loop then has no inner loop and is vectorised over the balls
    q = ol + LB_PI
    i0, i1, i2, i3, i4, i5, i6 = LP[q], LP[q + 1], LP[q + 2], LP[q + 3], LP[q + 4], LP[q + 5], LP[q + 6]
    i7, i8, i9, i10, i11, i12 = LP[q + 7], LP[q + 8], LP[q + 9], LP[q + 10], LP[q + 11], LP[q + 12]
    q = ol + LB_PO
    o0, o1, o2, o3, o4, o5, o6 = LP[q], LP[q + 1], LP[q + 2], LP[q + 3], LP[q + 4], LP[q + 5], LP[q + 6]
    o7, o8, o9, o10, o11, o12 = LP[q + 7], LP[q + 8], LP[q + 9], LP[q + 10], LP[q + 11], LP[q + 12]
    ri = 0.0
    ro = 0.0
    for k in range(NB_MAX):
        v = aca + a * P[o + B_COS + k] + b * P[o + B_SIN + k]
        S = math.sqrt(uu + v * v)
        d = S - off
        d = d if d > 0.0 else 0.0
        d = d * P[o + B_MASK + k]
        c = v / S if S > 0.0 else 0.0
        pi_ = ((((((((((((i12 * c + i11) * c + i10) * c + i9) * c + i8) * c + i7) * c + i6) * c + i5) * c + i4)
                   * c + i3) * c + i2) * c + i1) * c + i0)
        po = ((((((((((((o12 * c + o11) * c + o10) * c + o9) * c + o8) * c + o7) * c + o6) * c + o5) * c + o4)
                  * c + o3) * c + o2) * c + o1) * c + o0)
        d2 = d * d
        d4 = d2 * d2
        ri += d4 * math.sqrt(d) * pi_          # (Q / Q_ci)^3 / K_c^3:   Q^3 = K_c^3 d^4.5
        ro += d4 * d * po                      # (Q / Q_co)^(10/3) / K_c^(10/3):  Q^(10/3) = K_c^(10/3) d^5
    ri = ri * LP[ol + LB_KCI]                   # = (Q_ei/Q_ci)^3
    ro = ro * LP[ol + LB_KCO]                   # = (Q_eo/Q_co)^(10/3); its 9/10 power to the 10/9 is itself
    if ri <= 0.0 and ro <= 0.0:
        return 0.0
    return (ri ** (10.0 / 9.0) + ro) ** 0.9 / 1e6


@njit(**JIT_INLINE)
def life_add(LP, F, h, rps, acc):
    """Every internal step: the reversal count (F the mesh force of the right-hand-side evaluation at the
    sample's state), the time since the last sparse sample (acc[18], the next one's weight) and the
    engagement peaks (the module's docstring); h the length of the internal step that ended there, rps the
    input shaft's revolutions per second at its start."""
    if F < 0.0:
        acc[12] += 1.0
    acc[18] += h
    dpsi = LP[LG + LG_Z1] * rps * h
    if dpsi > LP[LG + LG_COARSE] * (1.0 + PHASE_TOL):
        acc[26] += 1.0
    psi = acc[19] + dpsi
    if psi + PHASE_TOL < 1.0:
        acc[19] = psi
        if F > acc[20]:
            acc[20] = F
        return
    # the sample opens a new period: the one before it is complete, its peak one engagement
    acc[19] = psi - math.floor(psi + PHASE_TOL)
    if acc[19] < 0.0:
        acc[19] = 0.0
    Ft = acc[20] * LP[LG + LG_COSAT]
    acc[20] = F
    acc[25] += 1.0
    if Ft > 0.0:
        lf = math.log(Ft)
        gH = math.exp(0.5 * LP[LG + LG_PH] * lf + LP[LG + LG_CH])
        gF = math.exp(LP[LG + LG_PF] * lf + LP[LG + LG_CF])
        acc[21] += gF * LP[LG + LG_INVZ1]
        acc[22] += gF * LP[LG + LG_F21] * LP[LG + LG_INVZ2]
        acc[23] += gH * LP[LG + LG_INVZ1]
        acc[24] += gH * LP[LG + LG_INVZ2]


# a sparse sample as the RK4 loop keeps it (life_online.keep_sparse) for the fold after the loop
(SP_W, SP_RPS, SP_F) = range(3)
SP_XYZ = 3                       # the four bearings' x, y, z (12)
SP_CS = SP_XYZ + 12              # the cage cos/sin of the four bearings (8)
SP_FB = SP_CS + 8                # the bearing loads, 4 x 3 flat (12)
N_SP = SP_FB + 12


@njit(**JIT_INLINE)
def keep_sparse(buf, n, y, cs, fb, F, rps, acc):
    """Keep a sparse sample in row n of buf (N_SP columns): its weight (the time since the last one, acc[18],
    then reset), the input shaft's revolutions per second rps, the mesh force F, the bearings' displacements
    of y, the cage cos/sin cs and the bearing loads fb; returns n + 1.  Only this copy sits in the RK4 loop:
    the fold (``fold_sparse``) runs after it.  The ball loop's code inlined into the loop, even where it did not
    run, made every internal step ~45 ns slower (3.5 %: the loop's registers; measured, docs/benchmarks.md)."""
    buf[n, SP_W] = acc[18]
    acc[18] = 0.0
    buf[n, SP_RPS] = rps
    buf[n, SP_F] = F
    for j in range(4):
        ib = BEARING_X[j]
        buf[n, SP_XYZ + 3 * j] = y[ib]
        buf[n, SP_XYZ + 3 * j + 1] = y[ib + 1]
        buf[n, SP_XYZ + 3 * j + 2] = y[ib + 2]
    for k in range(8):
        buf[n, SP_CS + k] = cs[k]
    for k in range(12):
        buf[n, SP_FB + k] = fb[k]
    return n + 1


@njit(**JIT)
def fold_sparse(LP, P, buf, n, acc):
    """Fold the first n kept samples of buf, in order, into the ISO 281 sums (bearingJ.damage and the
    interval's, acc[13..16], its weights in acc[17]), the ball-load sums (bearingJ.damage_balls) and the ISO
    6336 sums (gearK.damage_F, damage_H), each weighted by the time since the sample before it.  The sparse
    samples are the ends of every SPARSE_EVERY-th internal step (the module's docstring)."""
    ratio = LP[LG + LG_RATIO]
    for r in range(n):
        w = buf[r, SP_W]
        rps = buf[r, SP_RPS]
        for j in range(4):
            o = j * NLB
            nj = rps if j < 2 else rps * ratio
            fx = buf[r, SP_FB + 3 * j]
            fy = buf[r, SP_FB + 3 * j + 1]
            fr = math.sqrt(fx * fx + fy * fy)
            fa = abs(buf[r, SP_FB + 3 * j + 2])
            Pe = LP[o + LB_X] * fr + LP[o + LB_Y] * fa if fa > LP[o + LB_E] * fr else fr
            dD = w * nj * (Pe * Pe * Pe) * LP[o + LB_INVC3]
            acc[j] += dD
            acc[13 + j] += dD
            q = SP_XYZ + 3 * j
            acc[4 + j] += w * nj * ball_rate(P, LP, j, buf[r, SP_CS + 2 * j], buf[r, SP_CS + 2 * j + 1], buf[r, q],
                                             buf[r, q + 1], buf[r, q + 2])
        acc[17] += w
        Ft = buf[r, SP_F] * LP[LG + LG_COSAT]
        if Ft > 0.0:
            lf = math.log(Ft)          # sigma^p = exp(p log(A F_t)): one log and two exps for the four sums
            gH = math.exp(0.5 * LP[LG + LG_PH] * lf + LP[LG + LG_CH])
            gF = math.exp(LP[LG + LG_PF] * lf + LP[LG + LG_CF])
            acc[10] += w * rps * gH
            acc[11] += w * rps * ratio * gH
            acc[8] += w * rps * gF
            acc[9] += w * rps * ratio * gF * LP[LG + LG_F21]


@njit(**JIT)
def life_outputs_into(acc, vals):
    """The LIFE_OUTPUTS values from the accumulators (order of the table)."""
    H = acc[17]
    for j in range(4):
        vals[3 * j] = acc[j]
        vals[3 * j + 1] = acc[4 + j]
        d = acc[13 + j]
        l10h = H / 3600.0 / d if d > 0.0 else L10H_CAP
        vals[3 * j + 2] = l10h if l10h < L10H_CAP else L10H_CAP
    vals[12] = acc[8]
    vals[13] = acc[10]
    vals[14] = acc[9]
    vals[15] = acc[11]
    vals[16] = acc[12]
    vals[17] = acc[21]
    vals[18] = acc[23]
    vals[19] = acc[22]
    vals[20] = acc[24]
    vals[21] = acc[25]
    vals[22] = acc[26]


def life_outputs(acc) -> dict:
    vals = np.empty(N_LIFE)
    life_outputs_into(np.asarray(acc, float), vals)
    return dict(zip(LIFE_NAMES, vals.tolist()))
