"""The online damage outputs of both gear-stage slaves (in-process): equal to ``hgrbs life``'s history_damage
of the same run recorded at every internal step, on the same samples (1e-9: ISO 281 every step, the ball-load
and ISO 6336 sums every life_online.SPARSE_EVERY-th, the per-engagement sums = life.engagement_peaks of the
record), part of the FMU state (bit for bit), a torque reversal and an internal step too coarse for the
engagement peaks logged once and counted."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU slave cannot be loaded")

from pythonfmu.enums import Fmi2Status  # noqa: E402

from hgrbs import OUTPUT_NAMES, Parameters, life  # noqa: E402
from hgrbs.life_online import LIFE_NAMES, sparse_steps  # noqa: E402

pytestmark = pytest.mark.slave

FMU_SRC = Path(__file__).resolve().parents[1] / "fmu_src"
for mid in ("HelicalGearStage", "HelicalGearStageDrivetrain"):
    d = str(FMU_SRC / "models" / mid)
    if d not in sys.path:
        sys.path.insert(0, d)
import HelicalGearStage as base_module  # noqa: E402
import HelicalGearStageDrivetrain as dt_module  # noqa: E402

REAL_LIFE = [n for n in LIFE_NAMES if n != "mesh.reversals"]


def new(cls, values=None, name="life"):
    s = cls(instance_name=name, resources=str(FMU_SRC))
    vr = {v.name: v.value_reference for v in s.vars.values()}
    for k, val in (values or {}).items():
        s.set_real([vr[k]], [val])
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    return s, vr


def steps(s, n, H, t0=0.0):
    for k in range(n):
        assert s.do_step(t0 + k * H, H) is True, [m.msg for m in s.log_queue if m.status >= Fmi2Status.discard]


def test_fmu_damage_equals_offline_life_of_the_run_at_every_internal_step():
    vals = {"n_in": 450.0, "T_in": 22000.0}
    a, vr = new(base_module.HelicalGearStage, vals, "a")
    steps(a, 20, 1e-3)
    online = dict(zip(REAL_LIFE, a.get_real([vr[n] for n in REAL_LIFE])))
    # the same run with the communication step = the internal step, every output recorded
    b, _ = new(base_module.HelicalGearStage, vals, "b")
    h = b.model.step_size(b._u())
    n = int(round(0.02 / h))
    ovr = [vr[x] for x in OUTPUT_NAMES]
    rec = [b.get_real(ovr)]
    t = [0.0]
    for k in range(n):
        assert b.do_step(k * h, h)
        rec.append(b.get_real(ovr))
        t.append((k + 1) * h)
    rec = np.array(rec)
    t = np.array(t)
    off = life.history_damage(Parameters(vals), t, {x: rec[:, i] for i, x in enumerate(OUTPUT_NAMES)}, vals["n_in"])
    ix = np.concatenate([[0], sparse_steps(n)])                 # the sparse sums' samples
    off_s = life.history_damage(Parameters(vals), t[ix], {x: rec[ix, i] for i, x in enumerate(OUTPUT_NAMES)},
                                vals["n_in"])
    for j in range(1, 5):
        assert online[f"bearing{j}.damage"] == pytest.approx(off_s[f"bearing{j}"]["damage"], rel=1e-9)
        assert online[f"bearing{j}.damage_balls"] == pytest.approx(off_s[f"bearing{j}"]["damage_balls"], rel=1e-9)
        assert 0 < online[f"bearing{j}.L10h"] < 1e12
    for k in (1, 2):
        assert online[f"gear{k}.damage_F"] == pytest.approx(off_s[f"gear{k}"]["damage_F"], rel=1e-9)
        assert online[f"gear{k}.damage_H"] == pytest.approx(off_s[f"gear{k}"]["damage_H"], rel=1e-9)
    pk = life.engagement_peaks(t, rec[:, OUTPUT_NAMES.index("mesh.F")], vals["n_in"], int(Parameters(vals)["gear1.teeth"]))
    g = life.gear_damage_peaks(pk["peaks"], life.gear_factors(Parameters(vals)))
    assert online["mesh.engagements"] == pk["periods"] > 0 and online["mesh.coarse_steps"] == 0
    for k in (1, 2):
        assert online[f"gear{k}.damage_F_peaks"] == pytest.approx(g["damage_F"][k - 1], rel=1e-9)
        assert online[f"gear{k}.damage_H_peaks"] == pytest.approx(g["damage_H"][k - 1], rel=1e-9)
    print(f"\nslave, 20 ms: bearing3.damage {online['bearing3.damage']:.6e} (offline "
          f"{off_s['bearing3']['damage']:.6e}; every step {off['bearing3']['damage']:.6e}), bearing3.L10h {online['bearing3.L10h']:.1f} h")


@pytest.mark.parametrize("module", [base_module, dt_module], ids=["HelicalGearStage", "HelicalGearStageDrivetrain"])
def test_damage_is_part_of_the_fmu_state(module):
    cls = getattr(module, module.__name__)
    s, vr = new(cls)
    lvr = [vr[n] for n in REAL_LIFE]
    assert s.get_real(lvr)[0] == 0.0
    steps(s, 5, 1e-3)
    state = s._get_fmu_state()
    blob = cls._fmu_state_to_bytes(state)
    steps(s, 5, 1e-3, t0=5e-3)
    first = s.get_real(lvr)
    assert all(np.isfinite(first)) and first[0] > 0
    s._set_fmu_state(state)
    steps(s, 5, 1e-3, t0=5e-3)
    assert s.get_real(lvr) == first
    other, _ = new(cls, name="other")
    other._set_fmu_state(cls._fmu_state_from_bytes(blob))
    steps(other, 5, 1e-3, t0=5e-3)
    assert other.get_real(lvr) == first


def test_torque_reversal_logged_once_and_counted():
    # no clean-start ramp: the transmission error at full strength from the first instant reverses the mesh
    s, vr = new(base_module.HelicalGearStage, {"n_in": 300.0, "T_in": 200.0, "torque.T_r": 0.0, "solver.ramp": 0.0})
    steps(s, 10, 1e-3)
    count = s.get_integer([vr["mesh.reversals"]])[0]
    warn = [m.msg for m in s.log_queue if m.status == Fmi2Status.warning and "torque reversal" in m.msg]
    print(f"\nT_in 200 N m: mesh.reversals {count}; warning: {warn[:1]}")
    assert count > 0 and len(warn) == 1 and "%" not in warn[0]


def test_a_step_too_coarse_for_the_engagement_peaks_is_logged_once_and_counted():
    """2400 r/min (mesh period 0.25 ms) with the fixed step solver.h = 80 us (3.1 samples a period, under
    life.MIN_SAMPLES_PER_MESH_PERIOD): the 12 full steps of every 1 ms are counted in mesh.coarse_steps (the 13th,
    shortened to 40 us to land on the communication point, resolves them), one warning."""
    s, vr = new(base_module.HelicalGearStage, {"n_in": 2400.0, "T_in": 5000.0, "solver.h": 8e-5})
    steps(s, 4, 1e-3)
    coarse = s.get_real([vr["mesh.coarse_steps"]])[0]
    warn = [m.msg for m in s.log_queue if m.status == Fmi2Status.warning and "mesh.coarse_steps" in m.msg]
    print(f"\n2400 r/min at h = 80 us: mesh.coarse_steps {coarse:.0f}; warning: {warn[:1]}")
    assert coarse == 4 * 12 and len(warn) == 1 and "%" not in warn[0]


@pytest.mark.parametrize("module", [base_module, dt_module], ids=["base", "drivetrain"])
def test_online_damage_can_be_turned_off_and_the_run_is_the_same(module):
    """life.online = 0: the damage outputs stay 0 and every other output is the run with the sums on (the
    sums read the run, they do not change it)."""
    cls = getattr(module, module.__name__)
    on, vr = new(cls, name="on")
    off = cls(instance_name="off", resources=str(FMU_SRC))
    off.set_integer([vr["life.online"]], [0])
    off.setup_experiment(0.0)
    off.enter_initialization_mode()
    off.exit_initialization_mode()
    steps(on, 5, 1e-3)
    steps(off, 5, 1e-3)
    lvr = [vr[n] for n in REAL_LIFE]
    idle = [1e12 if n.endswith("L10h") else 0.0 for n in REAL_LIFE]     # L10h of nothing seen: 1e12 h
    assert off.get_real(lvr) == idle and on.get_real(lvr)[0] > 0
    others = [vr[n] for n in OUTPUT_NAMES if n in vr]
    np.testing.assert_array_equal(off.get_real(others), on.get_real(others))
