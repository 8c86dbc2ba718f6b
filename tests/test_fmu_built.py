"""Tier 3: the built FMU through real hosts — fmpy (simulate_fmu and an FMU2Slave loop) and OSP libcosim
(libcosimpy, a C++ co-simulation engine).

The FMU is built once per module into a temporary folder (about a second: pythonfmu zips sources).

These tests compare the FMU with a library run in the same process: they check the FMI layer (hosts,
state, errors), not the physics, since a kernel regression changes both sides alike.  The gate for the
response is tests/test_models.py (every built FMU against its committed fmu_src/models/<Id>/reference.csv).
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from _compare import assert_ulps  # noqa: E402

fmpy = pytest.importorskip("fmpy", reason="fmpy is not installed: no FMU host to run the built FMU")
pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU cannot be built")

from fmpy.fmi1 import FMICallException  # noqa: E402
from lxml import etree  # noqa: E402

import hgrbs  # noqa: E402
from hgrbs import GearStage, OUTPUT_NAMES, SPECS  # noqa: E402
from hgrbs_tools.hosts.fmpy_host import GearStageInstance, simulate, start_values  # noqa: E402
from hgrbs.units import UNITS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
H = 1e-4
T_END = 0.01
FMI2_DISCARD, FMI2_ERROR = 2, 3


@pytest.fixture(scope="module")
def fmu(built_packages):
    return built_packages / "HelicalGearStage.fmu"


@pytest.fixture(scope="module")
def md_root(fmu):
    with zipfile.ZipFile(fmu) as z:
        return etree.fromstring(z.read("modelDescription.xml"))


@pytest.fixture(scope="module")
def library_run():
    """The reference case from the library, the numbers every host must reproduce."""
    m = GearStage()
    return m.simulate(T_END, H)


def rel_err(a, b, ref):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / (np.ptp(ref, axis=0) + 1e-300)))


# ---- the model description -----------------------------------------------------------------------------
def test_fmpy_validate_is_clean(fmu):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmu)) == []


def test_every_real_has_a_declared_unit_and_a_description(md_root):
    declared = {u.get("name"): u for u in md_root.find("UnitDefinitions")}
    for sv in md_root.find("ModelVariables"):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in declared, sv.get("name")
    rpm = declared["rpm"].find("BaseUnit")
    assert (rpm.get("rad"), rpm.get("s")) == ("1", "-1")
    assert float(rpm.get("factor")) == pytest.approx(math.pi / 30, rel=1e-15)
    assert declared["N/m1.5"].find("BaseUnit") is None          # no integer exponents exist for it
    n = declared["N"].find("BaseUnit")
    assert (n.get("kg"), n.get("m"), n.get("s")) == ("1", "1", "-2")
    assert set(declared) <= set(UNITS)


def test_every_parameters_csv_name_is_present_with_its_start_value_unit_and_type(md_root):
    svs = {sv.get("name"): sv for sv in md_root.find("ModelVariables")}
    for s in SPECS:
        sv = svs[s.name]
        el = sv.find(s.kind)
        assert el is not None, f"{s.name} is not {s.kind}"
        assert sv.get("causality") == s.causality, s.name
        start = float(el.get("start"))
        assert start == s.default, s.name
        if s.kind == "Real":
            assert el.get("unit") == s.unit, s.name
    # gear1.m's rule is (0, inf): the declared min is the smallest double above 0 (FMI's min is inclusive)
    for name, lo, hi in (("rho_1", 0.0, 1e-3), ("gear1.m", 5e-324, None), ("bearing1.N_b", 3, 16)):
        el = svs[name][0]
        assert float(el.get("min")) == lo and (hi is None or float(el.get("max")) == hi), name
    for name in ("solver.method", "solver.h", "solver.rtol", "solver.atol", "n_max"):
        assert svs[name].get("causality") == "parameter"
    assert float(svs["n_max"].find("Real").get("start")) == 3000.0


def test_structure_experiment_and_capabilities(md_root):
    cs = md_root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"
    de = md_root.find("DefaultExperiment")
    assert (float(de.get("startTime")), float(de.get("stopTime")), float(de.get("stepSize"))) == (0.0, 2.0, 1e-4)
    svs = list(md_root.find("ModelVariables"))
    outputs = [i + 1 for i, sv in enumerate(svs) if sv.get("causality") == "output"]
    ms = md_root.find("ModelStructure")
    assert [int(u.get("index")) for u in ms.find("Outputs")] == outputs
    initial = {int(u.get("index")) for u in ms.find("InitialUnknowns")}
    assert set(outputs) <= initial
    # outputs are readable in initialization mode, computed from all inputs and parameters (the static
    # equilibrium): initial = calculated, and InitialUnknowns without a dependencies list (= all knowns)
    assert all(svs[i - 1].get("initial") == "calculated" for i in outputs)
    assert all(u.get("dependencies") is None for u in ms.find("InitialUnknowns"))
    names = [svs[i - 1].get("name") for i in outputs]
    # the kernel's outputs in their committed order; the ones added later (shaft1.T, shaft2.T, mesh.DTE) are
    # appended after every committed row (value references are append-only)
    assert names[:38] == list(OUTPUT_NAMES[:38]) and set(OUTPUT_NAMES) <= set(names)
    from hgrbs.statistics import STAT_NAMES
    k = names.index("shaft1.T")
    assert names[k:k + 3] == ["shaft1.T", "shaft2.T", "mesh.DTE"] and k > 38
    from hgrbs.life_online import LIFE_NAMES
    ns, nl = len(STAT_NAMES), len(LIFE_NAMES)
    assert names[-ns - nl:-nl] == list(STAT_NAMES)                  # then the interval statistics
    assert names[-nl:] == list(LIFE_NAMES)                          # then the damage since the start


def test_resources_carry_the_physics_and_requirements(fmu):
    with zipfile.ZipFile(fmu) as z:
        names = set(z.namelist())
        req = z.read("resources/requirements.txt").decode().split()
    assert {"resources/hgrbs/__init__.py", "resources/hgrbs/kernel.py", "resources/hgrbs/parameters.csv",
            "resources/HelicalGearStage.py", "resources/hgrbs_fmi/variables.py"} <= names
    assert {r.split(">")[0].split("=")[0] for r in req} == {"numpy", "scipy", "numba"}
    assert not any("__pycache__" in n for n in names)


# ---- hosts reproduce the library ----------------------------------------------------------------------
def test_simulate_fmu_equals_the_library_run(fmu, library_run):
    res = simulate(fmu, stop=T_END, step=H, progress=False)
    assert res.data.shape == library_run.data.shape
    np.testing.assert_allclose(res.t, library_run.t, rtol=0, atol=1e-15)
    assert rel_err(res.data, library_run.data, library_run.data) < 1e-9


def test_simulate_fmu_with_start_values_equals_the_library(fmu):
    sv = start_values(sets={"n_in": 700.0, "gear1.m": 420.0, "bearing1.N_b": 13}, fmu=fmu)
    res = simulate(fmu, stop=T_END, step=H, start_values=sv, progress=False)
    m = GearStage(hgrbs.Parameters({"gear1.m": 420.0, "bearing1.N_b": 13}))
    ref = m.simulate(T_END, H, u=m.inputs(n_in=700.0))
    assert rel_err(res.data, ref.data, ref.data) < 1e-9


def test_ssv_file_sets_the_parameters(fmu, tmp_path):
    p = hgrbs.Parameters({"gear1.m": 430.0, "mesh.k": 4.0e9})
    ssv = p.to_ssv(tmp_path / "case.ssv", names=["gear1.m", "mesh.k"])
    sv = start_values(ssv=ssv, fmu=fmu)
    assert sv == {"gear1.m": 430.0, "mesh.k": 4.0e9}
    res = simulate(fmu, stop=2e-3, step=H, start_values=sv, progress=False)
    ref = GearStage(p).simulate(2e-3, H)
    assert rel_err(res.data, ref.data, ref.data) < 1e-9


def test_fmu2slave_loop_equals_the_library_run(fmu, library_run):
    with GearStageInstance(fmu) as g:
        g.initialize()
        times, out = g.run(T_END, H)
        assert g.errors() == []
    np.testing.assert_array_equal(times, library_run.t)
    assert rel_err(out, library_run.data, library_run.data) < 1e-9


def test_libcosim_agrees_with_fmpy(fmu, cosim):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    with GearStageInstance(fmu) as g:
        vr = g.vr
    execution = cosim(CosimExecution.from_step_size(int(round(H * 1e9))))     # nanoseconds
    idx = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="gear_stage"))
    assert execution.real_initial_value(idx, vr["n_in"], 700.0)
    observer = cosim(CosimObserver.create_last_value())
    execution.add_observer(observer)
    vrs = [vr[n] for n in OUTPUT_NAMES]
    n = int(round(T_END / H))
    out = []
    for _ in range(n):
        assert execution.step(1)
        out.append(observer.last_real_values(idx, vrs))
    ref = simulate(fmu, stop=T_END, step=H, start_values={"n_in": 700.0}, progress=False)
    assert rel_err(np.array(out), ref.data[1:], ref.data) < 1e-9


# ---- initialization mode: outputs readable before exitInitializationMode -------------------------------
def test_outputs_in_initialization_mode_through_fmpy(fmu):
    """A master that iterates initial values reads the static equilibrium of what it has set so far
    (not 0), and exitInitializationMode starts from exactly that state."""
    with GearStageInstance(fmu) as g:
        g.slave.setupExperiment(startTime=0.0)
        g.slave.enterInitializationMode()
        g.set({"n_in": 700.0, "T_in": 14000.0})
        during = g.outputs()
        assert g.get("n_out") == pytest.approx(700.0 * hgrbs.Parameters().ratio, rel=1e-12)
        g.set({"T_in": 11000.0, "rho_1": 5e-5})
        during2 = g.outputs()
        g.slave.exitInitializationMode()
        after = g.outputs()
        assert g.errors() == []
    m = GearStage()
    for got, u in ((during, m.inputs(n_in=700.0, T_in=14000.0)),
                   (during2, m.inputs(n_in=700.0, T_in=11000.0, rho_1=5e-5))):
        assert_ulps(got, hgrbs.kernel.outputs(0.0, m.static_equilibrium(u).y, *m.excitation(0.0, u)))  # clean start
    np.testing.assert_array_equal(after, during2)
    i = OUTPUT_NAMES.index("mesh.F")
    assert during2[i] < during[i]                       # the lower torque moved the static state


def _variant(fmu: Path, dest: Path, edit) -> Path:
    """A copy of the FMU whose packaged hgrbs/__init__.py is edited by ``edit(text) -> text``."""
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for it in zin.infolist():
            data = zin.read(it.filename)
            if it.filename == "resources/hgrbs/__init__.py":
                data = edit(data.decode()).encode()
            zout.writestr(it, data)
    return dest


@pytest.mark.parametrize("edit,words", [
    (lambda t: t.replace(f'__version__ = "{hgrbs.__version__}"', '__version__ = "99.0"'),
     ["version " + hgrbs.__version__, "(99.0)", "the imported one is used"]),
    (lambda t: t + "\n# another edit\n", ["same version", "other sources", "the imported one is used"]),
], ids=["other_version", "other_content"])
def test_an_hgrbs_imported_before_is_used_with_a_warning_when_it_differs(fmu, tmp_path, edit, words):
    """In this process hgrbs is the installed package; an FMU packaging another version (or other
    sources) still loads and runs on the imported one, and says so at warning level (never an error)."""
    variant = _variant(fmu, tmp_path / "HelicalGearStage.fmu", edit)
    with GearStageInstance(variant) as g:
        g.initialize()
        assert g.step(H) == 0 and g.errors() == []
        warnings = [m for lvl, m in g.log if lvl == "warning" and "hgrbs" in m]
    assert len(warnings) == 1 and all(w in warnings[0] for w in words), warnings
    with GearStageInstance(fmu) as g:                    # the FMU as built: same version, no such warning
        # (other sources can happen here: the tree may be edited after the build; another version cannot)
        assert not any("is not the version" in m for lvl, m in g.log if lvl == "warning")


# ---- state, reset, instances, step size --------------------------------------------------------------------
@pytest.mark.parametrize("method", ["RK4", "DP5"])
def test_state_get_set_and_serialize_continue_bit_for_bit(fmu, method):
    with GearStageInstance(fmu) as g:
        g.initialize({"solver.method": method})
        g.run(20 * H, H)
        state = g.slave.getFMUstate()
        blob = g.slave.serializeFMUstate(state)
        _, first = g.run(50 * H, H)
        g.t = 20 * H
        g.slave.setFMUstate(state)
        _, again = g.run(50 * H, H)
        g.t = 20 * H
        g.slave.setFMUstate(g.slave.deSerializeFMUstate(blob))
        _, restored = g.run(50 * H, H)
        g.slave.freeFMUstate(state)
        assert g.errors() == []
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, restored)


def test_serialized_state_restores_into_a_new_instance(fmu):
    with GearStageInstance(fmu, "a") as a:
        a.initialize({"n_in": 650.0})
        a.run(20 * H, H)
        blob = a.slave.serializeFMUstate(a.slave.getFMUstate())
        _, first = a.run(40 * H, H)
    with GearStageInstance(fmu, "b") as b:
        b.initialize()
        b.slave.setFMUstate(b.slave.deSerializeFMUstate(blob))
        b.t = 20 * H
        _, restored = b.run(40 * H, H)
        assert b.get("n_in") == 650.0
    np.testing.assert_array_equal(first, restored)


def test_reset_then_initialisation_equals_a_fresh_instance(fmu):
    with GearStageInstance(fmu) as g:
        g.initialize({"n_in": 800.0, "gear1.m": 300.0})
        g.run(30 * H, H)
        g.slave.reset()
        g.initialize()
        _, after_reset = g.run(30 * H, H)
    with GearStageInstance(fmu) as fresh:
        fresh.initialize()
        _, want = fresh.run(30 * H, H)
    np.testing.assert_array_equal(after_reset, want)


def test_two_interleaved_instances_are_independent(fmu):
    a, b = GearStageInstance(fmu, "a"), GearStageInstance(fmu, "b")
    try:
        a.initialize()
        b.initialize({"n_in": 900.0, "T_in": 15000.0})
        times = H * np.arange(31)
        oa, ob = [], []
        for k in range(30):
            for g, o in ((a, oa), (b, ob)):
                g.slave.doStep(times[k], times[k + 1] - times[k])
                o.append(g.outputs())
    finally:
        a.free()
        b.free()
    for values, sets in ((oa, {}), (ob, {"n_in": 900.0, "T_in": 15000.0})):
        with GearStageInstance(fmu) as g:
            g.initialize(sets)
            _, alone = g.run(30 * H, H)
        np.testing.assert_array_equal(np.array(values), alone[1:])


def test_rk4_communication_step_independence(fmu):
    fine = simulate(fmu, stop=0.02, step=1e-4, progress=False)
    coarse = simulate(fmu, stop=0.02, step=5e-4, progress=False)
    assert rel_err(fine.data[::5], coarse.data, fine.data) < 1e-6


# ---- bad input: a status, a message, and a new instance works ------------------------------------------
BAD = [
    ({"T_in": math.nan}, ["T_in", "nan", "finite"]),
    ({"n_in": -5.0}, ["n_in", "-5.0", "[0, 3000]"]),
    ({"n_in": 3001.0}, ["n_in", "3001.0", "[0, 3000]"]),
    ({"n_max": 1000.0, "n_in": 1500.0}, ["n_in", "1500.0", "[0, 1000]"]),
    ({"rho_1": 1.5e-3}, ["rho_1", "0.0015", "[0, 0.001]"]),
    ({"rho_2": -1e-5}, ["rho_2", "-1e-05", "[0, 0.001]"]),
    ({"mesh.k": -1.0}, ["mesh.k", "-1.0", "(0, inf)"]),
    ({"gear2.teeth": 2}, ["gear2.teeth", "2", "[3, 10000]"]),
    ({"solver.method": "Euler"}, ["solver.method", "Euler", "RK4, DP5"]),
]


@pytest.mark.parametrize("sets,words", BAD, ids=[",".join(f"{k}={v}" for k, v in b[0].items()) for b in BAD])
def test_bad_input_returns_a_status_and_names_the_variable(fmu, sets, words):
    with GearStageInstance(fmu) as g:
        with pytest.raises(FMICallException) as info:
            g.initialize(sets)                    # refused: the first step is fmi2Error (the loader)
            g.step(H)
        assert info.value.status == FMI2_ERROR
        errs = g.errors()
        assert errs and all(w in errs[0] for w in words), errs
        assert np.all(np.isfinite(g.outputs()))
    with GearStageInstance(fmu) as ok:           # after the error, a new instance works
        ok.initialize()
        assert ok.step(H) == 0 and ok.errors() == []


def test_bad_input_during_the_run(fmu):
    with GearStageInstance(fmu) as g:
        g.initialize()
        g.run(10 * H, H)
        last = g.outputs()
        with pytest.raises(FMICallException) as info:
            g.set({"rho_2": 5e-3})                # refused: the next step is fmi2Error (the loader)
            g.step(H)
        assert info.value.status == FMI2_ERROR
        assert "rho_2" in g.errors()[0] and "0.005" in g.errors()[0]
        np.testing.assert_array_equal(g.outputs(), last)


def test_a_step_above_the_stability_limit_is_an_error(fmu):
    with GearStageInstance(fmu) as g:
        g.initialize({"solver.h": 1e-3})          # far above the RK4 stability limit: refused at the start
        with pytest.raises(FMICallException) as info:
            g.step(1e-3)
        assert info.value.status == FMI2_ERROR
        assert any("solver.h" in e and "stability limit" in e for e in g.errors()), g.errors()
        assert np.all(np.isfinite(g.outputs()))


def test_a_divergence_returns_an_error_and_keeps_the_outputs_bounded(fmu):
    from hgrbs.statistics import MAX_DISPLACEMENT
    with GearStageInstance(fmu) as g:
        g.initialize()
        g.run(5e-3, 1e-3)
        g.set({"T_in": 1e12})                    # a torque no gearbox carries: the state leaves its bounds
        with pytest.raises(FMICallException) as info:
            for _ in range(200):
                g.step(1e-3)
        assert info.value.status in (FMI2_DISCARD, FMI2_ERROR)
        assert any("finite" in e or "bound" in e for e in g.errors())     # the divergence guard's bound
        out = g.outputs()
        assert np.all(np.isfinite(out))
        disp = [i for i, n in enumerate(OUTPUT_NAMES[:22]) if not n.endswith("theta")]
        assert np.abs(out[disp]).max() <= MAX_DISPLACEMENT


def test_percent_in_a_message_reaches_the_host_intact(fmu):
    with GearStageInstance(fmu) as g:
        with pytest.raises(FMICallException):
            g.initialize({"solver.method": "RK4%s%n"})  # unescaped, printf would read these as conversions
            g.step(H)
        assert "'RK4%s%n'" in g.errors()[0]


# ---- loading: the JIT cache survives new extraction folders ----------------------------------------------
def test_physics_comes_from_a_stable_cache_folder_in_a_fresh_process(fmu, tmp_path, fresh_fmu_cache):
    """A process that has not imported hgrbs loads the FMU twice from two extraction folders: both loads
    import the same cached copy of the packaged sources (so numba's cache next to it is reused)."""
    env = dict(os.environ, HGRBS_FMU_CACHE=str(fresh_fmu_cache), PYTHONNOUSERSITE="1")
    script = textwrap.dedent(f"""
        import shutil, sys
        # hide the editable install: hgrbs must come from the FMU's resources (via the cache copy)
        sys.path[:] = [p for p in sys.path if not p.rstrip("/").endswith("fmu_src")]
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        paths = []
        for name in ("one", "two"):
            d = extract({str(fmu)!r})
            md = read_model_description({str(fmu)!r})
            s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            s.doStep(0.0, 1e-4)
            paths.append((sys.modules["hgrbs"].__file__, str(d)))
            s.terminate()
            s.freeInstance()
            shutil.rmtree(d)        # as fmpy does: the second load must not need the first folder
        print(repr(paths))
    """)
    r = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    paths = eval(r.stdout.strip().splitlines()[-1])
    (f1, d1), (f2, d2) = paths
    assert d1 != d2
    assert f1 == f2 and f1.startswith(str(fresh_fmu_cache))
    assert not f1.startswith(d1)


# ---- hgrbs simulate -------------------------------------------------------------------------------------
def test_cli_simulate_writes_results_figures_and_lines(fmu, tmp_path, capsys):
    from hgrbs_tools.cli import main
    out = tmp_path / "run.csv"
    rc = main(["simulate", "--fmu", str(fmu), "--stop", "0.08", "--step", "1e-4", "--set", "n_in=600",
               "--out", str(out), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert len(data) == 801 and "mesh.F" in open(out).readline()
    ref = GearStage().simulate(0.08, 1e-4, u=GearStage().inputs(n_in=600.0))
    np.testing.assert_allclose(data["meshF"], ref["mesh.F"], rtol=1e-9, atol=1e-9 * np.ptp(ref["mesh.F"]))
    assert (tmp_path / "run_waveforms.png").stat().st_size > 10_000
    assert (tmp_path / "run_spectra.png").stat().st_size > 10_000
    assert "spectral lines of mesh.F" in text and "f_t" in text      # the 159 Hz torque line is found
    assert "f_m = 1000.00" in text                                   # 600 rpm x 100 teeth / 60


def test_cli_simulate_netcdf_and_ssv(fmu, tmp_path):
    import xarray as xr
    from hgrbs_tools.cli import main
    ssv = hgrbs.Parameters({"gear2.m": 80.0}).to_ssv(tmp_path / "p.ssv", names=["gear2.m"])
    out = tmp_path / "run.nc"
    assert main(["simulate", "--fmu", str(fmu), "--ssv", str(ssv), "--stop", "0.02", "--out", str(out),
                 "--no-progress", "--no-plots"]) == 0
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds["n_out"].attrs["units"] == "rpm" and ds.attrs["param.gear2.m"] == 80.0
    ref = GearStage(hgrbs.Parameters({"gear2.m": 80.0})).simulate(0.02, 1e-4)
    assert rel_err(ds["gear2.y"].values, ref["gear2.y"], ref["gear2.y"]) < 1e-9
    ds.close()


def test_cli_simulate_reports_bad_values(fmu, tmp_path, capsys):
    from hgrbs_tools.cli import main
    assert main(["simulate", "--fmu", str(fmu), "--set", "no.such=1", "--out", str(tmp_path / "x.csv")]) == 2
    assert "no.such" in capsys.readouterr().err
    assert main(["simulate", "--fmu", str(fmu), "--set", "mesh.F=1", "--out", str(tmp_path / "x.csv")]) == 2
    assert "mesh.F" in capsys.readouterr().err
    rc = main(["simulate", "--fmu", str(fmu), "--set", "n_in=4000", "--stop", "0.01",
               "--out", str(tmp_path / "x.csv"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 1 and "n_in" in err and "4000" in err and "[0, 3000]" in err


# ---- the generic builder (hgrbs_tools.build.fmus), as the drivetrain slaves use it --------------------------------
TOY = '''
from pythonfmu import Fmi2Slave
from hgrbs_fmi import Var, register_all

VARIABLES = [
    Var("torque", "input", type="Real", start=10.0, unit="N.m", min=-100.0, max=100.0, description="input torque"),
    Var("gain", "parameter", type="Real", start=2.0, unit="1", min=0.0, description="gain"),
    Var("count", "parameter", type="Integer", start=3, min=1, max=9, description="an integer"),
    Var("speed", "output", type="Real", unit="rpm", description="output speed"),
]


class ToyBuildSlave(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.torque, self.gain, self.count, self.speed = 10.0, 2.0, 3, 0.0
        register_all(self, VARIABLES)

    def do_step(self, t, dt):
        self.speed = self.gain * self.torque * self.count
        return True
'''


def test_build_fmu_generic_slave(tmp_path):
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu
    from hgrbs_tools.build.fmus import build_fmu
    script = tmp_path / "ToyBuildSlave.py"
    script.write_text(TOY)
    out = build_fmu(script, tmp_path / "out", requirements=["numpy"],
                    experiment={"startTime": 0.0, "stopTime": 0.5, "stepSize": 0.1})
    assert out == tmp_path / "out" / "ToyBuildSlave.fmu"
    assert validate_fmu(str(out)) == []
    with zipfile.ZipFile(out) as z:
        root = etree.fromstring(z.read("modelDescription.xml"))
        assert z.read("resources/requirements.txt").decode() == "numpy\n"
    svs = {sv.get("name"): sv for sv in root.find("ModelVariables")}
    assert svs["torque"][0].get("unit") == "N.m" and svs["torque"][0].get("max") == "100.0"
    assert svs["count"][0].get("min") == "1" and svs["count"][0].get("start") == "3"
    assert svs["speed"].get("initial") == "calculated" and svs["torque"].get("initial") is None
    assert {u.get("name") for u in root.find("UnitDefinitions")} == {"N.m", "1", "rpm"}
    assert float(root.find("DefaultExperiment").get("stopTime")) == 0.5
    r = simulate_fmu(str(out), start_values={"gain": 3.0})
    assert r["speed"][-1] == 3.0 * 10.0 * 3


def test_build_fmu_refuses_a_real_without_unit(tmp_path):
    from hgrbs_tools.build.fmus import BuildError, build_fmu
    script = tmp_path / "ToyNoUnitSlave.py"
    script.write_text(TOY.replace('unit="rpm", ', "").replace("ToyBuildSlave", "ToyNoUnitSlave"))
    with pytest.raises(BuildError, match="speed.*unit"):
        build_fmu(script, tmp_path / "out")


def test_var_defaults_follow_fmi_causality_rules():
    from hgrbs_fmi import Var
    assert (Var("p", "parameter", start=1.0, unit="m").variability, Var("p", "parameter", start=1.0).initial) == \
        ("fixed", "exact")
    assert (Var("y", "output", unit="m").variability, Var("y", "output").initial) == ("continuous", "calculated")
    assert Var("u", "input", start=0.0).initial is None
    with pytest.raises(ValueError, match="needs a start value"):
        Var("u", "input")
    with pytest.raises(ValueError, match="not finite"):
        Var("p", "parameter", start=math.nan)


LIBCOSIM_BAD = r"""
import sys
from fmpy import read_model_description
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave
log_output_level(CosimLogLevel.ERROR)
fmu = sys.argv[1]
vr = {v.name: v.valueReference for v in read_model_description(fmu).modelVariables}
ex = CosimExecution.from_step_size(100000)
idx = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="bad"))
ex.real_initial_value(idx, vr["n_in"], 5000.0)
print("BAD_STEP", ex.step(1))
ex2 = CosimExecution.from_step_size(100000)
ex2.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="good"))
print("GOOD_STEP", ex2.step(3))
# free the executions (and with them the FMU instances) while the interpreter is alive: left to
# interpreter shutdown, libcosim's teardown of a Python-based FMU aborts now and then (~1 in 10)
del ex, ex2
import gc
gc.collect()
print("FREED")
"""


def test_libcosim_survives_a_bad_input(fmu):
    """libcosim sees the refused step as an error of the execution, logs the FMU's message, and the
    process goes on (run in a subprocess: a host that aborted on fmi2Fatal would take pytest with it)."""
    pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed: second host missing")
    # libcosim 0.x aborts (std::terminate) on fmi2Error during initialization: the loader's default
    # (HGRBS_FMU_LOGGED_ERRORS unset = step) keeps setters at fmi2OK and fails the first step (docs/hosts.md)
    env = {k: v for k, v in os.environ.items() if k != "HGRBS_FMU_LOGGED_ERRORS"}
    r = subprocess.run([sys.executable, "-c", LIBCOSIM_BAD, str(fmu)], capture_output=True, text=True,
                       timeout=300, cwd=str(fmu.parent), env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "BAD_STEP False" in r.stdout
    assert "GOOD_STEP True" in r.stdout and "FREED" in r.stdout
    log = r.stdout + r.stderr
    assert "input 'n_in' = 5000.0 rpm is out of range" in log and "[0, 3000]" in log
