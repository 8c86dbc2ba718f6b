"""Online damage (life_online, inside the compiled RK4 communication step) = the offline ``life.history_damage``
of the same run on the same samples, to 1e-9: the ISO 281, ball-load and ISO 6336 sums at every SPARSE_EVERY-th
internal step (life_online.sparse_steps), the reversals at every step, the ISO 6336 sums per engagement peak
(= ``life.engagement_peaks`` and ``life.gear_damage_peaks``) at every step; those sparse sums within
SPARSE_BOUND of the every-step ones on a fluctuating case; the engagement count on a synthetic mesh force of
known peaks."""
import math

import numpy as np
import pytest

from hgrbs import GearStage, Parameters, SolverSettings, life
from hgrbs.dofs import OUTPUT_NAMES
from hgrbs.life_online import LIFE_NAMES, N_LACC, SPARSE_EVERY, life_add, life_outputs, pack_life, sparse_steps
from hgrbs.statistics import N_STAT

pytestmark = pytest.mark.physics

SPARSE_KEYS = [(f"bearing{j}", "damage", j - 1) for j in range(1, 5)] + \
              [(f"bearing{j}", "damage_balls", 3 + j) for j in range(1, 5)] + \
              [(f"gear{g + 1}", key, a + g) for a, key in ((8, "damage_F"), (10, "damage_H")) for g in (0, 1)]
# |sparse / every-step - 1| of the sums.  Measured with SPARSE_EVERY = 14: the lag of the steps since the last
# sparse sample (<= 13 of the 50 ms case's 1000 steps, counted at the next one) and the rectangle rule on the
# coarse grid; <= 2.7e-4 (500 r/min) and 6.7e-4 (571 r/min) on 10 s of a turbulence-like input
# (benchmarks/bench_life.py)
SPARSE_BOUND = 2e-2


def _offline(m, u, H_total, record_every_step=True):
    """The run recorded at every internal step (communication step = the internal step h)."""
    st = m.static_equilibrium(u)
    y = st.y.copy()
    h = m.step_size(u)
    n = int(round(H_total / h))
    out = np.empty(len(OUTPUT_NAMES))
    stats = np.empty(N_STAT)
    rows = [m.outputs(0.0, y, u)]
    ts = [0.0]
    for k in range(n):
        m.communication_step(y, k * h, (k + 1) * h, u, out, stats)
        rows.append(out.copy())
        ts.append((k + 1) * h)
    return np.array(ts), np.array(rows), y


def _online(m, u, T, H=1e-3):
    """(state, damage sums) after T of 1 ms communication steps with the sums on, from the static start."""
    y = m.static_equilibrium(u).y.copy()
    acc = np.zeros(N_LACC)
    out = np.empty(len(OUTPUT_NAMES))
    stats = np.empty(N_STAT)
    for k in range(int(round(T / H))):
        assert m.communication_step(y, k * H, (k + 1) * H, u, out, stats, life=acc)
    return y, acc


def test_online_equals_offline_every_internal_step():
    p = Parameters({"n_in": 400.0, "T_in": 20000.0})
    m = GearStage(p)
    u = m.inputs()
    T = 0.05
    H = 1e-3
    # online: 1 ms communication steps, the damage sums since the start
    y, acc = _online(m, u, T, H)
    # offline: the same run recorded at every internal step
    t, rec, y_off = _offline(GearStage(p), u, T)
    assert np.allclose(y, y_off, rtol=1e-9, atol=1e-14)  # the internal grid does not move with H (times to rounding)
    sig = {n: rec[:, i] for i, n in enumerate(OUTPUT_NAMES)}
    off = life.history_damage(p, t, sig, u[1])
    # the sums: the start and every SPARSE_EVERY-th internal step's end
    ix = np.concatenate([[0], sparse_steps(len(t) - 1)])
    off_s = life.history_damage(p, t[ix], {n: v[ix] for n, v in sig.items()}, u[1])
    for comp, key, i in SPARSE_KEYS:
        print(f"{comp}.{key}: online {acc[i]:.15g}, offline on the same samples {off_s[comp][key]:.15g}, "
              f"every step {off[comp][key]:.15g} ({acc[i] / off[comp][key] - 1:+.2e})")
        assert acc[i] == pytest.approx(off_s[comp][key], rel=1e-9)
    assert acc[12] == off["mesh_reversals"] == 0
    # per engagement: the mesh force's peak of every mesh period of the every-step record
    pk = life.engagement_peaks(t, sig["mesh.F"], u[1], int(p["gear1.teeth"]))
    g = life.gear_damage_peaks(pk["peaks"], life.gear_factors(p))
    vals = life_outputs(acc)
    print(f"engagements: online {vals['mesh.engagements']:.0f}, offline {pk['periods']} "
          f"({pk['samples_per_period']:.3g} samples a period)")
    assert vals["mesh.engagements"] == pk["periods"] == math.floor(u[1] / 60 * p["gear1.teeth"] * T + 1e-9)
    assert vals["mesh.coarse_steps"] == 0
    for k in (1, 2):
        for key in ("F", "H"):
            on, offv = vals[f"gear{k}.damage_{key}_peaks"], g[f"damage_{key}"][k - 1]
            print(f"gear{k}.damage_{key}_peaks: online {on:.15g}, offline {offv:.15g}; time-averaged "
                  f"{off[f'gear{k}'][f'damage_{key}']:.6g}")
            assert on == pytest.approx(offv, rel=1e-9)
    # L10h of the last interval: its sparse samples' weights over their ISO 281 damage, = history_damage of
    # those samples (each standing for the time since the sparse sample before it)
    vals = life_outputs(acc)
    inside = ix[t[ix] > T - H + 1e-12]
    assert inside.size >= 1
    last = np.concatenate([[ix[ix < inside[0]][-1]], inside])
    off_last = life.history_damage(p, t[last], {n: v[last] for n, v in sig.items()}, u[1], with_balls=False)
    for j in range(1, 5):
        assert vals[f"bearing{j}.L10h"] == pytest.approx(off_last[f"bearing{j}"]["L10h"], rel=1e-9)
    assert set(vals) == set(LIFE_NAMES)


