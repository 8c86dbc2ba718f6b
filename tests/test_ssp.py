"""SSP systems: schema validity and freshness of ssp/, the runner against the FMU run directly and
against libcosim, the drivetrain's physics in co-simulation, and bad packages."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np
from scipy.integrate import trapezoid
import pytest

from _compare import assert_ulps  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SSP = ROOT / "ssp"


def _turbine_ratio_up() -> float:
    import yaml
    return float(yaml.safe_load((SSP / "Drivetrain" / "turbine.yaml").read_text())["ratio_up"]["value"])


RATIO_UP = _turbine_ratio_up()          # the upstream stages of the reference turbine (turbine.yaml)
SSP_FILES = sorted(p for p in SSP.rglob("*") if p.suffix in (".ssd", ".ssv"))


def _schema(xsd):
    import fmpy
    from lxml import etree
    return etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema", xsd))


# ---- tier 1: the committed sources ----------------------------------------------------------------------
def test_sources_exist():
    names = {p.relative_to(SSP).as_posix() for p in SSP_FILES}
    for need in ("GearStage/SystemStructure.ssd", "GearStage/reference.ssv", "Drivetrain/SystemStructure.ssd",
                 "Drivetrain/rotor.ssv", "Drivetrain/wind.ssv", "Drivetrain/generator.ssv",
                 "cases/n500_e50_c60_m0.ssv", "cases/n700_e100_c0_m1.ssv"):
        assert need in names
    assert len([n for n in names if n.startswith("cases/")]) == 2 * 2 * 4 * 2


@pytest.mark.parametrize("path", SSP_FILES, ids=lambda p: p.relative_to(SSP).as_posix())
def test_schema_valid(path):
    from lxml import etree
    schema = _schema("SystemStructureDescription.xsd" if path.suffix == ".ssd"
                     else "SystemStructureParameterValues.xsd")
    assert schema.validate(etree.parse(str(path))), schema.error_log


def test_sources_equal_what_the_parameters_produce():
    from hgrbs_tools.systems.ssp import check_sources
    stale = check_sources(SSP)
    assert stale == [], f"ssp/ is out of date ({stale}): run python -m hgrbs_tools.systems.ssp --write-sources ssp"


def test_reference_ssv_is_all_of_parameters_csv():
    from hgrbs.params import NAMES, Parameters
    from hgrbs.ssv import read_ssv
    vals = read_ssv(SSP / "GearStage" / "reference.ssv")
    assert set(vals) == set(NAMES)
    assert Parameters.from_ssv(SSP / "GearStage" / "reference.ssv") == Parameters()


def test_cases_cover_the_paper_grid():
    from hgrbs.params import Parameters
    seen = set()
    for p in (SSP / "cases").glob("*.ssv"):
        q = Parameters.from_ssv(p)
        assert q["rho_1"] == q["rho_2"]
        assert len({q[f"bearing{j}.gamma_0"] for j in range(1, 5)}) == 1
        seen.add((q["n_in"], round(q["rho_1"] * 1e6), round(q["bearing1.gamma_0"] * 1e6), q["clearance_model"]))
    assert seen == {(n, e, c, m) for n in (500.0, 700.0) for e in (50, 100) for c in (0, 30, 60, 100)
                    for m in (0, 1)}


def test_drivetrain_is_the_reference_turbine_of_turbine_yaml():
    """ssp/Drivetrain's bindings are turbine.yaml's values (read independently here), the start is matched
    across the parts (the stage's n_0 and the generator's filter at the rotor's start speed), and rated rotor
    speed through the upstream stages is the paper's 500 r/min at the stage."""
    import yaml
    from hgrbs import turbine as tb
    from hgrbs.params import Parameters
    from hgrbs.ssv import read_ssv
    raw = yaml.safe_load((SSP / "Drivetrain" / "turbine.yaml").read_text())
    y = {k: float(v["value"]) for k, v in raw.items() if isinstance(v, dict) and "value" in v
         and not isinstance(v["value"], str)}
    rotor = {k: v for k, (v, u) in read_ssv(SSP / "Drivetrain" / "rotor.ssv",
                                             {p.name: p.unit for p in tb.ROTOR_PARAMS}).items()}
    gen = {k: v for k, (v, u) in read_ssv(SSP / "Drivetrain" / "generator.ssv",
                                           {p.name: p.unit for p in tb.GENERATOR_PARAMS}).items()}
    stage = {k: v for k, (v, u) in read_ssv(SSP / "Drivetrain" / "gearstage.ssv",
                                             {"solver.h": "s", "n_0": "rpm", "load.J": "kg.m2"}).items()}
    ctl = {k: v for k, (v, u) in read_ssv(SSP / "Drivetrain" / "controller.ssv",
                                           {"DT": "s", "gen_eff": "1"}).items()}
    for name, key in (("R", "rotor_radius"), ("J_rotor", "rotor_inertia"), ("k_shaft", "lss_stiffness"),
                      ("c_shaft", "lss_damping"), ("ratio_up", "ratio_up"), ("eta_up", "eta_up"),
                      ("rho_air", "rho_air"), ("pitch_rate", "max_pitch_rate")):
        assert rotor[name] == y[key], name
    assert (rotor["cp_model"], rotor["pitch_source"], rotor["shaft_coupling"]) == (1, 1, 1)
    assert (gen["torque_source"], gen["tau_T"], gen["eta_gen"], gen["P_rated"]) == \
        (1, y["generator_torque_lag"], y["generator_efficiency"], y["rated_power"])
    assert stage["load.J"] == y["generator_inertia"]
    assert ctl["gen_eff"] == y["generator_efficiency"] and ctl["DT"] == float(raw["controller"]["DT"])
    assert "ratio_gs" not in rotor                  # the gear stage's parameters own z1/z2 (one place)
    i_gs = Parameters().ratio
    assert stage["n_0"] == pytest.approx(rotor["n_rotor0"] * rotor["ratio_up"], rel=1e-12)
    assert gen["n_gen0"] == pytest.approx(rotor["n_rotor0"] * rotor["ratio_up"] * i_gs, rel=1e-9)
    assert y["rated_rotor_speed"] * rotor["ratio_up"] == pytest.approx(500.0, rel=1e-5)   # the paper's speed
    assert rotor["n_rotor0"] <= y["rated_rotor_speed"] + 1e-9


# ---- building the packages ------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def built(request):
    script = ROOT / "build_fmu.py"
    if not script.exists() or not (ROOT / "fmu_src" / "models" / "HelicalGearStage" / "HelicalGearStage.py").exists():
        pytest.skip("build_fmu.py / the gear stage slave is not in this tree (FMU work not landed)")
    d = request.getfixturevalue("built_packages")
    for f in ("HelicalGearStage.fmu", "GearStage.ssp", "Drivetrain.ssp"):
        assert (d / f).exists()
    return d


def test_fmu_units_match_every_ssv(built):
    from fmpy import read_model_description
    md = {f: {v.name: v for v in read_model_description(str(built / f)).modelVariables}
          for f in ("HelicalGearStage.fmu", "DrivetrainWind.fmu", "DrivetrainRotor.fmu", "DrivetrainGenerator.fmu",
                    "DrivetrainController.fmu")}
    which = {"GearStage": "HelicalGearStage.fmu", "cases": "HelicalGearStage.fmu"}
    md["HelicalGearStageDrivetrain.fmu"] = {v.name: v for v in read_model_description(
        str(built / "HelicalGearStageDrivetrain.fmu")).modelVariables}
    dtmap = {"wind.ssv": "DrivetrainWind.fmu", "rotor.ssv": "DrivetrainRotor.fmu",
             "generator.ssv": "DrivetrainGenerator.fmu", "gearstage.ssv": "HelicalGearStageDrivetrain.fmu",
             "controller.ssv": "DrivetrainController.fmu"}
    # system.ssv (fmpy's parameter_set): Component.variable, the same values as the component bindings
    comps = {"Drivetrain": {"Wind": "DrivetrainWind.fmu", "Rotor": "DrivetrainRotor.fmu",
                            "Generator": "DrivetrainGenerator.fmu", "GearStage": "HelicalGearStageDrivetrain.fmu",
                            "Controller": "DrivetrainController.fmu"},
             "GearStage": {"GearStage": "HelicalGearStage.fmu"}}
    comps["DrivetrainRotorCut"] = comps["Drivetrain"]
    from lxml import etree
    for p in SSP_FILES:
        if p.suffix != ".ssv":
            continue
        for par in etree.parse(str(p)).getroot().iter("{*}Parameter"):
            name = par.get("name")
            if p.name == "system.ssv":
                comp, _, name = name.partition(".")
                fmu = comps[p.parent.name][comp]
            else:
                fmu = dtmap[p.name] if p.parent.name.startswith("Drivetrain") else which[p.parent.name]
            v = md[fmu][name]
            el = par[0]
            assert etree.QName(el).localname == v.type, (p.name, par.get("name"))
            if v.type == "Real" and el.get("unit") is not None:
                assert el.get("unit") == v.unit, (p.name, par.get("name"))
            assert v.causality in ("parameter", "input"), (p.name, par.get("name"))


def _ssv(path, values):
    from hgrbs.ssv import write_ssv
    return write_ssv(path, values, name="override")


# ---- GearStage.ssp: runner == the FMU run directly --------------------------------------------------------
def test_gear_stage_ssp_equals_fmu_run_directly(built):
    from fmpy import simulate_fmu

    from hgrbs.params import Parameters, SPEC
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    case = SSP / "cases" / "n700_e100_c30_m1.ssv"
    names = ["GearStage.mesh.F", "GearStage.gear1.y", "GearStage.bearing3.F_x", "GearStage.n_out"]
    t, res = run_ssp(built / "GearStage.ssp", 0.04, 1e-3, ssv=[case], record=names)
    p = Parameters.from_ssv(case)
    start = {n: p[n] for n in p if SPEC[n].causality == "parameter" or n in ("T_in", "n_in", "rho_1", "rho_2")}
    direct = simulate_fmu(str(built / "HelicalGearStage.fmu"), stop_time=0.04, step_size=1e-3,
                          output_interval=1e-3, start_values=start, output=[n.split(".", 1)[1] for n in names])
    np.testing.assert_allclose(t, direct["time"], atol=1e-12)
    for n in names:
        # equal to round-off: fmpy accumulates its time (t += h), the runner computes t = k h
        d = direct[n.split(".", 1)[1]]
        np.testing.assert_allclose(res[n], d, rtol=1e-10, atol=1e-10 * np.abs(d).max(), err_msg=n)
    # and the case did apply: 700 r/min, and the clearance model / eccentricity changed the response
    assert res["GearStage.n_out"][0] == pytest.approx(700 * 4)
    t0, ref = run_ssp(built / "GearStage.ssp", 0.04, 1e-3, record=names)
    assert ref["GearStage.n_out"][0] == pytest.approx(500 * 4)


def test_packing_the_systems_needs_no_rosco_tooling(built, tmp_path):
    """The SSP build packs the committed sources: in a fresh process it loads neither rosco nor its toolbox
    (the turbine's tuning and steady start are tooling of their own, hgrbs_tools.turbine.definition)."""
    import subprocess
    import sys
    from hgrbs_tools.build.fmus import MODELS
    fmus = {m: str(built / f"{m}.fmu") for m in MODELS}
    code = (f"from hgrbs_tools.systems.ssp import build_systems\n"
            f"import sys\n"
            f"out = build_systems({str(tmp_path)!r}, {fmus!r})\n"
            f"print(len(out), sorted(m for m in sys.modules if m.split('.')[0] == 'rosco'))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split()[0] == "3" and r.stdout.strip().endswith("[]"), r.stdout


# ---- values in memory: the same rules as a parameter set, no file between -------------------------------------
def test_values_in_memory_equal_the_same_values_in_an_ssv(built, tmp_path):
    """SSPRunner(values=...) runs what the same values written to an .ssv run, bit for bit; a unit is converted
    as a parameter set's is (rpm given in rad/s), a bare number is in the FMU variable's unit."""
    import math
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    names = ["GearStage.mesh.F", "GearStage.n_out"]
    vals = {"GearStage.n_in": (2 * math.pi * 650 / 60, "rad/s", "Real"), "GearStage.rho_1": (7e-5, "m", "Real")}
    t1, by_file = run_ssp(built / "GearStage.ssp", 0.01, 1e-3, ssv=[_ssv(tmp_path / "v.ssv", vals)], record=names)
    t2, in_memory = run_ssp(built / "GearStage.ssp", 0.01, 1e-3, values=vals, record=names)
    t3, bare = run_ssp(built / "GearStage.ssp", 0.01, 1e-3, values={"GearStage.n_in": 650.0, "rho_1": 7e-5},
                       record=names)
    for n in names:
        assert np.array_equal(by_file[n], in_memory[n]) and np.array_equal(by_file[n], bare[n]), n
    assert in_memory["GearStage.n_out"][0] == pytest.approx(650 * 4, rel=1e-12)


@pytest.mark.parametrize("values, says", [
    ({"GearStage.no_such": 1.0}, "not a variable of"),
    ({"no_such": 1.0}, "not a variable of any component"),
    ({"GearStage.n_in": (650.0, "N.m", "Real")}, "unit mismatch"),
    ({"GearStage.n_in": "fast"}, "gives the string .fast."),
    ({"GearStage.gear1.teeth": 20.5}, "must be an integer"),
])
def test_bad_values_in_memory_are_refused_naming_them(built, values, says):
    from hgrbs_tools.hosts.ssp_runner import SSPError, SSPRunner
    with pytest.raises(SSPError, match=says):
        SSPRunner(built / "GearStage.ssp", values=values)


def test_a_connected_input_refuses_a_value_in_memory(built):
    from hgrbs_tools.hosts.ssp_runner import SSPError, SSPRunner
    with pytest.raises(SSPError, match="driven by a connection"):
        SSPRunner(built / "Drivetrain.ssp", values={"GearStage.T_in": 1.0})


def test_the_runner_says_its_channels_without_unpacking_an_fmu(built):
    """Loading a system (its structure, units, bindings and every FMU's variables) writes no FMU to disk; a
    run writes them."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    with SSPRunner(built / "Drivetrain.ssp", keep_dir=True) as r:
        outputs = [f"{c.name}.{n}" for c in r.components for n, (k, _) in c.connectors.items() if k == "output"]
        assert "Rotor.T_in" in outputs and "GearStage.n_in" in outputs
        assert "mesh.F" in r.by_name["GearStage"].variables
        assert not list(r._tmp.rglob("*.fmu")), sorted(r._tmp.rglob("*.fmu"))
        r.run(0.002, 1e-3, record=["GearStage.n_in"])
        assert len(list(r._tmp.rglob("*.fmu"))) == len(r.components)


# ---- libcosim: same packages, same Jacobi fixed-step algorithm ---------------------------------------------

def _libcosim_run(cosim, ssp: Path, steps: int, step: float, names):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = cosim(CosimExecution.from_ssp_file(str(ssp), step_size=int(round(step * 1e9))))
    obs = cosim(CosimObserver.create_last_value())
    ex.add_observer(obs)
    idx = {}
    for n in names:
        comp, _, var = n.partition(".")
        i = ex.slave_index_from_instance_name(comp)
        refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
        idx[n] = (i, refs[var])
    out = np.empty((steps, len(names)))
    for k in range(steps):
        assert ex.step(1)
        out[k] = [obs.last_real_values(i, [r])[0] for i, r in idx.values()]
    return out


@pytest.mark.parametrize("system,names,stop", [
    ("GearStage", ["GearStage.mesh.F", "GearStage.bearing1.F_y", "GearStage.T_out"], 0.03),
    ("Drivetrain", ["GearStage.n_in", "Rotor.T_in", "GearStage.mesh.F", "GearStage.n_out", "Generator.T_gen",
                    "Wind.v", "GearStage.energy.port_work"], 0.05),
])
def test_libcosim_agrees_with_runner(built, cosim, system, names, stop):
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    step = 1e-3
    t, res = run_ssp(built / f"{system}.ssp", stop, step, record=names)
    lc = _libcosim_run(cosim, built / f"{system}.ssp", len(t) - 1, step, names)
    for j, n in enumerate(names):
        # libcosim observes after each step: samples 1..N of the runner
        np.testing.assert_allclose(lc[:, j], res[n][1:], rtol=1e-10, atol=1e-9 * np.abs(res[n]).max(), err_msg=n)
    # the run is not trivial: the signals move
    assert np.ptp(res[names[0]]) > 0


# ---- initialisation: every FMU reports its outputs in initialization mode -----------------------------------
def test_initial_values_are_settled_before_exit_and_the_extra_pass_changes_nothing(built):
    """The gear stage (static equilibrium of what is set) and the drivetrain slaves report their outputs in
    initialization mode, so libcosim's N passes settle the drivetrain's initial values before
    exitInitializationMode: the outputs after exit equal those read in initialization mode, and the
    runner's extra set/get pass after exit (kept for FMUs that only compute outputs at exit) changes
    nothing.  The generator filter's n_gen0 agrees with the speed the gear stage reports."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    with SSPRunner(built / "Drivetrain.ssp") as r:
        t, res = r.run(0.002, 1e-3, record=["GearStage.n_out", "GearStage.mesh.F", "Generator.n_filt",
                                            "Generator.P_gen", "Generator.T_gen", "GearStage.n_in", "Rotor.n_rotor",
                                            "Controller.T_gen_demand", "Controller.pitch_demand", "Rotor.pitch"])
        snap = r.initial_outputs
    assert snap["initialization_mode"] == snap["after_exit"] == snap["after_extra_pass"]
    init = snap["initialization_mode"]
    assert init["GearStage.n_out"] == pytest.approx(4 * init["GearStage.n_in"], rel=1e-12) and init["GearStage.n_in"] > 0
    assert init["GearStage.n_in"] == pytest.approx(RATIO_UP * init["Rotor.n_rotor"], rel=1e-12)   # n_0 = n_rotor0 ratio_up
    assert init["GearStage.mesh.F"] > 0
    assert res["Generator.n_filt"][0] == pytest.approx(res["GearStage.n_out"][0], rel=1e-6)
    # the generator starts at T_gen0 and ROSCO's demand is bumpless until its first sample reaches the outputs
    # (at the end of the first step): the controller's exit changes nothing a host reads
    T0 = _binding("generator.ssv", "T_gen0", "N.m")
    assert init["Generator.T_gen"] == T0 == init["Controller.T_gen_demand"] and T0 > 1000.0
    assert init["Controller.pitch_demand"] == init["Rotor.pitch"]


def test_gear_stage_loads_its_physics_from_the_stable_cache_after_the_drivetrain_fmus(built, tmp_path, fresh_fmu_cache):
    """A process that loads the drivetrain FMUs first (their scripts import hgrbs.turbine at module
    import) and then the gear stage: every FMU uses the stable per-user copy of hgrbs (never an extraction
    folder), so with a warm cache the gear stage's kernel is not compiled again: the second process writes
    no numba cache file (the time to the first step is measured in benchmarks/bench_fmu.py, not here)."""
    env = dict(os.environ, HGRBS_FMU_CACHE=str(fresh_fmu_cache), PYTHONNOUSERSITE="1")
    script = textwrap.dedent(f"""
        import json, shutil, sys, time
        # hide the editable install: hgrbs must come from the FMUs' resources (via the cache copy)
        sys.path[:] = [p for p in sys.path if not p.rstrip("/").endswith("fmu_src")]
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        out, live = {{}}, []
        for name in ("DrivetrainWind", "DrivetrainRotor", "DrivetrainGenerator", "HelicalGearStage"):
            fmu = {str(built)!r} + "/" + name + ".fmu"
            t0 = time.perf_counter()
            d = extract(fmu)
            md = read_model_description(fmu)
            s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            s.doStep(0.0, 1e-3)
            out[name] = {{"first_step_s": time.perf_counter() - t0, "hgrbs": sys.modules["hgrbs"].__file__,
                         "unzip": str(d)}}
            live.append((s, d))
        for s, d in live:
            s.terminate()
            s.freeInstance()
            shutil.rmtree(d, ignore_errors=True)
        print(json.dumps(out))
    """)
    runs, jit_files = [], []
    for _ in range(2):              # the first run fills the (empty) cache and compiles; the second is warm
        r = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600,
                           cwd=str(tmp_path))
        assert r.returncode == 0, r.stderr[-3000:]
        runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
        jit_files.append({str(f): f.stat().st_mtime_ns for f in fresh_fmu_cache.rglob("*.nb[ic]")})
    cache = str(fresh_fmu_cache)
    for run in runs:
        files = {v["hgrbs"] for v in run.values()}
        assert len(files) == 1 and files.pop().startswith(cache), run
        assert not any(v["hgrbs"].startswith(v["unzip"]) for v in run.values())
    assert runs[0]["HelicalGearStage"]["hgrbs"] == runs[1]["HelicalGearStage"]["hgrbs"]
    assert jit_files[0] and jit_files[1] == jit_files[0], "the warm process compiled (wrote cache files) again"


# ---- the drivetrain in co-simulation: the reference turbine with ROSCO ---------------------------------------
def _binding(ssv, name, unit):
    from hgrbs.ssv import read_ssv
    return read_ssv(SSP / "Drivetrain" / ssv, {name: unit})[name][0]


def _steady(tmp_path, v, n_rotor0=None, TI=0.0, gust=0.0, name="steady.ssv"):
    """A case of the turbine at mean wind v (systems.turbine_case_values: the start matched across the parts),
    without turbulence unless TI; optionally another rotor start speed (the stage and generator follow it)."""
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(v, i_ref=TI, gust_V=gust, gust_t0=0.5)
    vals["Wind.gust_T"] = (1.5, "s", "Real")
    if n_rotor0 is not None:
        for k, f in (("Rotor.n_rotor0", 1.0), ("GearStage.n_0", RATIO_UP), ("Generator.n_gen0", RATIO_UP * 4.0)):
            vals[k] = (n_rotor0 * f, vals[k][1], "Real")
    return _ssv(tmp_path / name, vals)


DT_REC = ["Wind.v", "Rotor.n_rotor", "Rotor.T_in", "Rotor.T_shaft", "Rotor.tsr", "Rotor.pitch",
          "Rotor.P_aero", "Rotor.P_loss", "Rotor.P_damp", "Rotor.E_shaft", "GearStage.T_in", "GearStage.T_load",
          "GearStage.n_in", "GearStage.n_out", "GearStage.shaft1.T", "GearStage.shaft2.T", "GearStage.mesh.F",
          "GearStage.bearing1.F_x", "GearStage.bearing1.F_y", "GearStage.bearing3.F_x", "GearStage.bearing3.F_y",
          "GearStage.energy.port_work", "GearStage.energy.dissipated", "GearStage.energy.ball_pass_work",
          "Generator.T_gen", "Generator.P_gen", "Generator.P_el", "Controller.T_gen_demand",
          "Controller.pitch_demand"]


@pytest.fixture(scope="module")
def below_rated(built, tmp_path_factory):
    from hgrbs.units import RPM
    from hgrbs_tools.turbine import definition as tu
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    tb = tu.rosco_turbine()
    n0 = 0.9 * tb.TSR_operational * 8.0 / 35.0 / RPM              # 10 % below the optimal speed
    ssv = _steady(tmp_path_factory.mktemp("below"), 8.0, n0)
    return run_ssp(built / "Drivetrain.ssp", 25.0, 1e-3, ssv=[ssv], record=DT_REC, record_every=10), n0


def test_drivetrain_below_rated_follows_the_turbine_without_fmi(below_rated):
    """From 10 % below the optimal speed at 8 m/s, ROSCO brings the rotor up; the co-simulated turbine (the
    22-DOF stage, five FMUs, the runner) follows hgrbs_tools.studies.turbine_sim (the same rotor, generator and DISCON
    wrapper without FMI, the stage one rigid body) and settles at ROSCO's tip-speed ratio."""
    from hgrbs import turbine as tb
    from hgrbs_tools.turbine import definition as tu
    from hgrbs_tools.studies.turbine_sim import simulate_turbine
    (t, r), n0 = below_rated
    plain = simulate_turbine(lambda _t: 8.0, 25.0, n0, 0.0, h=1e-3)
    assert r["Rotor.tsr"][0] == pytest.approx(0.9 * tu.rosco_turbine().TSR_operational, rel=1e-6)
    np.testing.assert_allclose(r["Rotor.n_rotor"], plain["n_rotor"], rtol=2e-3)
    np.testing.assert_allclose(r["Generator.T_gen"][100:], plain["T_gen"][100:], rtol=0, atol=2e-2 * plain["T_gen"].max())
    assert r["Rotor.n_rotor"][-1] > 1.08 * n0 and r["Rotor.pitch"].max() < 1e-3
    # connectors start from the FMUs' initial outputs: the start-time record is consistent, to rounding (the
    # initialization passes iterate the rotor's shaft torque against the stage's terminal outputs to a fixed
    # point; since the ramp's samples take their own instant's factor the last pass moves it by 1 ulp)
    assert_ulps(r["GearStage.T_in"][0], r["Rotor.T_in"][0], 4)
    assert r["GearStage.n_out"][0] == pytest.approx(4 * r["GearStage.n_in"][0], rel=1e-12)
    assert r["GearStage.T_load"][0] == r["Generator.T_gen"][0]
    assert r["Generator.P_gen"][0] == pytest.approx(r["Generator.T_gen"][0] * r["GearStage.n_out"][0] * tb.RPM,
                                                    rel=1e-12)
    # the generator runs at the gear stage's output speed: ratio z1/z2 = 4 on the rotor's n_in
    np.testing.assert_allclose(r["GearStage.n_out"][100:].mean(), 4 * r["GearStage.n_in"][100:].mean(), rtol=1e-4)


def test_drivetrain_gear_stage_torque_and_bearing_loads_follow_the_shaft(below_rated, built, tmp_path):
    from hgrbs import GearStage
    from hgrbs.dofs import OUTPUT
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    (t, r), _ = below_rated
    eta = _binding("rotor.ssv", "eta_up", "1")
    # T_in is the shaft torque through the upstream stages (one communication step later: Jacobi)
    (t1, r1) = run_ssp(built / "Drivetrain.ssp", 0.05, 1e-3, record=DT_REC)
    np.testing.assert_array_equal(r1["GearStage.T_in"][1:], r1["Rotor.T_in"][:-1])
    np.testing.assert_allclose(r["Rotor.T_in"], eta * r["Rotor.T_shaft"] / RATIO_UP, rtol=1e-12)
    # the gear stage passes it on: its shaft torques follow the port torques (the chain nearly steady)
    last = t > t[-1] - 1.0
    assert r["GearStage.shaft1.T"][last].mean() == pytest.approx(r["GearStage.T_in"][last].mean(), rel=5e-3)
    assert r["GearStage.shaft2.T"][last].mean() == pytest.approx(r["GearStage.T_load"][last].mean(), rel=5e-3)
    assert r["GearStage.T_load"][last].mean() == pytest.approx(r["GearStage.T_in"][last].mean() / 4, rel=5e-3)
    # bearing loads follow the torque: the mean load equals the static load at the mean torque,
    # at 8 m/s and at 11 m/s (about twice the torque)
    (t2, r2) = run_ssp(built / "Drivetrain.ssp", 0.6, 1e-3, ssv=[_steady(tmp_path, 11.0)], record=DT_REC)
    m = GearStage()
    for tt, rr in ((t, r), (t2, r2)):
        w = tt > tt[-1] - 0.2
        T = rr["GearStage.T_in"][w].mean()
        st = m.static_equilibrium(m.inputs(T_in=T, n_in=rr["GearStage.n_in"][w].mean()))
        so = m.static_outputs(st)
        for b in ("bearing1", "bearing3"):
            F = math.hypot(rr[f"GearStage.{b}.F_x"][w].mean(), rr[f"GearStage.{b}.F_y"][w].mean())
            Fs = math.hypot(so[OUTPUT[f"{b}.F_x"]], so[OUTPUT[f"{b}.F_y"]])
            assert F == pytest.approx(Fs, rel=0.015), (b, T)    # measured < 0.5 %
    T8, T11 = r["GearStage.T_in"][t > t[-1] - 0.2].mean(), r2["GearStage.T_in"][t2 > 0.4].mean()
    assert T11 > 1.6 * T8


def test_drivetrain_above_rated_holds_rated_power(built, tmp_path):
    """At 16 m/s from the table's steady state (rated speed, the pitch for rated power), ROSCO holds the
    electrical power at rated (1 %) and the rotor at rated speed."""
    from hgrbs_tools.turbine import definition as tu
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    y = tu.read_turbine()
    t, r = run_ssp(built / "Drivetrain.ssp", 3.0, 1e-3, ssv=[_steady(tmp_path, 16.0)], record=DT_REC)
    w = t > 0.2
    assert r["Generator.P_el"][w].mean() == pytest.approx(y["rated_power"], rel=1e-2)
    assert np.abs(r["Rotor.n_rotor"][w] / y["rated_rotor_speed"] - 1).max() < 5e-3
    assert r["Rotor.pitch"][w].min() > math.radians(8)
    # the aerodynamic power is rated plus the upstream and generator losses
    assert r["Rotor.P_aero"][w].mean() == pytest.approx(y["rated_power"] / (y["eta_up"] * y["generator_efficiency"]),
                                                        rel=1e-2)


def test_drivetrain_energy_balance_with_turbulence_and_gust(built, tmp_path):
    """The aerodynamic work = the generator's + the upstream loss + the shaft's damping and strain energy +
    the rotor's kinetic energy + the stage's intake (its port work: kinetic and elastic energy, its dampers,
    less ball-pass work, from the variant's energy outputs)."""
    from hgrbs import turbine as tb
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    ssv = _steady(tmp_path, 10.0, TI=0.15, gust=4.0)
    t, r = run_ssp(built / "Drivetrain.ssp", 2.0, 1e-3, ssv=[ssv], record=DT_REC)
    assert np.ptp(r["Wind.v"]) > 3.0
    wr = r["Rotor.n_rotor"] * tb.RPM
    ke = 0.5 * _binding("rotor.ssv", "J_rotor", "kg.m2") * wr ** 2
    e_in = trapezoid(r["Rotor.P_aero"], t)
    stage = r["GearStage.energy.port_work"][-1] - r["GearStage.energy.port_work"][0]
    e_out = (trapezoid(r["Generator.P_gen"][1:], t[1:]) + trapezoid(r["Rotor.P_loss"], t)
             + trapezoid(r["Rotor.P_damp"], t) + (ke[-1] - ke[0])
             + (r["Rotor.E_shaft"][-1] - r["Rotor.E_shaft"][0]) + stage)
    assert e_out == pytest.approx(e_in, rel=2e-3)
    # the stage's share: its rigid-body kinetic energy moves with the speed, its dampers take a little
    assert abs(stage) > 0 and r["GearStage.energy.dissipated"][-1] > 0
    # the generator torque follows ROSCO's demand through its first-order lag (tau_T): each step closes the
    # fraction 1 - exp(-h / tau_T) of the gap to the demand it was given, and never jumps
    tau = _binding("generator.ssv", "tau_T", "s")
    T, Td = r["Generator.T_gen"], r["Controller.T_gen_demand"]
    np.testing.assert_allclose(np.diff(T)[1:], (1 - math.exp(-1e-3 / tau)) * (Td[1:-1] - T[1:-1]), rtol=0,
                               atol=1e-9 * T.max())


# ---- bad packages ---------------------------------------------------------------------------------------
def _rewrite(src: Path, dst: Path, drop=(), replace=None, add=()):
    replace = replace or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for it in zin.infolist():
            if it.filename in drop:
                continue
            data = zin.read(it.filename)
            if it.filename in replace:
                data = replace[it.filename](data)
            zout.writestr(it.filename, data)
        for name, data in add:
            zout.writestr(name, data)
    return dst


BAD = {
    "missing_fmu": (dict(drop=("resources/HelicalGearStage.fmu",)), r"missing resource 'resources/HelicalGearStage.fmu'"),
    "missing_ssv": (dict(drop=("reference.ssv",)), r"missing resource 'reference.ssv'"),
    "dotdot_member": (dict(add=(("../evil.txt", b"x"),)), r"'\.\./evil\.txt' has an absolute path or '\.\.'"),
    "absolute_member": (dict(add=(("/tmp/evil.txt", b"x"),)), r"'/tmp/evil\.txt' has an absolute path"),
    "unknown_parameter": (dict(replace={"reference.ssv": lambda d: d.replace(b'name="gear1.m"', b'name="gear1.mass"')}),
                          r"parameter 'gear1.mass' is not a variable of component 'GearStage'"),
    "unit_mismatch": (dict(replace={"reference.ssv": lambda d: d.replace(
        b'<ssv:Real value="450.0" unit="kg"/>', b'<ssv:Real value="450.0" unit="s"/>')}),
        r"unit mismatch.*gear1\.m.*'s' of another dimension"),
    "malformed_ssd": (dict(replace={"SystemStructure.ssd": lambda d: d[: len(d) // 2]}),
                      r"SystemStructure.ssd: malformed XML"),
    "malformed_ssv": (dict(replace={"reference.ssv": lambda d: d.replace(b"</ssv:Parameters>", b"")}),
                      r"reference.ssv: malformed XML"),
    "invalid_ssd": (dict(replace={"SystemStructure.ssd": lambda d: d.replace(b'kind="output"', b'kind="sideways"', 1)}),
                    r"not valid against SSP 1.0"),
    "connector_unit": (dict(replace={"SystemStructure.ssd": lambda d: d.replace(b'<ssc:Real unit="N.m"/>',
                                                                             b'<ssc:Real unit="N"/>', 1)}),
                       r"connector GearStage.T_out has unit 'N', the FMU variable has 'N.m'"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_package_clear_error_nothing_written(built, tmp_path, monkeypatch, case):
    from hgrbs_tools.hosts.ssp_runner import SSPError, run_ssp
    kw, pattern = BAD[case]
    bad = _rewrite(built / "GearStage.ssp", tmp_path / f"{case}.ssp", **kw)
    tmp, cwd = tmp_path / "tmp", tmp_path / "cwd"
    tmp.mkdir()
    cwd.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.chdir(cwd)
    out = tmp_path / "out.csv"
    with pytest.raises(SSPError, match=pattern):
        run_ssp(bad, 0.01, 1e-3, out=out)
    assert not out.exists()
    assert list(cwd.iterdir()) == [] and list(tmp.iterdir()) == []     # the extraction folder is gone
    assert not (tmp_path.parent / "evil.txt").exists() and not Path("/tmp/evil.txt").exists()


def test_bad_extra_ssv(built, tmp_path):
    from hgrbs_tools.hosts.ssp_runner import SSPError, run_ssp
    with pytest.raises(SSPError, match=r"'R' is not a variable of any component"):
        run_ssp(built / "GearStage.ssp", 0.01, 1e-3, ssv=[SSP / "Drivetrain" / "rotor.ssv"])
    amb = _ssv(tmp_path / "amb.ssv", {"v": (8.0, "m/s", "Real")})          # the Rotor's and the Controller's input
    with pytest.raises(SSPError, match=r"parameter 'v' is ambiguous \(a variable of Rotor, Controller\)"):
        run_ssp(built / "Drivetrain.ssp", 0.01, 1e-3, ssv=[amb])
    driven = _ssv(tmp_path / "driven.ssv", {"pitch_demand": (0.1, "rad", "Real")})    # the Rotor's alone
    with pytest.raises(SSPError, match=r"Rotor.pitch_demand is an input driven by a connection"):
        run_ssp(built / "Drivetrain.ssp", 0.01, 1e-3, ssv=[driven])
    unit = _ssv(tmp_path / "unit.ssv", {"Rotor.R": (35.0, "kg", "Real")})
    with pytest.raises(SSPError, match=r"unit mismatch.*'kg' of another dimension"):
        run_ssp(built / "Drivetrain.ssp", 0.01, 1e-3, ssv=[unit])


def test_ssv_units_are_converted(built, tmp_path):
    """A value in another unit of the same dimension is converted to the FMU's unit (rad/s -> rpm)."""
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    ssv = _ssv(tmp_path / "rads.ssv", {"n_in": (700 * math.pi / 30, "rad/s", "Real")})
    t, r = run_ssp(built / "GearStage.ssp", 0.002, 1e-3, ssv=[ssv], record=["GearStage.n_out"])
    assert r["GearStage.n_out"][0] == pytest.approx(2800.0, rel=1e-12)


def test_refused_step_is_a_run_error_naming_the_reason(built, tmp_path):
    """The gear stage's RK4 step above its stability limit (h_stab 9.4e-5 s): the stage refuses it when it
    leaves initialization, naming solver.h, its value and the limit, and the runner reports that reason; no
    result file is written."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunError, run_ssp
    ssv = _ssv(tmp_path / "h.ssv", {"GearStage.solver.h": (2e-4, "s", "Real")})
    out = tmp_path / "r.csv"
    with pytest.raises(SSPRunError, match=r"GearStage.*solver\.h' = 0\.0002 s is above the RK4 stability limit"):
        run_ssp(built / "Drivetrain.ssp", 2.0, 1e-3, ssv=[ssv], out=out)
    assert not out.exists()


def test_a_failure_during_the_run_writes_what_was_recorded(built, tmp_path):
    """An unstable coupling (input.J = 2 kg.m2 at the rotor's compliant shaft, 1 ms: docs/ssp.md) diverges
    after a few hundred steps: the runner's error names the component and the likely causes (the coupling
    first), and the result file holds every sample up to the last completed step, finite, for inspection."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunError, run_ssp
    ssv = _ssv(tmp_path / "j.ssv", {"GearStage.input.J": (2.0, "kg.m2", "Real")})
    out = tmp_path / "grow.csv"
    with pytest.raises(SSPRunError) as ei:
        run_ssp(built / "Drivetrain.ssp", 5.0, 1e-3, ssv=[ssv], out=out)
    msg = str(ei.value)
    assert "GearStage" in msg and "coupling" in msg and f"written to {out}" in msg, msg
    data = np.genfromtxt(out, delimiter=",", names=True)
    t_fail = float(msg.split("results up to t = ")[1].split(" s")[0])
    assert len(data) > 10 and data["time_s"][-1] == pytest.approx(t_fail, abs=1e-9), msg
    assert np.all(np.isfinite(data.view((float, len(data.dtype.names)))))


def test_refused_parameter_is_a_run_error(built, tmp_path):
    from hgrbs_tools.hosts.ssp_runner import SSPRunError, run_ssp
    ssv = _ssv(tmp_path / "neg.ssv", {"Rotor.J_rotor": (-1.0, "kg.m2", "Real")})
    with pytest.raises(SSPRunError, match=r"J_rotor"):
        run_ssp(built / "Drivetrain.ssp", 0.01, 1e-3, ssv=[ssv])


# ---- the command line -----------------------------------------------------------------------------------
def test_cli_run_csv_and_netcdf(built, tmp_path, capsys):
    import xarray as xr

    from hgrbs_tools.cli import main
    csv = tmp_path / "r.csv"
    assert main(["ssp", "run", str(built / "Drivetrain.ssp"), "--stop", "0.02", "--step", "1e-3",
                 "--record", "Rotor.n_rotor", "--record", "GearStage.mesh.F", "--out", str(csv)]) == 0
    head = csv.read_text().splitlines()
    assert head[0] == "time [s],Rotor.n_rotor [rpm],GearStage.mesh.F [N]"
    assert len(head) == 1 + 21
    nc = tmp_path / "r.nc"
    assert main(["ssp", "run", str(built / "GearStage.ssp"), "--stop", "0.01", "--ssv",
                 str(SSP / "cases" / "n700_e50_c60_m0.ssv"), "--record", "GearStage.n_out", "--out", str(nc)]) == 0
    ds = xr.open_dataset(nc, engine="h5netcdf")
    assert ds["GearStage.n_out"].attrs["units"] == "rpm"
    assert float(ds["GearStage.n_out"][0]) == pytest.approx(2800.0)
    ds.close()
    png = tmp_path / "r.png"
    assert main(["ssp", "run", str(built / "Drivetrain.ssp"), "--stop", "0.01", "--record", "Wind.v",
                 "--record", "Rotor.T_in", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert main(["ssp", "run", str(tmp_path / "nope.ssp"), "--stop", "0.01"]) == 1
    assert "no such file" in capsys.readouterr().err


# ---- the drivetrain FMUs on their own: FMU state covers the physics, not only the variables -------------
@pytest.mark.parametrize("fmu,inputs,outputs", [
    ("DrivetrainRotor.fmu", {"v": 13.0, "n_in": 480.0}, ["n_rotor", "T_in", "pitch"]),
    ("DrivetrainWind.fmu", {}, ["v"]),
    ("DrivetrainGenerator.fmu", {"n_gen": 2100.0}, ["T_gen", "n_filt"]),
])
def test_drivetrain_fmu_state_restores_the_physics(built, fmu, inputs, outputs):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(built / fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(str(built / fmu))
    f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="x")
    try:
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        for n, x in inputs.items():
            f.setReal([vr[n]], [x])
        ovr = [vr[n] for n in outputs]

        def run(k0, n):
            out = []
            for k in range(k0, k0 + n):
                f.doStep(k * 0.05, 0.05)
                out.append(f.getReal(ovr))
            return np.array(out)

        run(0, 10)
        s = f.getFMUstate()
        blob = f.serializeFMUstate(s)
        a = run(10, 10)
        f.setFMUstate(s)
        b = run(10, 10)
        f.setFMUstate(f.deSerializeFMUstate(blob))
        c = run(10, 10)
        f.freeFMUstate(s)
        assert np.ptp(a, axis=0).max() > 0          # the state moves over the 10 steps
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
        f.terminate()
    finally:
        f.freeInstance()
        shutil.rmtree(d, ignore_errors=True)


@pytest.mark.parametrize("fmu", ["DrivetrainWind.fmu", "DrivetrainRotor.fmu", "DrivetrainGenerator.fmu"])
def test_drivetrain_fmus_validate(built, fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(built / fmu)) == []
    md = read_model_description(str(built / fmu))
    assert all(v.unit for v in md.modelVariables if v.type == "Real")     # units declared
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("system,step", [("GearStage", 1e-4), ("Drivetrain", 1e-3)])
def test_systems_carry_omsimulators_annotation(system, step):
    """OMSimulator types a system only by its vendor annotation: each top-level system carries an
    org.openmodelica annotation with a fixed-step master at the system's communication step (fmpy and
    libcosim read the plain SSP 1.0 beside it, checked by the schema and run tests above)."""
    from lxml import etree
    root = etree.parse(str(SSP / system / "SystemStructure.ssd")).getroot()
    sysel = root.find("{*}System")
    ann = [a for a in sysel.findall("{*}Annotations/{*}Annotation") if a.get("type") == "org.openmodelica"]
    assert len(ann) == 1
    fsm = ann[0].find("{*}Annotations/{*}SimulationInformation/{*}FixedStepMaster")
    assert fsm is not None and float(fsm.get("stepSize")) == step


# ---- String parameters: another DISCON.IN without repackaging -----------------------------------------------
def _discon_copy(dest: Path, **values) -> Path:
    """A copy of the committed DISCON.IN (and its rotor table) with some of its values replaced."""
    import re
    src = Path(__file__).resolve().parents[1] / "ssp" / "Drivetrain" / "rosco"
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(src / "Cp_Ct_Cq.txt", dest / "Cp_Ct_Cq.txt")
    text = (src / "DISCON.IN").read_text()
    for name, v in values.items():
        text, n = re.subn(rf"^\S+(\s+! {name}\b)", lambda m: f"{v}{m.group(1)}", text, flags=re.M)
        assert n == 1, name
    (dest / "DISCON.IN").write_text(text)
    return dest / "DISCON.IN"


def test_string_parameter_by_set_and_by_ssv(built, tmp_path, capsys):
    """Controller.discon_in, a String parameter, set by ``--set NAME=VALUE`` and by an .ssv (ssv:String): the
    controller runs that DISCON.IN (its rated torque VS_RtTq, VS_ArSatTq 7000 N.m instead of 7539: the torque
    demand above rated goes there); a missing file is refused naming it; a string for a Real, a number for a
    String and a NAME without '=' are refused naming the variable."""
    from hgrbs.ssv import write_ssv
    from hgrbs_tools.cli import main
    from hgrbs_tools.hosts.ssp_runner import SSPError, SSPRunError, run_ssp
    from hgrbs_tools.systems.ssp import turbine_case_values
    ssp = built / "Drivetrain.ssp"
    case = write_ssv(tmp_path / "case.ssv", turbine_case_values(16.0, i_ref=0.0), name="case")
    other = _discon_copy(tmp_path / "other", VS_RtTq="7000.0", VS_ArSatTq="7000.0")
    rec = ["Controller.T_gen_demand"]
    _, ref = run_ssp(ssp, 0.3, 1e-3, ssv=[case], record=rec)
    _, by_set = run_ssp(ssp, 0.3, 1e-3, ssv=[case], record=rec, sets={"Controller.discon_in": str(other)})
    ssv = write_ssv(tmp_path / "discon.ssv", {"Controller.discon_in": (str(other), "", "String")}, name="d")
    _, by_ssv = run_ssp(ssp, 0.3, 1e-3, ssv=[case, ssv], record=rec)
    print(f"\nT_gen_demand at 0.3 s: shipped {ref[rec[0]][-1]:.1f}, --set {by_set[rec[0]][-1]:.1f}, "
          f".ssv {by_ssv[rec[0]][-1]:.1f} N.m")
    assert ref[rec[0]][-1] == pytest.approx(7538.9, abs=1.0)
    assert by_set[rec[0]][-1] == pytest.approx(7000.0, abs=1.0)
    np.testing.assert_array_equal(by_ssv[rec[0]], by_set[rec[0]])
    # through the command line
    rc = main(["ssp", "run", str(ssp), "--stop", "0.3", "--ssv", str(case), "--record", rec[0],
               "--set", f"Controller.discon_in={other}"])
    out = capsys.readouterr().out
    import re
    assert rc == 0, out
    assert float(re.search(r"T_gen_demand\s+first\s+\S+\s+last\s+(\S+)", out).group(1)) == pytest.approx(7000.0, abs=1.0)
    # refusals, each naming what is wrong
    with pytest.raises(SSPRunError, match="discon_in"):
        run_ssp(ssp, 0.01, 1e-3, ssv=[case], sets={"Controller.discon_in": str(tmp_path / "none.IN")})
    with pytest.raises(SSPError, match=r"--set Rotor.R=big: Rotor.R is Real \[m\]; 'big' is not a number"):
        run_ssp(ssp, 0.01, 1e-3, sets={"Rotor.R": "big"})
    with pytest.raises(SSPError, match="nosuch.*not a variable of any component"):
        run_ssp(ssp, 0.01, 1e-3, sets={"nosuch": "1"})
    bad = write_ssv(tmp_path / "bad.ssv", {"Rotor.R": ("35", "", "String")}, name="bad")
    with pytest.raises(SSPError, match="Rotor.R is Real; the set gives the string '35'"):
        run_ssp(ssp, 0.01, 1e-3, ssv=[bad])
    bad = write_ssv(tmp_path / "bad2.ssv", {"Controller.discon_in": (1.0, "1", "Real")}, name="bad")
    with pytest.raises(SSPError, match="Controller.discon_in is a String; the set gives the number 1.0"):
        run_ssp(ssp, 0.01, 1e-3, ssv=[bad])
    assert main(["ssp", "run", str(ssp), "--set", "Controller.discon_in"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err
