"""The coupling ports through the slaves in-process (pythonfmu instantiates them directly): the drivetrain
variant's FMU state round trip restores its angles and mean speeds bit for bit, and the drivetrain rotor logs a
warning when the stage's speed at the first step does not match its own start (a forgotten n_0)."""
from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU slaves cannot be loaded")

from pythonfmu.enums import Fmi2Status  # noqa: E402

FMU_SRC = Path(__file__).resolve().parents[1] / "fmu_src"
PORTS = ("omega_in", "omega_out", "phi_in", "phi_out", "omega_in_mean", "omega_out_mean")


def _cls(model):
    d = FMU_SRC / "models" / model
    if str(d) not in sys.path:
        sys.path.insert(0, str(d))
    return getattr(importlib.import_module(model), model)


def _init(s, values=None):
    for n, x in (values or {}).items():
        s.set_real([s.vr(n)], [x]) if s._table[s.vr(n)].type == "Real" else s.set_integer([s.vr(n)], [x])
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    return s


def _messages(s, level):
    return [m.msg for m in s.log_queue if m.status == level]


def test_stage_state_round_trip_restores_angles_and_mean_speeds_bit_for_bit():
    cls = _cls("HelicalGearStageDrivetrain")
    s = _init(cls(instance_name="st", resources=str(FMU_SRC)), {"T_load": 7000.0, "solver.h": 5e-5})
    vrs = [s.vr(n) for n in PORTS]
    start = s.get_real(vrs)
    assert start[4] == start[0] and start[5] == start[1]          # at the start: the point speeds
    t = 0.0
    for _ in range(3):
        assert s.do_step(t, 1e-3)
        t += 1e-3
    saved = s.get_real(vrs)
    blob = cls._fmu_state_to_bytes(s._get_fmu_state())
    ahead = []
    for k in range(3):
        assert s.do_step(t + k * 1e-3, 1e-3)
        ahead.append(s.get_real(vrs))
    assert ahead[-1][2] != saved[2]
    s._set_fmu_state(cls._fmu_state_from_bytes(blob))
    assert s.get_real(vrs) == saved                               # bit for bit, the angles and the means
    again = []
    for k in range(3):
        assert s.do_step(t + k * 1e-3, 1e-3)
        again.append(s.get_real(vrs))
    assert again == ahead
    assert [m for m in s.log_queue if m.status >= Fmi2Status.discard] == []


def _rotor(values):
    cls = _cls("DrivetrainRotor")
    return _init(cls(instance_name="rotor", resources=str(FMU_SRC)), values)


@pytest.mark.parametrize("coupling", [0, 1])
def test_rotor_warns_when_the_stage_starts_at_another_speed(coupling):
    """n_rotor0 24.31 rpm (486.2 r/min at the stage input): a stage at its default n_0 = 500 r/min (2.8 %
    off, beyond n_in_tol = 1 %) is logged once at the first doStep, naming both speeds and the n_0 to set; a
    matching stage is not; a first step at speed 0 (fmpy's zero inputs) defers the check to the next step."""
    speed = "n_in" if coupling == 0 else "omega_in_mean"
    scale = 1.0 if coupling == 0 else math.pi / 30.0
    for n_stage, first, warned in ((500.0, None, True), (486.2, None, False), (500.0, 0.0, True),
                                   (486.2, 0.0, False)):
        s = _rotor({"n_rotor0": 24.31, "shaft_coupling": coupling})
        s.set_real([s.vr(speed)], [(n_stage if first is None else first) * scale])
        assert s.do_step(0.0, 1e-3)
        if first is not None:
            assert _messages(s, Fmi2Status.warning) == []             # deferred
            s.set_real([s.vr(speed)], [n_stage * scale])
        assert s.do_step(1e-3, 1e-3) and s.do_step(2e-3, 1e-3)
        w = [m for m in _messages(s, Fmi2Status.warning) if "n_0" in m]
        if warned:
            assert len(w) == 1 and "500 rpm" in w[0] and "486.2 rpm" in w[0] and "n_in_tol = 0.01" in w[0], w
        else:
            assert w == []
        assert [m for m in s.log_queue if m.status >= Fmi2Status.discard] == []


def test_rotor_torque_follows_a_new_angle_at_once():
    """shaft_coupling 1: read right after a step (the inputs it stepped with) T_in is the step's end; set a new
    phi_in and the torque is k (rotor angle - phi_in / ratio_up) + c (omega_r - omega_in_mean / ratio_up)."""
    s = _rotor({"shaft_coupling": 1})
    w = 400.0 * math.pi / 30.0
    s.set_real([s.vr("phi_in"), s.vr("omega_in_mean")], [0.0, w])
    assert s.do_step(0.0, 1e-3)
    T_end = s.get_real([s.vr("T_shaft")])[0]
    s.set_real([s.vr("phi_in")], [w * 1e-3])                     # the stage moved at the mean speed
    assert s.get_real([s.vr("T_shaft")])[0] == pytest.approx(T_end, rel=1e-12)
    s.set_real([s.vr("phi_in")], [w * 1e-3 + 1e-4])              # it moved 0.1 mrad further
    T_new = s.get_real([s.vr("T_shaft")])[0]
    assert T_new == pytest.approx(T_end - s.value("k_shaft") * 1e-4 / s.value("ratio_up"), rel=1e-9)


def test_rotor_refuses_a_state_of_another_length():
    """The rotor's state has 5 entries (the angle coupling's rotor angle): a 4-entry state (an older version)
    is refused with a message, never handed to the compiled step."""
    s = _rotor({})
    st = s._get_fmu_state()
    st["component"]["x"] = st["component"]["x"][:4]
    s._set_fmu_state(st)
    msgs = [m.msg for m in s.log_queue if m.status >= Fmi2Status.discard]
    assert msgs and "5" in msgs[-1] and "another version" in msgs[-1]