def test_sums_do_not_depend_on_the_communication_step():
    """One 50 ms communication step (the loop keeps its > 50 sparse samples and folds them after it) gives the sums of
    fifty 1 ms steps (one or two a step) and of five 10 ms ones: the samples, their order and weights are those of
    the grid from the run's start, whatever the partition."""
    p = Parameters({"n_in": 420.0, "T_in": 18000.0, "torque.T_r": 3000.0})
    m = GearStage(p)
    u = m.inputs()
    T = 0.05
    runs = {}
    for H in (1e-3, 1e-2, T):
        runs[H] = _online(m, u, T, H)[1]
    assert np.all(np.isfinite(runs[T])) and runs[T][0] > 0 and runs[T][4] > 0
    assert int(round(T / m.step_size(u))) // SPARSE_EVERY > 50
    for H in (1e-3, 1e-2):
        for i in list(range(12)) + [21, 22, 23, 24, 25]:
            assert runs[H][i] == pytest.approx(runs[T][i], rel=1e-12, abs=0.0), (H, i)


def test_torque_reversal_counted():
    """A mean torque below the mesh-force ripple (transmission error): negative mesh deflections are
    counted, the gear damage takes them as no load."""
    p = Parameters({"n_in": 300.0, "T_in": 200.0, "torque.T_r": 0.0})
    m = GearStage(p, SolverSettings(ramp=0.0))         # the transmission error at full strength at once
    u = m.inputs()
    y = m.static_equilibrium(u).y.copy()
    acc = np.zeros(N_LACC)
    out = np.empty(len(OUTPUT_NAMES))
    stats = np.empty(N_STAT)
    for k in range(20):
        m.communication_step(y, k * 1e-3, (k + 1) * 1e-3, u, out, stats, life=acc)
    print(f"\nT_in 200 N m: {acc[12]:.0f} internal steps with a negative mesh deflection of "
          f"{int(round(0.02 / m.step_size(u)))}")
    assert acc[12] > 0


def test_sparse_sums_close_to_every_internal_step():
    """The ball-load and ISO 6336 sums at every SPARSE_EVERY-th internal step against the same sums at every
    step, on a fluctuating case (input-torque fluctuation T_r at 30 % of T_in, transmission error): within
    SPARSE_BOUND, finite."""
    p = Parameters({"n_in": 530.0, "T_in": 15000.0, "torque.T_r": 4500.0})
    m = GearStage(p)
    u = m.inputs()
    T = 0.05
    _, acc = _online(m, u, T)
    assert np.all(np.isfinite(acc))
    t, rec, _ = _offline(GearStage(p), u, T)
    assert len(t) - 1 > 20 * SPARSE_EVERY
    off = life.history_damage(p, t, {n: rec[:, i] for i, n in enumerate(OUTPUT_NAMES)}, u[1])
    for comp, key, i in SPARSE_KEYS:
        e = acc[i] / off[comp][key] - 1
        print(f"\n{comp}.{key}: sparse {acc[i]:.10g}, every step {off[comp][key]:.10g} ({e:+.2e})")
        assert abs(e) <= SPARSE_BOUND


def _feed(LP, t, F, n):
    """The compiled per-step fold (life_add) over a sampled history at input speed n [rpm]: t[0] the start
    point (no interval), every later sample the end of an internal step."""
    acc = np.zeros(N_LACC)
    for i in range(1, len(t)):
        life_add(LP, float(F[i]), float(t[i] - t[i - 1]), n / 60.0, acc)
    return acc


def test_online_engagement_count_of_a_synthetic_mesh_force():
    """A mesh force of known peaks (peak_k sin^2 in period k, 20 samples a period at 600 r/min, z1 = 100) fed
    through the compiled fold: 200 engagements, the damage of the known peaks by life.gear_damage_peaks (the
    open period at the end not counted, none coarse); at 3 samples a period the steps are counted coarse."""
    p = Parameters()
    LP = pack_life(p)
    z1 = int(p["gear1.teeth"])
    n = 600.0
    T = 60.0 / (n * z1)
    rng = np.random.default_rng(5)
    peaks = 60e3 + 40e3 * rng.random(200)
    per = 20
    j = np.arange(len(peaks) * per + per // 2 + 1)          # half a period past the last whole one
    t = j * T / per
    F = np.append(np.repeat(peaks, per), np.zeros(per // 2 + 1)) * np.sin(np.pi * (j % per) / per) ** 2
    vals = life_outputs(_feed(LP, t, F, n))
    g = life.gear_damage_peaks(peaks, life.gear_factors(p))
    assert vals["mesh.engagements"] == 200 and vals["mesh.coarse_steps"] == 0
    for k in (1, 2):
        assert vals[f"gear{k}.damage_H_peaks"] == pytest.approx(g["damage_H"][k - 1], rel=1e-12)
        assert vals[f"gear{k}.damage_F_peaks"] == pytest.approx(g["damage_F"][k - 1], rel=1e-12)
    tc = np.arange(0, 61) * T / 3                          # 3 samples a period: every step coarse
    vc = life_outputs(_feed(LP, tc, np.full(tc.shape, 5e4), n))
    assert vc["mesh.coarse_steps"] == 60 and vc["mesh.engagements"] == 20
