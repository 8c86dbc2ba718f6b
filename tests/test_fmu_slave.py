"""Tier 2: the pythonfmu slave class in-process, without building an FMU.

The slave is instantiated directly (pythonfmu allows it: ``HelicalGearStage(instance_name=..., resources=...)``)
and driven through the methods the C wrapper calls (set_real, exit_initialization_mode, do_step, get_real,
_get_fmu_state, ...).  Its errors are read from the log queue the wrapper forwards to the host.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from _compare import assert_ulps  # noqa: E402

pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU slave cannot be loaded")

from pythonfmu.enums import Fmi2Status  # noqa: E402
from pythonfmu.fmi2slave import Fmi2Slave  # noqa: E402

import hgrbs  # noqa: E402
from hgrbs import GearStage, OUTPUT_NAMES, SPECS  # noqa: E402
from hgrbs.model import SolverSettings  # noqa: E402

FMU_SRC = Path(__file__).resolve().parents[1] / "fmu_src"      # holds hgrbs/ as an FMU's resources do
MODEL_DIR = FMU_SRC / "models" / "HelicalGearStage"

if str(MODEL_DIR) not in sys.path:        # the slave script lives in its model folder, not in a package
    sys.path.insert(0, str(MODEL_DIR))
import HelicalGearStage as slave_module  # noqa: E402

Slave = slave_module.HelicalGearStage
H_COMM = 1e-4


def new_slave(values=None, name="gs", start_time=0.0, init=True):
    s = Slave(instance_name=name, resources=str(FMU_SRC))
    vr = {v.name: v.value_reference for v in s.vars.values()}
    for k, val in (values or {}).items():
        kind = s._table[vr[k]].type
        {"Real": s.set_real, "Integer": s.set_integer, "String": s.set_string}[kind]([vr[k]], [val])
    if init:
        s.setup_experiment(start_time)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
    return s


def vr_of(s, name):
    return next(v.value_reference for v in s.vars.values() if v.name == name)


def out_vrs(s):
    return [vr_of(s, n) for n in OUTPUT_NAMES]


def run(s, n, h=H_COMM, t0=0.0):
    """n steps of h on the grid t0 + k h; returns the outputs at every point including the start."""
    vrs = out_vrs(s)
    times = t0 + h * np.arange(n + 1)
    out = [s.get_real(vrs)]
    for k in range(n):
        assert s.do_step(times[k], times[k + 1] - times[k]) is True, errors(s)
        out.append(s.get_real(vrs))
    return times, np.array(out)


def errors(s):
    return [m.msg for m in s.log_queue if m.status >= Fmi2Status.discard]


# ---- the variable table ---------------------------------------------------------------------------
def test_table_has_every_parameter_with_its_start_value_and_unit():
    table = {v.name: v for v in slave_module.VARIABLES}
    for spec in SPECS:
        v = table[spec.name]
        assert v.start == spec.default, spec.name
        assert v.type == spec.kind, spec.name
        if v.type == "Real":
            assert v.unit == spec.unit, spec.name
        assert v.causality == spec.causality, spec.name
    for name in OUTPUT_NAMES:
        assert table[name].causality == "output"
    for name in ("solver.method", "solver.h", "solver.rtol", "solver.atol", "n_max"):
        assert table[name].causality == "parameter"
    assert all(v.unit for v in table.values() if v.type == "Real")
    assert all(v.description for v in table.values())


def test_registered_value_references_follow_the_table():
    s = new_slave(init=False)
    assert [v.name for v in s.vars.values()] == [v.name for v in slave_module.VARIABLES]
    assert [v.value_reference for v in s.vars.values()] == list(range(len(slave_module.VARIABLES)))


# ---- initialisation and stepping equal the library ----------------------------------------------------
def test_outputs_at_start_are_the_static_equilibrium(ref_model, ref_static):
    s = new_slave()
    got = np.array(s.get_real(out_vrs(s)))
    from hgrbs import kernel
    # the clean start (solver.ramp, on by default): the excitations are 0 at the start time
    want = kernel.outputs(0.0, ref_static.y, *ref_model.excitation(0.0, ref_model.inputs()))
    assert got[OUTPUT_NAMES.index("mesh.F")] != ref_model.outputs(0.0, ref_static.y, ref_model.inputs())[
        OUTPUT_NAMES.index("mesh.F")]
    assert_ulps(got, want)
    assert errors(s) == []


@pytest.mark.parametrize("method", ["RK4", "DP5"])
def test_do_step_equals_library_run(method):
    n_in = 700.0
    s = new_slave({"n_in": n_in, "gear1.m": 420.0, "solver.method": method})
    times, out = run(s, 100)
    model = GearStage(hgrbs.Parameters({"gear1.m": 420.0}), SolverSettings(method=method))
    ref = model.simulate(times[-1], H_COMM, u=model.inputs(n_in=n_in))
    scale = np.ptp(ref.data, axis=0) + 1e-300
    assert np.max(np.abs(out - ref.data) / scale) < 1e-9


def test_vectorised_getter_equals_pythonfmu_default():
    s = new_slave()
    run(s, 5)
    vrs = [v.value_reference for v in s.vars.values() if s._table[v.value_reference].type == "Real"]
    assert s.get_real(vrs) == Fmi2Slave.get_real(s, vrs)
    assert isinstance(s.get_real(vrs), list)       # the C wrapper reads the result with PyList_GetItem


def test_calculated_parameters():
    s = new_slave({"gear1.teeth": 90})
    p = hgrbs.Parameters({"gear1.teeth": 90})
    assert s.get_real([vr_of(s, "gear1.r_b")])[0] == pytest.approx(p.base_radius(1), rel=1e-15)
    assert s.get_real([vr_of(s, "bearing3.f_ballpass")])[0] == pytest.approx(
        p.frequencies()["bearing3.f_ballpass"], rel=1e-15)


def test_inputs_between_steps_take_effect_on_the_next_step_phase_continuously():
    """A speed change at t1 continues the integrated phase: identical to the library advancing the same
    state with the new input."""
    s = new_slave()
    run(s, 20)
    t1 = 20 * H_COMM
    y1 = s._y.copy()
    s.set_real([vr_of(s, "n_in")], [650.0])
    s.do_step(t1, H_COMM)
    model = GearStage()
    y2 = model.advance(y1, t1, t1 + H_COMM, model.inputs(n_in=650.0))
    assert_ulps(s._y, y2)                                 # doStep's one compiled call and advance
    assert s._y[hgrbs.dofs.PHI] > y1[hgrbs.dofs.PHI]      # phase continues from where it was


@pytest.mark.parametrize("method", ["RK4", "DP5"])
def test_state_round_trip_continues_bit_for_bit(method):
    s = new_slave({"solver.method": method})
    run(s, 20)
    state = s._get_fmu_state()
    blob = Slave._fmu_state_to_bytes(state)
    t1 = 20 * H_COMM
    _, first = run(s, 30, t0=t1)
    s._set_fmu_state(state)
    _, again = run(s, 30, t0=t1)
    np.testing.assert_array_equal(first, again)
    # a serialised state restored into another instance (with other parameters set) continues the same
    other = new_slave({"gear1.m": 300.0, "solver.method": "RK4"})
    run(other, 3)
    other._set_fmu_state(Slave._fmu_state_from_bytes(blob))
    _, restored = run(other, 30, t0=t1)
    np.testing.assert_array_equal(first, restored)
    assert other.model.solver.method == method


def test_two_instances_are_independent():
    a, b = new_slave(name="a"), new_slave({"n_in": 800.0, "T_in": 20000.0}, name="b")
    vrs = out_vrs(a)
    outa, outb = [], []
    times = H_COMM * np.arange(31)            # the grid run() uses: bitwise comparable
    for k in range(30):
        t, h = times[k], times[k + 1] - times[k]
        assert a.do_step(t, h) and b.do_step(t, h)
        outa.append(a.get_real(vrs))
        outb.append(b.get_real(vrs))
    _, alone_a = run(new_slave(name="a2"), 30)
    _, alone_b = run(new_slave({"n_in": 800.0, "T_in": 20000.0}, name="b2"), 30)
    np.testing.assert_array_equal(np.array(outa), alone_a[1:])
    np.testing.assert_array_equal(np.array(outb), alone_b[1:])


def test_rk4_results_do_not_depend_on_the_communication_step():
    _, fine = run(new_slave(), 100, h=1e-4)
    _, coarse = run(new_slave(), 20, h=5e-4)
    common = fine[::5]
    scale = np.ptp(fine, axis=0) + 1e-300
    assert np.max(np.abs(common - coarse) / scale) < 1e-6


# ---- errors: logged, refused, never raised --------------------------------------------------------------
BAD = [
    ("T_in", math.nan, ["T_in", "nan", "finite"]),
    ("T_in", math.inf, ["T_in", "inf", "finite"]),
    ("n_in", -1.0, ["n_in", "-1.0", "[0, 3000]"]),
    ("n_in", 3500.0, ["n_in", "3500.0", "[0, 3000]"]),
    ("rho_1", 2e-3, ["rho_1", "0.002", "[0, 0.001]"]),
    ("rho_2", -1e-6, ["rho_2", "-1e-06", "[0, 0.001]"]),
    ("gear1.m", 0.0, ["gear1.m", "0.0", "(0, inf)"]),
    ("bearing2.f_i", 0.4, ["bearing2.f_i", "0.4", "(0.5, 1]"]),
    ("bearing1.N_b", 40, ["bearing1.N_b", "40", "[3, 16]"]),
    ("solver.h", -1e-5, ["solver.h", "-1e-05", "[0, 0.001]"]),
    ("solver.method", "RK45", ["solver.method", "RK45", "RK4, DP5"]),
]


@pytest.mark.parametrize("name,value,words", BAD, ids=[f"{b[0]}={b[1]}" for b in BAD])
def test_bad_value_is_logged_and_refuses_the_step(name, value, words):
    s = new_slave({name: value})             # set before initialisation: never raises
    assert s.do_step(0.0, H_COMM) is False
    errs = errors(s)
    assert errs, "no error was logged"
    assert all(w in errs[0] for w in words), errs[0]
    assert all(np.isfinite(s.get_real(out_vrs(s)[:1])))
    # a new instance works afterwards
    ok = new_slave(name="fresh")
    assert ok.do_step(0.0, H_COMM) is True and errors(ok) == []


def test_bad_input_during_the_run_is_refused():
    s = new_slave()
    run(s, 5)
    last = s.get_real(out_vrs(s))
    s.set_real([vr_of(s, "T_in")], [math.nan])
    assert s.do_step(5 * H_COMM, H_COMM) is False
    assert "T_in" in errors(s)[0]
    assert s.get_real(out_vrs(s)) == last        # outputs keep the last good state, never NaN


def test_n_in_is_checked_against_n_max():
    s = new_slave({"n_max": 4000.0, "n_in": 3500.0})
    assert s.do_step(0.0, H_COMM) is True, errors(s)
    s = new_slave({"n_in": 1200.0, "n_max": 1000.0})       # n_max lowered after n_in: checked at init
    assert s.do_step(0.0, H_COMM) is False
    assert "n_in" in errors(s)[0] and "1000" in errors(s)[0]


def test_parameter_change_after_initialisation_is_refused():
    s = new_slave()
    s.set_real([vr_of(s, "gear1.m")], [300.0])
    assert s.do_step(0.0, H_COMM) is False
    assert "gear1.m" in errors(s)[0] and "exitInitializationMode" in errors(s)[0]


@pytest.mark.parametrize("h", [5e-4, 1.5e-4])
def test_a_step_above_the_stability_limit_is_refused_at_initialization(h):
    """RK4's limit h_stab = 2.785 / omega_max comes from the linearisation at the start: a solver.h above
    0.9 h_stab is refused (pythonfmu ignores exitInitializationMode's status: the first doStep reports it)."""
    s = new_slave({"solver.h": h})
    assert s.do_step(0.0, 1e-3) is False
    e = errors(s)[0]
    assert "solver.h" in e and repr(h) in e and "stability limit" in e and "h_stab" in e, e


def test_a_divergence_is_an_error_and_no_output_leaves_the_bounds():
    """A torque no gearbox carries (1e12 N.m, which the stability check at the start cannot see) drives the
    state beyond the stated bounds: the step fails naming the bound, the outputs keep the last good values."""
    from hgrbs.statistics import MAX_DISPLACEMENT
    s = new_slave()
    vrs = out_vrs(s)
    for k in range(5):
        assert s.do_step(k * 1e-3, 1e-3)
    s.set_real([vr_of(s, "T_in")], [1e12])
    ok = True
    for k in range(5, 200):
        ok = s.do_step(k * 1e-3, 1e-3)
        if not ok:
            break
    assert ok is False, "the run did not fail"
    assert "bound" in errors(s)[0] or "finite" in errors(s)[0], errors(s)
    out = np.array(s.get_real(vrs))
    assert np.all(np.isfinite(out))
    disp = [i for i, n in enumerate(OUTPUT_NAMES[:22]) if not n.endswith("theta")]
    assert np.abs(out[disp]).max() <= MAX_DISPLACEMENT
    assert s.do_step((k + 1) * 1e-3, 1e-3) is False       # sticky until reset / state restore


def test_log_messages_escape_percent():
    s = new_slave({"solver.method": "50%d"})
    msgs = [m.msg for m in s.log_queue if m.status >= Fmi2Status.error]
    assert msgs and "50%%d" in msgs[0] and "50%d" not in msgs[0].replace("%%", "")


def test_cross_parameter_rule_is_reported_at_initialisation():
    s = new_slave({"bearing1.d_m": 0.03})     # smaller than the ball diameter 0.033338 m
    assert s.do_step(0.0, H_COMM) is False
    assert "bearing1.d_m" in errors(s)[0]


def test_solver_settings_reach_the_model():
    s = new_slave({"solver.method": "DP5", "solver.rtol": 1e-7, "solver.atol": 1e-10})
    assert s.model.solver == SolverSettings(method="DP5", rtol=1e-7, atol=1e-10)
    run(s, 5)
    assert s.model.h_next != s.model.solver.h    # DP5 adapted its step: the memory the state saves


def test_getter_handles_any_reference_list_and_never_raises():
    s = new_slave()
    run(s, 3)
    outs = out_vrs(s)
    perm = outs[::-3] + outs[:2]                       # reversed, strided, repeated
    want = Fmi2Slave.get_real(s, perm)
    assert s.get_real(perm) == want and s.get_real(perm) == want   # miss, then the kept request
    assert s.get_real(outs[5:9]) == Fmi2Slave.get_real(s, outs[5:9])
    assert s.get_real([]) == []
    method_vr = vr_of(s, "solver.method")
    got = s.get_real([outs[0], method_vr])              # a String's reference: an error, not an exception
    assert len(got) == 2 and all(math.isnan(x) for x in got)
    assert f"value reference {method_vr}" in errors(s)[0]
    assert s.get_real([10_000])[0] != s.get_real([10_000])[0]   # NaN, no IndexError


def test_jit_cache_copy_is_keyed_by_content_and_old_copies_are_pruned(tmp_path, monkeypatch):
    import os
    import shutil
    import time
    from hgrbs_fmi import physics
    src = tmp_path / "res"
    shutil.copytree(FMU_SRC / "hgrbs", src / "hgrbs", ignore=shutil.ignore_patterns("__pycache__"))
    key = physics.content_key(src / "hgrbs")
    (src / "hgrbs" / "units.py").write_text((src / "hgrbs" / "units.py").read_text() + "\n# edit\n")
    assert physics.content_key(src / "hgrbs") != key           # any edit: a new cache folder
    root = tmp_path / "cache"
    for name, age_days in (("stale", 30), ("recent", 1)):
        (root / name).mkdir(parents=True)
        (root / name / ".last-used").touch()
        t = time.time() - age_days * 86400
        os.utime(root / name / ".last-used", (t, t))
    (root / "current").mkdir()
    physics.mark_used_and_prune(root, root / "current")
    assert sorted(p.name for p in root.iterdir()) == ["current", "recent"]


# ---- initialization mode: outputs follow the values set, solved lazily ------------------------------------
@pytest.fixture
def count_static(monkeypatch):
    """Counts GearStage.static_equilibrium calls (the ~0.15 s solve)."""
    calls = []
    orig = GearStage.static_equilibrium

    def counted(self, *a, **kw):
        calls.append(a)
        return orig(self, *a, **kw)
    monkeypatch.setattr(GearStage, "static_equilibrium", counted)
    return calls


def test_outputs_in_initialization_mode_are_the_static_equilibrium_of_the_values_set(count_static):
    s = new_slave(init=False)
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    vrs = out_vrs(s)
    ix = {n: i for i, n in enumerate(OUTPUT_NAMES)}
    for k, v in (("n_in", 700.0), ("T_in", 15000.0), ("gear1.m", 420.0), ("gear1.teeth", 90)):
        ({"gear1.teeth": s.set_integer}.get(k, s.set_real))([vr_of(s, k)], [v])
    assert count_static == []                            # setting solves nothing
    got = np.array(s.get_real(vrs))
    p = hgrbs.Parameters({"gear1.m": 420.0, "gear1.teeth": 90})
    m = GearStage(p)
    u = m.inputs(n_in=700.0, T_in=15000.0)
    want = hgrbs.kernel.outputs(0.0, m.static_equilibrium(u).y, *m.excitation(0.0, u))    # the clean start
    assert_ulps(got, want)
    assert got[ix["n_out"]] == pytest.approx(700.0 * p.ratio, rel=1e-12) and p.ratio != hgrbs.Parameters().ratio
    assert got[ix["n_out"]] != 0.0 and got[ix["mesh.F"]] > 0.0
    assert len(count_static) == 2                         # the slave's solve, and this test's own
    assert s.get_real(vrs) == got.tolist() and len(count_static) == 2     # nothing changed: no new solve
    # calculated parameters and ball-pass outputs follow too, without a static solve
    assert s.get_real([vr_of(s, "gear1.r_b")])[0] == pytest.approx(p.base_radius(1), rel=1e-15)
    s.set_integer([vr_of(s, "bearing3.N_b")], [13])
    q = p.replace({"bearing3.N_b": 13})
    assert s.get_real([vr_of(s, "bearing3.f_ballpass")])[0] == pytest.approx(
        q.frequencies(700.0)["bearing3.f_ballpass"], rel=1e-15)
    assert len(count_static) == 2
    # a change, a read: one new solve; exitInitializationMode reuses it and the outputs stay the same
    s.set_real([vr_of(s, "T_in")], [12000.0])
    again = np.array(s.get_real(vrs))
    assert len(count_static) == 3 and again[ix["mesh.F"]] < got[ix["mesh.F"]]
    s.exit_initialization_mode()
    assert len(count_static) == 3
    np.testing.assert_array_equal(s.get_real(vrs), again)
    assert errors(s) == []
    # and the run from there equals the library's from its own initialisation
    _, out = run(s, 20)
    ref = GearStage(q).simulate(20 * H_COMM, H_COMM, u=GearStage(q).inputs(n_in=700.0, T_in=12000.0))
    assert np.max(np.abs(out - ref.data) / (np.ptp(ref.data, axis=0) + 1e-300)) < 1e-9


def test_exit_solves_when_nothing_was_read_or_something_changed_after_the_read(count_static):
    s = new_slave({"n_in": 650.0})
    assert len(count_static) == 1                         # nothing read in initialization mode
    s = new_slave(init=False)
    s.enter_initialization_mode()
    s.get_real(out_vrs(s))
    s.set_real([vr_of(s, "n_in")], [650.0])
    s.exit_initialization_mode()
    assert len(count_static) == 3
    ref = new_slave({"n_in": 650.0})
    assert s.get_real(out_vrs(s)) == ref.get_real(out_vrs(ref))


def test_initialization_mode_read_with_a_bad_combination_warns_and_never_raises():
    s = new_slave({"bearing1.d_m": 0.03}, init=False)     # smaller than the ball diameter: rule at init
    s.enter_initialization_mode()
    got = s.get_real(out_vrs(s))
    assert len(got) == len(OUTPUT_NAMES) and all(np.isfinite(got))
    warn = [m.msg for m in s.log_queue if m.status == Fmi2Status.warning]
    assert any("bearing1.d_m" in w for w in warn), warn
    assert errors(s) == []                                # a read is not an error; exit is
    s.exit_initialization_mode()
    assert s.do_step(0.0, H_COMM) is False and "bearing1.d_m" in errors(s)[0]


def test_ball_pass_outputs_follow_n_in_when_read_not_on_every_set(monkeypatch):
    s = new_slave()
    calls = []
    orig = hgrbs.Parameters.frequencies

    def counted(self, *a, **kw):
        calls.append(a)
        return orig(self, *a, **kw)
    monkeypatch.setattr(hgrbs.Parameters, "frequencies", counted)
    n_vr, fb = vr_of(s, "n_in"), [vr_of(s, f"bearing{j}.f_ballpass") for j in range(1, 5)]
    for k in range(50):                                   # as a master sets n_in every step
        s.set_real([n_vr], [500.0 + k])
        assert s.do_step(k * H_COMM, H_COMM)
    assert calls == []
    got = s.get_real(fb)
    want = orig(hgrbs.Parameters(), 549.0)
    assert got == pytest.approx([want[f"bearing{j}.f_ballpass"] for j in range(1, 5)], rel=1e-15)
    assert s.get_real(fb) == got and len(calls) == 1      # n_in unchanged: not recomputed
    assert Fmi2Slave.get_real(s, fb) == got               # pythonfmu's per-variable getters agree


def test_setting_the_same_values_again_in_initialization_mode_solves_nothing_new(count_static):
    """As a master's N initialisation passes do: set, read, set the same, read."""
    s = new_slave(init=False)
    s.enter_initialization_mode()
    vrs, n_vr = out_vrs(s), vr_of(s, "n_in")
    for _ in range(4):
        s.set_real([n_vr], [640.0])
        s.set_string([vr_of(s, "solver.method")], ["RK4"])
        got = s.get_real(vrs)
    assert len(count_static) == 1
    s.set_real([n_vr], [641.0])
    assert s.get_real(vrs) != got and len(count_static) == 2


# ---- the base (hgrbs_fmi.slave), through the drivetrain slaves -------------------------------------------
def _drivetrain(model):
    d = FMU_SRC / "models" / model
    if str(d) not in sys.path:
        sys.path.insert(0, str(d))
    import importlib
    return getattr(importlib.import_module(model), model)


@pytest.mark.parametrize("model,inputs", [("DrivetrainWind", {}), ("DrivetrainRotor", {"v": 13.0, "n_in": 480.0}),
                                          ("DrivetrainGenerator", {"n_gen": 2100.0})])
def test_drivetrain_state_is_tagged_json_and_continues_bit_for_bit(model, inputs):
    import json
    from hgrbs_fmi.slave import STATE_FORMAT
    cls = _drivetrain(model)
    s = cls(instance_name="d", resources=str(FMU_SRC))
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    for n, x in inputs.items():
        s.set_real([s.vr(n)], [x])
    outs = [i for i, v in enumerate(s._table) if v.causality == "output"]

    def go(k0):
        r = []
        for k in range(k0, k0 + 10):
            assert s.do_step(k * 0.05, 0.05)
            r.append(s.get_real(outs))
        return r
    go(0)
    state = s._get_fmu_state()
    blob = cls._fmu_state_to_bytes(state)
    assert json.loads(blob)["format"] == STATE_FORMAT          # JSON, not pickle
    a = go(10)
    s._set_fmu_state(cls._fmu_state_from_bytes(blob))
    assert go(10) == a
    assert errors(s) == []


def test_drivetrain_parameter_rule_is_the_components_and_value_is_not_taken():
    cls = _drivetrain("DrivetrainRotor")
    s = cls(instance_name="r", resources=str(FMU_SRC))
    vr = s.vr("R")
    s.set_real([vr], [0.0])                                     # R > 0: the open bound of its DTParam rule
    assert s.get_real([vr]) == [35.0]
    assert "'R' = 0.0 m" in errors(s)[0] and "(0, inf)" in errors(s)[0]
    s.exit_initialization_mode()                                # sticky: refused
    assert s.do_step(0.0, 1e-3) is False


def test_sticky_error_is_cleared_by_restoring_a_state():
    s = new_slave()
    good = s._get_fmu_state()
    s.set_real([vr_of(s, "T_in")], [math.nan])
    assert s.do_step(0.0, H_COMM) is False and s.do_step(0.0, H_COMM) is False
    s._set_fmu_state(good)
    assert s.do_step(0.0, H_COMM) is True
    s._set_fmu_state({"format": "something else"})             # not raised, logged
    assert "not a state of this FMU" in errors(s)[-1]


# ---- one set of defaults for the library and the FMU (variant_parameters.csv) ---------------------------
def _variant_slave(values=None, init=True):
    cls = _drivetrain("HelicalGearStageDrivetrain")
    s = cls(instance_name="v", resources=str(FMU_SRC))
    for k, val in (values or {}).items():
        s.set_real([s.vr(k)], [val])
    if init:
        s.setup_experiment(0.0)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
    return s


def test_variant_defaults_are_the_librarys():
    """input.J, n_0 and T_load start from the same rows (variant_parameters.csv) in the library and the FMU."""
    from hgrbs import GearStageDrivetrain
    from hgrbs.variant import N_0, SPEC
    m = GearStageDrivetrain()
    s = _variant_slave(init=False)
    assert m.params["input.J"] == SPEC["input.J"].default == s.value("input.J") == 73.0
    assert m.params["input.J"] != hgrbs.Parameters()["input.J"]          # the base keeps its own 2 kg.m2
    assert s.value("n_0") == N_0 == SPEC["n_0"].default
    assert s.value("T_load") == pytest.approx(m.inputs()[1], rel=1e-15)
    # a dict is taken over the variant's defaults, a Parameters object as it is
    assert GearStageDrivetrain({"mesh.e_r": 0.0}).params["input.J"] == 73.0
    assert GearStageDrivetrain(hgrbs.Parameters({"input.J": 5.0})).params["input.J"] == 5.0


def test_variant_t_load_follows_the_t_in_the_host_sets_as_the_library():
    from hgrbs import GearStageDrivetrain
    T_in = 2.0e5
    s = _variant_slave({"T_in": T_in})
    assert s.value("T_load") == pytest.approx(GearStageDrivetrain().inputs(T_in=T_in)[1], rel=1e-15)
    same = _variant_slave({"T_in": T_in, "T_load": s.value("T_load")})   # the same, set by the host
    outs = [i for i, v in enumerate(s._table) if v.causality == "output"]
    for k in range(5):
        assert s.do_step(k * 1e-3, 1e-3) and same.do_step(k * 1e-3, 1e-3), errors(s)
    assert s.get_real(outs) == same.get_real(outs)
    # a T_load the host sets is kept, even when it equals the start value
    start = s._table[s.vr("T_load")].start
    s2 = _variant_slave({"T_in": T_in, "T_load": start})
    assert s2.value("T_load") == start


def test_an_open_lower_bound_is_declared_as_the_smallest_accepted_value():
    """input.J's rule is (0, inf): the model description's min is the smallest double above 0, and the FMU
    accepts it (min = 0 was declared, and 0 refused)."""
    for s in (new_slave(init=False), _variant_slave(init=False)):
        v = s._table[s.vr("input.J")]
        assert v.min == math.nextafter(0.0, 1.0)
        s.set_real([s.vr("input.J")], [v.min])
        assert errors(s) == [] and s.value("input.J") == v.min


def test_the_first_compile_is_announced_once_per_cache():
    """A slave whose model has not run from this copy of hgrbs says so at instantiation (a warning, which
    hosts show in their default mode), with what happens and how long; its first doStep leaves the marker,
    and the next instance is silent."""
    from hgrbs_fmi.physics import warm_marker
    for cls in (Slave, _drivetrain("HelicalGearStageDrivetrain")):
        marker = warm_marker(hgrbs, cls.__name__)
        marker.unlink(missing_ok=True)
        s = cls(instance_name="cold", resources=str(FMU_SRC))
        said = [m.msg for m in s.log_queue if m.status == Fmi2Status.warning and "first use" in m.msg]
        assert len(said) == 1 and "compiles" in said[0] and "once" in said[0] and "min" in said[0], said
        s.setup_experiment(0.0)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
        assert not marker.exists()
        assert s.do_step(0.0, 1e-3) and marker.exists()
        again = cls(instance_name="warm", resources=str(FMU_SRC))
        assert not [m for m in again.log_queue if "first use" in m.msg]
