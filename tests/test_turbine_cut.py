"""The turbine cut across the rotor's inertia (build/DrivetrainRotorCut.ssp: the rotor's inertia, the low-speed
shaft and the upstream stages inside the gear stage, every part at 10 ms) against the
reference five-FMU system (build/Drivetrain.ssp, cut at the stiff shaft, every part at 1 ms) in the same
class-A turbulence (hgrbs_tools.studies.equivalence; benchmarks/bench_dlc.py --equivalence holds it on three
600 s cases)."""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
WIND, SEED, TRANSIENT, T_END = 14.0, 1, 8.0, 20.0     # above rated: ROSCO pitching, the loads swinging
# the hub-point wind (Wind.field 0): the harsher of the two winds, with the torque leaving rated in its lulls
# within the 12 s (the rotor-effective wind holds it at rated there, which leaves the torque's DEL nothing to
# compare); the equivalence of issue 23 was measured in it
HUB = 0


@pytest.fixture(scope="module")
def runs():
    from hgrbs_tools.studies import equivalence as E
    for p in (E.REFERENCE, E.FAST):
        if not p.is_file():
            pytest.skip(f"{p} is not built (python build_fmu.py)")
    return {"reference": E.run_case(E.REFERENCE, WIND, SEED, T_END, field=HUB),
            "half step": E.run_case(E.REFERENCE, WIND, SEED, T_END, step=5e-4, field=HUB),
            "fast": E.run_case(E.FAST, WIND, SEED, T_END, field=HUB)}


def _rows(runs):
    from hgrbs_tools.studies import equivalence as E
    return {q: (a, b, d) for q, _u, a, b, d in E.compare(runs["reference"], runs["fast"], TRANSIENT)}


def test_the_stage_at_2_ms_beside_10_ms_parts_is_the_10_ms_trajectory(runs):
    """The package steps every part at 10 ms; the comparisons record the stage every 2 ms beside the others' 10 ms
    (equivalence.FAST_STEPPING, the runner's step multiples).  The stage's inputs change only at the others'
    10 ms steps, so its trajectory is the package's own: at every 10 ms point the two runs agree to rounding."""
    from hgrbs_tools.hosts.ssp_runner import package_step
    from hgrbs_tools.studies import equivalence as E
    f = runs["fast"]
    assert package_step(E.FAST) == pytest.approx(1e-2)
    assert f["step"] == pytest.approx(2e-3)
    assert f["multiples"] == {"Wind": 5, "Rotor": 5, "GearStage": 1, "Generator": 5, "Controller": 5}
    assert runs["reference"]["multiples"] == dict.fromkeys(f["multiples"], 1)
    own = E.run_case(E.FAST, WIND, SEED, T_END, dt_out=1e-2, step=1e-2, multiples={}, field=HUB)   # the package's own
    assert own["multiples"] == dict.fromkeys(f["multiples"], 1) and own["step"] == pytest.approx(1e-2)
    for ch in ("GearStage.lss.T", "GearStage.mesh.F", "GearStage.bearing3.F_y", "Generator.P_el",
               "GearStage.gear1.damage_F"):
        a, b = np.asarray(f["res"][ch])[::5], np.asarray(own["res"][ch])
        assert a.shape == b.shape
        # to rounding: the frame is rebased at every communication point, 2 ms against 10 ms (5e-9 after 20 s)
        np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-9 * np.max(np.abs(b)), err_msg=ch)
    x = np.asarray(f["res"]["GearStage.lss.T"])
    assert np.count_nonzero(np.diff(x)) > 0.9 * (x.size - 1)            # the stage's own output: every 2 ms


def test_means_and_extremes_equal_the_reference(runs):
    """Rotor speed, electrical power and mesh force (its extremes over every internal step): mean, max and
    min within 0.5 % of the 1 ms reference (issue 23; an extreme's difference relative to the larger of its value
    and the record's range)."""
    rows = _rows(runs)
    for name in ("rotor speed", "electrical power", "mesh force"):
        for what in ("mean", "max", "min"):
            a, b, d = rows[f"{name} {what}"]
            assert abs(d) < 5e-3, (name, what, a, b)


def test_online_damage_equals_the_reference(runs):
    """Each bearing's (ISO 281 and ball-load) and gear's (root, flank) damage over the record, the stage's own
    sums at every internal step: within 1 % of the reference."""
    rows = _rows(runs)
    dmg = {q: v for q, v in rows.items() if "damage" in q}
    assert len(dmg) == 12
    for q, (a, b, d) in dmg.items():
        assert a > 0 and abs(d) < 1e-2, (q, a, b)


def test_shaft_torque_dels_are_nearer_the_converged_reference_than_the_1_ms_reference(runs):
    """The reference's cut through the 4.8e8 N.m/rad shaft carries a first-order coupling error: its low-speed
    shaft torque's DEL falls as its step is halved (measured: m = 3 at 1, 0.5, 0.25 ms: 161.7, 157.7, 155.8
    kN.m, the rotor cut 153.5).  The rotor cut has no stiff spring across a boundary: its DELs are within 1 % of
    the reference extrapolated to a zero step from 1 and 0.5 ms (2 R(h/2) - R(h)), and nearer it than the 1 ms
    reference; the generator torque's (no stiff coupling in its path) within 1 % of the 1 ms reference."""
    from hgrbs_tools.loads.lifetime import damage_equivalent_load as DEL
    from hgrbs_tools.studies.equivalence import DEL_M

    def dels(run, ch):
        x = np.asarray(run["res"][ch])[run["t"] > TRANSIENT - 1e-9]
        return np.array([DEL(x, m, T_END - TRANSIENT) for m in DEL_M])
    r1, r2 = dels(runs["reference"], "Rotor.T_shaft"), dels(runs["half step"], "Rotor.T_shaft")
    fast = dels(runs["fast"], "GearStage.lss.T")
    limit = 2 * r2 - r1
    assert np.all(r2 < r1)                                  # the reference converges from above ...
    assert np.all(np.abs(fast / limit - 1) < 1e-2), fast / limit - 1
    assert np.all(np.abs(fast / limit - 1) < np.abs(r1 / limit - 1))     # ... towards the rotor cut
    g_ref, g_fast = dels(runs["reference"], "Generator.T_gen"), dels(runs["fast"], "Generator.T_gen")
    assert np.all(np.abs(g_fast / g_ref - 1) < 1e-2)


def test_a_stop_off_the_slow_parts_grid_is_refused():
    from hgrbs_tools.hosts.ssp_runner import SSPError, SSPRunner
    from hgrbs_tools.studies.equivalence import FAST
    if not FAST.is_file():
        pytest.skip(f"{FAST} is not built")
    with SSPRunner(FAST) as r:
        assert r.step_multiples == {}
        with pytest.raises(SSPError, match=r"Wind's steps of 5 x 0.002"):
            r.run(0.006, 2e-3, multiples={"Wind": 5})
