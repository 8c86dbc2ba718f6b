"""The gear stage's drivetrain variant as an FMU (HelicalGearStageDrivetrain.fmu) and ssp/Drivetrain closed
through it, in the three hosts: the project's runner, fmpy (``fmpy.ssp.simulation.simulate_ssp``, fmpy's own master)
and OSP libcosim (``CosimExecution.from_ssp_file``).

- the model description: no output depends directly on an input (ModelStructure), fmpy validate clean;
- every FMU of the project accepts a step with all its inputs at 0 (fmpy's first step);
- state save/restore covers the frame speed and the energy states; bad inputs are refused, named;
- fmpy's simulate_ssp runs both packages (system.ssv as its parameter_set); the three hosts agree;
- a 1 % disturbance of the rotor speed decays at 1 ms (the cut at the compliant shaft is stable);
- hgrbs_fmi loaded once per process from a folder fmpy deleted: the drivetrain FMUs load after it.
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="fmpy is not installed: no FMU host")
pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMUs cannot be built")

FMUS = ("HelicalGearStage", "HelicalGearStageDrivetrain", "DrivetrainWind", "DrivetrainRotor", "DrivetrainGenerator")


@pytest.fixture(scope="module")
def built(built_packages):
    return built_packages


def _slave(fmu: Path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(fmu))
    d = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    s.instantiate()
    return s, md, d, {v.name: v.valueReference for v in md.modelVariables}


def _disturbed(tmp_path, J=None):
    """A 1 % rotor-speed disturbance at 11 m/s steady wind (the stage starts at the undisturbed speed)."""
    from hgrbs.ssv import write_ssv
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(11.0, i_ref=0.0)
    vals["Rotor.n_rotor0"] = (1.01 * vals["Rotor.n_rotor0"][0], "rpm", "Real")
    if J is not None:
        vals["GearStage.input.J"] = (J, "kg.m2", "Real")
    return write_ssv(tmp_path / "disturbed.ssv", vals, name="disturbed"), vals


def _ratio_up():
    from hgrbs_tools.turbine import definition as tu
    return tu.read_turbine()["ratio_up"]


# ---- the model description ------------------------------------------------------------------------------
def test_variant_validates_and_declares_no_direct_feedthrough(built):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    from lxml import etree
    from hgrbs.dofs import DRIVETRAIN_OUTPUT_NAMES
    fmu = built / "HelicalGearStageDrivetrain.fmu"
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == "HelicalGearStageDrivetrain"
    v = {x.name: x for x in md.modelVariables}
    outs = [x.name for x in md.modelVariables if x.causality == "output"]
    from hgrbs.statistics import STAT_NAMES
    from hgrbs.life_online import LIFE_NAMES
    # the outputs of the first release, the interval statistics, then the ports, then the damage since the
    # start, the rotor side, then the engagement peaks' sums, each appended after the others (value references
    # are append-only: the model folder's list)
    ports = ("omega_in", "omega_out", "phi_in", "phi_out", "omega_in_mean", "omega_out_mean")
    rotor_side = ("n_rotor", "lss.T", "lss.twist", "energy.aero_work", "energy.rotor_side_loss",
                  "energy.rotor_side")
    first = [n for n in DRIVETRAIN_OUTPUT_NAMES if n not in ports + rotor_side]
    n_life = LIFE_NAMES.index("mesh.reversals") + 1                  # the damage sums of the first life release
    assert outs == (first + list(STAT_NAMES) + list(ports) + list(LIFE_NAMES[:n_life]) + list(rotor_side)
                    + list(LIFE_NAMES[n_life:]))
    for n, unit in zip(ports + rotor_side, ("rad/s", "rad/s", "rad", "rad", "rad/s", "rad/s",
                                            "rpm", "N.m", "rad", "J", "J", "J")):
        assert v[n].unit == unit, n
    assert [x.name for x in md.modelVariables if x.causality == "input"] == ["T_in", "T_load", "rho_1", "rho_2",
                                                                             "T_aero"]
    for n, unit in (("rotor.inside", None), ("rotor.J", "kg.m2"), ("lss.k", "N.m/rad"), ("lss.c", "N.m.s/rad"),
                    ("upstream.ratio", "1"), ("upstream.eta", "1")):
        assert v[n].causality == "parameter" and (unit is None or v[n].unit == unit), n
    assert float(v["T_load"].start) == pytest.approx(28647.89 / 4, rel=1e-12)
    assert float(v["n_0"].start) == 500.0 and v["n_0"].unit == "rpm"
    assert float(v["input.J"].start) == 73.0 and "upstream stages" in v["input.J"].description
    assert float(v["load.J"].start) == 30.0 and "generator rotor" in v["load.J"].description
    for gone in ("torque.T_r", "torque.omega", "torque.phi", "n_in"):
        assert gone not in v or v[gone].causality == "output"
    with zipfile.ZipFile(fmu) as z:
        root = etree.fromstring(z.read("modelDescription.xml"))
    ms = root.find("ModelStructure")
    assert all(u.get("dependencies") == "" for u in ms.find("Outputs"))
    init = {int(u.get("index")): u.get("dependencies") for u in ms.find("InitialUnknowns")}
    idx = {sv.get("name"): i + 1 for i, sv in enumerate(root.find("ModelVariables"))}
    assert init[idx["n_in"]] == str(idx["n_0"]) and init[idx["energy.port_work"]] == ""
    # the base FMU keeps its direct feedthrough (T_out = T_in / i): no dependencies attribute
    with zipfile.ZipFile(built / "HelicalGearStage.fmu") as z:
        base = etree.fromstring(z.read("modelDescription.xml")).find("ModelStructure")
    assert all(u.get("dependencies") is None for u in base.find("Outputs"))


# ---- every FMU accepts a step with all its inputs at 0 (fmpy's first step) ----------------------------------
@pytest.mark.parametrize("name", FMUS)
def test_a_step_with_every_input_at_zero_is_accepted(built, name):
    s, md, d, vr = _slave(built / f"{name}.fmu")
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        ins = [x.valueReference for x in md.modelVariables if x.causality == "input"]
        if ins:
            s.setReal(ins, [0.0] * len(ins))
        for k in range(3):
            s.doStep(k * 1e-3, 1e-3)                 # raises on a status worse than warning
        outs = [x.valueReference for x in md.modelVariables if x.causality == "output" and x.type == "Real"]
        assert np.all(np.isfinite(s.getReal(outs)))
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(d, ignore_errors=True)


def test_variant_state_restores_the_frame_and_the_energy_states(built):
    s, md, d, vr = _slave(built / "HelicalGearStageDrivetrain.fmu")
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([vr["T_load"]], [5000.0])          # a surplus: the chain accelerates
        names = ["n_in", "n_out", "mesh.F", "shaft1.T", "energy.port_work", "energy.dissipated"]
        ovr = [vr[n] for n in names]

        def run(k0, n):
            out = []
            for k in range(k0, k0 + n):
                s.doStep(k * 1e-3, 1e-3)
                out.append(s.getReal(ovr))
            return np.array(out)

        run(0, 5)
        st = s.getFMUstate()
        blob = s.serializeFMUstate(st)
        a = run(5, 5)
        s.setFMUstate(st)
        b = run(5, 5)
        s.setFMUstate(s.deSerializeFMUstate(blob))
        c = run(5, 5)
        s.freeFMUstate(st)
        assert np.ptp(a, axis=0).min() > 0 and a[-1, 0] > a[0, 0]       # the state moves, the chain speeds up
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(d, ignore_errors=True)


def test_variant_refuses_a_non_finite_torque_naming_it(built):
    from fmpy import calloc, extract, free, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    fmu = built / "HelicalGearStageDrivetrain.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    msgs = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda c, n, st, cat, m: msgs.append(m.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    d = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    try:
        s.instantiate(callbacks=cb, loggingOn=True)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([vr["T_load"]], [math.nan])
        with pytest.raises(FMICallException):
            s.doStep(0.0, 1e-3)
    finally:
        s.freeInstance()
        shutil.rmtree(d, ignore_errors=True)
    assert any("'T_load' = nan N.m is not finite" in m for m in msgs), msgs


# ---- fmpy's own master on both packages --------------------------------------------------------------------
def _fmpy_parameter_set(ssp: Path, extra: dict | None = None):
    from fmpy.ssp.ssd import Parameter, read_ssv
    ps = read_ssv(str(ssp), resource="system.ssv")
    extra = dict(extra or {})
    if "Generator.T_gen0" in extra:    # the case's start torque is also the first measurement and stage torque
        from hgrbs import Parameters
        T0 = extra["Generator.T_gen0"][0]
        extra.update({"Controller.T_gen": (T0, "N.m", "Real"), "GearStage.T_load": (T0, "N.m", "Real"),
                      "GearStage.T_in": (T0 * Parameters().ratio, "N.m", "Real")})
    for meas, src in (("n_gen", "Generator.n_gen0"), ("n_rotor", "Rotor.n_rotor0"), ("pitch", "Rotor.pitch0"),
                      ("v", "Wind.v_mean")):
        if src in extra:
            extra[f"Controller.{meas}"] = (extra[src][0], extra[src][1], "Real")
    for k, v in extra.items():
        kind = v[2] if len(v) > 2 else "Real"
        ps.parameters.append(Parameter(name=k, type=kind, value=repr(int(v[0]) if kind == "Integer" else float(v[0]))))
    return ps


def test_fmpy_simulate_ssp_runs_the_gear_stage_package_and_lags_the_runner_by_one_step(built):
    from fmpy.ssp.simulation import simulate_ssp
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    ssp = built / "GearStage.ssp"
    res = simulate_ssp(str(ssp), stop_time=0.01, step_size=1e-3, parameter_set=_fmpy_parameter_set(ssp))
    t, r = run_ssp(ssp, 0.01, 1e-3, record=["GearStage.mesh.F", "GearStage.n_out"])
    assert len(res) == 10
    # fmpy records at the start of a step what the step produced: its row k is the runner's k + 1
    for n in ("GearStage.mesh.F", "GearStage.n_out"):
        np.testing.assert_allclose(res[n], r[n][1:], rtol=1e-12, atol=1e-9 * np.abs(r[n]).max(), err_msg=n)
    assert res["GearStage.n_out"][0] == pytest.approx(2000.0, rel=1e-3)     # the bindings applied (n_in 500)


@pytest.fixture(scope="module")
def three_hosts(built, tmp_path_factory):
    """ssp/Drivetrain with a 1 % rotor-speed disturbance, 3 s at 1 ms, in the three hosts."""
    from fmpy.ssp.simulation import simulate_ssp
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    tmp = tmp_path_factory.mktemp("hosts")
    ssv, vals = _disturbed(tmp)
    names = ["Rotor.n_rotor", "GearStage.n_in", "Rotor.T_in", "Generator.T_gen", "GearStage.mesh.F"]
    stop, h = 3.0, 1e-3
    ssp = built / "Drivetrain.ssp"
    with SSPRunner(ssp, [ssv]) as r:
        t, runner = r.run(stop, h, record=names)
    with SSPRunner(ssp, [ssv]) as r:
        _, zero = r.run(stop, h, record=names, zero_first_inputs=True)
    res = simulate_ssp(str(ssp), stop_time=stop, step_size=h, parameter_set=_fmpy_parameter_set(ssp, vals))
    n_steps = len(t) - 1            # fmpy accumulates its time (t += h): it may take one step more
    fm = {n: np.asarray(res[n])[:n_steps] for n in names}
    return t, runner, zero, fm, names, vals


def test_three_hosts_agree_on_the_drivetrain(built, three_hosts, cosim):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    t, runner, zero, fm, names, vals = three_hosts
    log_output_level(CosimLogLevel.ERROR)
    ex = cosim(CosimExecution.from_ssp_file(str(built / "Drivetrain.ssp"), step_size=1_000_000))
    obs = cosim(CosimObserver.create_last_value())
    ex.add_observer(obs)

    def ref(n):
        comp, _, var = n.partition(".")
        i = ex.slave_index_from_instance_name(comp)
        return i, {v.name.decode(): v.reference for v in ex.slave_variables(i)}[var]

    for k, (v, _u, kind) in vals.items():
        i, r = ref(k)
        assert (ex.integer_initial_value(i, r, int(v)) if kind == "Integer" else ex.real_initial_value(i, r, v)), k
    idx = [ref(n) for n in names]
    lc = np.empty((len(t) - 1, len(names)))
    for k in range(len(t) - 1):
        assert ex.step(1)
        lc[k] = [obs.last_real_values(i, [r])[0] for i, r in idx]
    for j, n in enumerate(names):
        s = np.ptp(runner[n])
        # libcosim: the same Jacobi algorithm, observed after each step (the runner's samples 1..N)
        np.testing.assert_allclose(lc[:, j], runner[n][1:], rtol=0, atol=1e-9 * s, err_msg=n)
        # fmpy: its row k is the runner's k + 1 (one step late in the time stamps), its first step takes
        # every input at 0 (the runner can do the same), and it propagates no initial value: the stage starts
        # preloaded by its T_in start value, not the rotor's shaft torque, and ROSCO's first call (at
        # exitInitializationMode) measures the controller's start values, not the turbine's, which the runner
        # does not mimic (system.ssv gives ROSCO and the stage the turbine's start for it).  Within 10 % of the
        # zero-start run's ptp (its kick) over the run, and within 5 % of the ordinary run's ptp once the kick
        # has rung down (1 s; measured 4.5 %: the kick through the stiff WindPACT shaft differs in the two
        # starts and ROSCO's torque loop takes seconds to forget it)
        np.testing.assert_allclose(fm[n], zero[n][1:], rtol=0, atol=0.1 * np.ptp(zero[n]), err_msg=n)
        late = t[1:] > 1.0
        a, b = fm[n][late], zero[n][1:][late]
        if n == "GearStage.mesh.F":    # its mesh-frequency vibration differs in phase: 0.1 s means
            a, b = a[:a.size // 100 * 100].reshape(-1, 100).mean(1), b[:b.size // 100 * 100].reshape(-1, 100).mean(1)
        np.testing.assert_allclose(a, b, rtol=0, atol=5e-2 * s, err_msg=n)
        print(n, "fmpy vs runner (zero first inputs), of ptp:", np.abs(fm[n] - zero[n][1:]).max() / s,
              "libcosim vs runner:", np.abs(lc[:, j] - runner[n][1:]).max() / s)
    # the zero first step is a kick (the rotor sees the stage at rest for 1 ms, the stage no torque) that the
    # loop damps out: fmpy's shaft torque approaches the runner's; its rotor speed keeps a small offset, which
    # the slow speed loop (k omega^2 law) removes over tens of seconds
    e = np.abs(fm["Rotor.T_in"] - runner["Rotor.T_in"][1:])
    assert e[t[1:] > 2.5].max() < 0.05 * e.max()
    assert np.abs(fm["Rotor.n_rotor"] - runner["Rotor.n_rotor"][1:]).max() < 1.5e-3 * runner["Rotor.n_rotor"][0]


def test_a_one_percent_rotor_speed_disturbance_decays_at_1_ms(three_hosts):
    t, runner, zero, fm, names, vals = three_hosts
    for r in (runner, zero, fm):
        tt = t if len(r["Rotor.n_rotor"]) == len(t) else t[1:]
        d = r["Rotor.n_rotor"] * _ratio_up() - r["GearStage.n_in"]     # twist rate of the low-speed shaft
        first, last = np.ptp(d[(tt > 0) & (tt <= 0.5)]), np.ptp(d[tt > 2.5])
        assert last < 0.3 * first, (first, last)
        assert np.all(np.isfinite(r["GearStage.mesh.F"]))


# ---- hgrbs_fmi loaded once per process, from a folder fmpy deleted ------------------------------------------
def test_drivetrain_fmus_load_after_the_gear_stage_in_one_process(built, tmp_path, fresh_fmu_cache):
    """fmpy.simulate_fmu extracts HelicalGearStage, runs it and deletes the folder its hgrbs_fmi was imported
    from; each drivetrain FMU then loads in the same process (its own resources attached), and the variant
    after a drivetrain component (whose process has not imported hgrbs_fmi.gear_stage yet) too."""
    env = dict(os.environ, HGRBS_FMU_CACHE=str(fresh_fmu_cache), PYTHONNOUSERSITE="1")
    script = textwrap.dedent(f"""
        import sys
        sys.path[:] = [p for p in sys.path if not p.rstrip("/").endswith("fmu_src")]
        from fmpy import simulate_fmu
        for order in (("HelicalGearStage", "DrivetrainWind", "DrivetrainRotor", "DrivetrainGenerator",
                       "HelicalGearStageDrivetrain"),):
            for name in order:
                r = simulate_fmu({str(built)!r} + "/" + name + ".fmu", stop_time=0.003, step_size=1e-3)
                print(name, len(r), flush=True)
        print("ALL", flush=True)
    """)
    for first in ("HelicalGearStage", "DrivetrainRotor"):
        code = script if first == "HelicalGearStage" else script.replace(
            '("HelicalGearStage", "DrivetrainWind"', '("DrivetrainRotor", "HelicalGearStageDrivetrain", "DrivetrainWind"')
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900,
                           cwd=str(tmp_path))
        assert r.returncode == 0 and "ALL" in r.stdout, (first, r.stdout[-2000:], r.stderr[-3000:])
