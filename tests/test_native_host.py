"""The C loader (hgrbs_tools.build.native) in front of pythonfmu's binary, through a plain C host and fmpy.

- tests/c_host/fmi2_host.c, compiled here, is a process without Python: it dlopens the extracted FMU's
  binaries/linux64/<id>.so with a clean environment (no PYTHONPATH/PYTHONHOME), so the loader must load
  the recorded libpython and start the interpreter itself.
- fmpy is a process with Python: the loader loads nothing and forwards.

Skipped when no C compiler is present.  About 10-15 s (two FMU builds, one numba-cached host run each).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from _compare import assert_ulps  # noqa: E402

fmpy = pytest.importorskip("fmpy", reason="fmpy is not installed: no FMU host to compare with")
pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU cannot be built")

from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from hgrbs_tools.build.native import CONFIG_SUFFIX, INNER_SUFFIX, find_compiler, install_loader  # noqa: E402
import hgrbs  # noqa: E402
from hgrbs import OUTPUT_NAMES, GearStage  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HOST_C = Path(__file__).with_name("c_host") / "fmi2_host.c"
H, N_STEPS, N_IN = 1e-4, 100, 700.0
OUTPUTS = ["gear1.y", "gear1.x", "mesh.F", "n_out"]
INSTANTIATE_NULL = 3          # fmi2_host's exit code for "fmi2Instantiate returned NULL"
FMI2_ERROR = 3


@pytest.fixture(scope="module")
def cc():
    c = find_compiler()
    if c is None:
        pytest.skip("no C compiler (cc/gcc) on PATH: the loader cannot be built, the C host cannot run")
    return c


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, cc):
    """(pythonfmu's FMU as built, the same FMU with the loader installed)."""
    from pythonfmu.builder import FmuBuilder
    if not FmuBuilder.has_binary():
        pytest.skip("pythonfmu has no FMI binary for this platform")
    from hgrbs_tools.build.fmus import build_model
    d = tmp_path_factory.mktemp("native")
    raw = build_model("HelicalGearStage", d / "raw", loader=False)
    with_loader = d / "loader" / "HelicalGearStage.fmu"
    with_loader.parent.mkdir()
    shutil.copy(raw, with_loader)
    assert install_loader(with_loader, cc=cc, log=lambda *a: pytest.fail(f"unexpected log: {a}"))
    return raw, with_loader


@pytest.fixture(scope="module")
def loader_fmu(fmus):
    return fmus[1]


@pytest.fixture(scope="module")
def md(loader_fmu):
    return read_model_description(str(loader_fmu))


@pytest.fixture(scope="module")
def vr(md):
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="module")
def unzipped(loader_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("unzipped")
    with zipfile.ZipFile(loader_fmu) as z:
        z.extractall(d)
    return d


@pytest.fixture(scope="module")
def host(cc, tmp_path_factory):
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    r = subprocess.run([cc, "-O2", "-o", str(exe), str(HOST_C), "-ldl"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return exe


def clean_env(**extra) -> dict:
    """A host process's environment with nothing Python-related in it."""
    env = {k: os.environ[k] for k in ("PATH", "HOME", "LANG", "TMPDIR") if k in os.environ}
    env.update(extra)
    return env


def run_host(host, unzipped, md, vr, env, set_value=f"n_in={N_IN}", steps=N_STEPS):
    name, value = set_value.split("=")
    binary = unzipped / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    args = [str(host), str(binary), (unzipped / "resources").as_uri(), md.guid, f"{vr[name]}={value}",
            str(steps), repr(H)] + [str(vr[o]) for o in OUTPUTS]
    t0 = time.perf_counter()
    r = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120)
    return r, time.perf_counter() - t0


class Log(list):
    """A logger for simulate_fmu (status, message).  Always pass one: fmpy's C logging proxy keeps ONE
    static pointer to the last logger registered, so simulate_fmu with its default logger after a run
    with a custom logger (now freed) calls freed memory as soon as the FMU logs anything; with the
    loader an FMU logs its errors even with debug logging off (docs/hosts.md)."""

    def __call__(self, env, name, status, category, message):
        self.append((status, message.decode("utf-8", "replace")))

    def text(self) -> str:
        return "\n".join(m for _, m in self)


def logged(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("LOG ")]


# ---- the C host: a process without Python -------------------------------------------------------------
def test_c_host_runs_the_fmu_and_matches_fmpy(host, unzipped, md, vr, loader_fmu):
    r, wall = run_host(host, unzipped, md, vr, clean_env())
    assert r.returncode == 0, r.stderr[-3000:]
    assert "NULL-STRING" not in r.stderr
    rows = np.array([[float(x) for x in line.split()] for line in r.stdout.splitlines()])
    assert rows.shape == (N_STEPS, 1 + len(OUTPUTS))
    ref = simulate_fmu(str(loader_fmu), start_values={"n_in": N_IN}, stop_time=N_STEPS * H, step_size=H,
                       output_interval=H, output=OUTPUTS, logger=Log())
    assert len(ref) == N_STEPS + 1
    np.testing.assert_allclose(rows[:, 0], ref["time"][1:], rtol=0, atol=1e-15)
    for j, name in enumerate(OUTPUTS, start=1):
        want = ref[name][1:]
        # two processes: the fast-math kernel's vectorised reductions may start at another array alignment and
        # round differently, and the dynamics carry that on (mesh.F: 4e-9 N of 75 kN after 20 steps, seen); so
        # 1e-12 of the signal's scale, its peak-to-peak or (within the clean start's small ripple) its size
        scale = max(float(np.ptp(want)), float(np.max(np.abs(want)))) or 1.0
        assert np.max(np.abs(rows[:, j] - want)) <= 1e-12 * scale, name
    print(f"C host: {N_STEPS} steps, wall {wall:.2f} s (process start, libpython, imports, numba cache)")


def test_c_host_without_the_packages_gets_one_message_and_null(host, unzipped, md, vr, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    r, _ = run_host(host, unzipped, md, vr, clean_env(HGRBS_FMU_PYTHONPATH=str(empty)))
    assert r.returncode == INSTANTIATE_NULL, (r.returncode, r.stderr[-3000:])   # not a signal
    msgs = logged(r.stderr)
    assert len(msgs) == 1, msgs
    m = msgs[0]
    assert m.startswith("LOG Error")
    assert "No module named 'numpy'" in m
    assert "-m pip install" in m and "requirements.txt" in m and str(empty) in m


def test_c_host_with_a_python_that_cannot_start(host, unzipped, md, vr, tmp_path):
    empty = tmp_path / "nohome"
    empty.mkdir()
    r, _ = run_host(host, unzipped, md, vr, clean_env(HGRBS_FMU_PYTHONHOME=str(empty),
                                                      HGRBS_FMU_PYTHONPATH=str(empty)))
    assert r.returncode == INSTANTIATE_NULL, (r.returncode, r.stderr[-3000:])
    msgs = logged(r.stderr)
    assert len(msgs) == 1 and "cannot start" in msgs[0] and "HGRBS_FMU_PYTHONHOME" in msgs[0], msgs


def test_c_host_with_a_missing_libpython(host, unzipped, md, vr, tmp_path):
    r, _ = run_host(host, unzipped, md, vr, clean_env(HGRBS_FMU_LIBPYTHON=str(tmp_path / "libpython9.9.so")))
    assert r.returncode == INSTANTIATE_NULL, (r.returncode, r.stderr[-3000:])
    msgs = logged(r.stderr)
    assert len(msgs) == 1 and "cannot load libpython" in msgs[0] and "HGRBS_FMU_LIBPYTHON" in msgs[0], msgs


@pytest.mark.parametrize("mode", ["step", "all"])
def test_c_host_refused_value_is_an_error_with_debug_logging_off(host, unzipped, md, vr, mode):
    """Default (HGRBS_FMU_LOGGED_ERRORS unset = step): setReal takes the refusal quietly (a host such as
    libcosim may not survive fmi2Error before its first step) and the first doStep is fmi2Error with the
    message; with ``all`` the setReal itself returns fmi2Error."""
    env = clean_env() if mode == "step" else clean_env(HGRBS_FMU_LOGGED_ERRORS="all")
    r, _ = run_host(host, unzipped, md, vr, env, set_value="n_in=5000", steps=3)
    assert r.returncode == 4, (r.returncode, r.stderr[-3000:])     # a call returned fmi2Error
    assert ("setReal(c, &vr, 1, &v) returned status 3" in r.stderr) == (mode == "all"), r.stderr[-2000:]
    if mode == "step":
        assert "doStep(c, t, dt, 1) returned status 3" in r.stderr
    msgs = logged(r.stderr)
    assert any("n_in" in m and "5000" in m and "[0, 3000]" in m for m in msgs), msgs
    assert "NULL-STRING" not in r.stderr


# ---- fmpy: a process with Python ----------------------------------------------------------------------
@pytest.mark.parametrize("start,words", [({"n_in": 5000.0}, ["n_in", "5000", "[0, 3000]"]),
                                         ({"solver.method": "XYZ"}, ["solver.method", "XYZ", "RK4, DP5"])])
def test_fmpy_refused_value_raises_and_names_it(loader_fmu, start, words):
    log = Log()
    with pytest.raises(FMICallException) as info:
        simulate_fmu(str(loader_fmu), start_values=start, stop_time=10 * H, step_size=H, debug_logging=False,
                     logger=log)
    assert info.value.status == FMI2_ERROR
    assert all(w in log.text() for w in words), log
    assert log[0][0] == FMI2_ERROR


def test_fmpy_validate_is_clean_and_results_equal_pythonfmus(fmus):
    from fmpy.validation import validate_fmu
    raw, with_loader = fmus
    assert validate_fmu(str(with_loader)) == []
    kw = dict(start_values={"n_in": N_IN}, stop_time=N_STEPS * H, step_size=H, output_interval=H, output=OUTPUTS,
              logger=Log())
    a = simulate_fmu(str(raw), **kw)
    b = simulate_fmu(str(with_loader), **kw)
    for name in ("time", *OUTPUTS):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def instance_logging_to(fmu, md, name, msgs, logging_on):
    """An instantiated FMU2Slave whose log messages go to msgs as (status, category, text); returns (slave,
    extraction folder, callbacks): the callbacks must stay referenced while the instance lives."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    unzipdir = fmpy.extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda c, n, st, cat, m: msgs.append((st, cat, m.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s.instantiate(loggingOn=logging_on, callbacks=cb)
    return s, unzipdir, cb


def test_after_fmi2error_set_fmu_state_and_reset_are_the_ways_out(loader_fmu, md, vr):
    """FMI 2.0: after fmi2Error the host may only get/set/free FMU states, reset or free the instance
    (and read values for diagnosis).  Both ways out work, and the errors are fmi2Error, not Discard."""
    msgs = []
    s, unzipdir, cb = instance_logging_to(loader_fmu, md, "sm", msgs, logging_on=False)
    try:
        y, n_in = vr["gear1.y"], vr["n_in"]
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([n_in], [N_IN])
        s.exitInitializationMode()
        for k in range(5):
            s.doStep(k * H, H)
        state = s.getFMUstate()
        s.doStep(5 * H, H)
        y_good = s.getReal([y])[0]

        s.setFMUstate(state)
        s.setReal([n_in], [5000.0])                           # refused (logged); the default mode keeps fmi2OK
        with pytest.raises(FMICallException) as info:       # the error is sticky: the step is refused
            s.doStep(5 * H, H)
        assert info.value.status == FMI2_ERROR
        assert all(cat for _, cat, _ in msgs) and any(st == FMI2_ERROR and "n_in" in m for st, _, m in msgs)
        assert all(st >= 1 for st, _, _ in msgs)            # debug logging off: no OK-level message

        s.setFMUstate(state)                                  # way out 1: a state stored before the error
        s.doStep(5 * H, H)
        assert s.getReal([y])[0] == y_good

        s.setReal([n_in], [-1.0])
        with pytest.raises(FMICallException):
            s.doStep(6 * H, H)
        s.reset()                                             # way out 2: reset, then a new initialization
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([n_in], [N_IN])
        s.exitInitializationMode()
        for k in range(6):
            s.doStep(k * H, H)
        assert s.getReal([y])[0] == y_good
        s.freeFMUstate(state)
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)


def test_up_to_date_reals_are_read_directly_and_stale_ones_through_the_slave(loader_fmu, md, vr):
    """The loader reads up-to-date Reals from the slave's value array (no Python call); a read that needs a
    refresh first (an output in initialization mode after a parameter changed) goes through the slave and
    gets the refreshed value.  With debug logging on, fmi2Terminate says how many reads were direct."""
    msgs = []
    s, unzipdir, cb = instance_logging_to(loader_fmu, md, "direct", msgs, logging_on=True)
    try:
        y, n_in = vr["gear1.y"], vr["n_in"]
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr["T_in"]], [0.0])                        # no torque: another start state
        y_unloaded = s.getReal([y])[0]                        # stale: computed by the slave when read
        s.setReal([vr["T_in"]], [hgrbs.params.SPEC["T_in"].default])
        s.setReal([n_in], [N_IN])
        y_start = s.getReal([y])[0]
        assert y_start != y_unloaded                          # the refresh happened: not the old value
        s.exitInitializationMode()
        got = []
        for k in range(3):
            s.doStep(k * H, H)
            got.append(s.getReal([y, vr["mesh.F"]]))
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    m = GearStage()
    u = m.inputs(n_in=N_IN)
    st = m.static_equilibrium(u)
    assert y_start == m.static_outputs(st)[OUTPUT_NAMES.index("gear1.y")]
    yy = st.y.copy()
    for k in range(3):
        yy = m.advance(yy, k * H, (k + 1) * H, u)
    assert_ulps(got[-1][0], m.outputs(3 * H, yy, u)[OUTPUT_NAMES.index("gear1.y")])   # another compiled path
    line = [m for _, _, m in msgs if "read the values directly" in m]
    assert line == ["getReal: 3 of 5 calls read the values directly (the rest through the slave)"], msgs[-5:]


def _slave_values(s) -> list[float]:
    """The slave's own value array, as its FMU state holds it (serialized JSON: hgrbs_fmi.slave)."""
    import json
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    return json.loads(bytes(blob).decode("utf-8"))["values"]


def test_direct_reads_follow_the_slave_after_state_restore_reset_and_reinitialisation(loader_fmu, md, vr):
    """The loader reads the slave's arrays through a reference it holds (hgrbs_fmi.direct_read): after
    fmi2SetFMUstate, after fmi2Reset (a new slave, new arrays) and after a new initialisation the Reals it
    reads directly are the slave's own values (its serialized FMU state), bit for bit, and the reads were
    direct (fmi2Terminate's count)."""
    msgs = []
    s, unzipdir, cb = instance_logging_to(loader_fmu, md, "dr", msgs, logging_on=True)
    outs = [vr[n] for n in OUTPUT_NAMES]
    reads = 0

    def check():
        nonlocal reads
        got = s.getReal(outs)
        s.getReal(outs)                                       # the second read of the same state: direct
        reads += 2
        own = _slave_values(s)
        assert list(got) == [own[r] for r in outs]

    def start():
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr["n_in"]], [N_IN])
        s.exitInitializationMode()

    try:
        start()
        for k in range(3):
            s.doStep(k * H, H)
        check()
        state = s.getFMUstate()
        for k in range(3, 6):
            s.doStep(k * H, H)
        s.setFMUstate(state)                                  # values written in place
        check()
        s.doStep(3 * H, H)
        check()
        s.freeFMUstate(state)
        s.reset()                                             # a new slave: the loader takes its arrays
        start()
        s.doStep(0.0, H)
        check()
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    line = [m for _, _, m in msgs if "read the values directly" in m]
    assert len(line) == 1, msgs[-5:]
    direct = int(line[0].split("getReal: ")[1].split(" of ")[0])
    assert direct >= reads // 2, line                          # at least every second read was direct


def test_the_arrays_the_loader_reads_are_never_rebound():
    """The slave base binds its four direct-read arrays once, in Slave.__init__, and writes them in place
    only: no other assignment to them anywhere in the slave glue or the model scripts."""
    import re
    root = Path(hgrbs.__file__).resolve().parents[1]
    pat = re.compile(r"self\.(_values|_is_real|_needs|_stale_word)\s*=[^=]")
    found = []
    for f in [*(root / "hgrbs_fmi").glob("*.py"), *(root / "models").glob("*/*.py")]:
        for i, line in enumerate(f.read_text().splitlines(), 1):
            if pat.search(line):
                found.append((f.name, i, line.strip()))
    assert sorted(n for _, _, n in [(a, b, c.split("=")[0].strip()) for a, b, c in found]) == [
        "self._is_real", "self._needs", "self._stale_word", "self._values"], found
    assert {f for f, _, _ in found} == {"slave.py"}


# ---- the build step -----------------------------------------------------------------------------------
def test_installed_layout_and_no_python_symbol_in_the_loader(loader_fmu, md, unzipped):
    mid = md.coSimulation.modelIdentifier
    lin = unzipped / "binaries" / "linux64"
    assert (lin / f"{mid}{INNER_SUFFIX}").exists() and (lin / f"{mid}{CONFIG_SUFFIX}").exists()
    cfg = dict(line.split("=", 1) for line in (lin / f"{mid}{CONFIG_SUFFIX}").read_text().splitlines()
               if line and not line.startswith("#"))
    assert set(cfg) == {"libpython", "pythonhome", "pythonpath", "python"} and Path(cfg["libpython"]).exists()
    nm = shutil.which("nm")
    if nm:
        undefined = subprocess.run([nm, "-u", str(lin / f"{mid}.so")], capture_output=True, text=True).stdout
        assert "Py" not in undefined, undefined    # loadable in a process without libpython


def test_without_a_compiler_the_fmu_is_left_alone(fmus, tmp_path):
    raw = fmus[0]
    copy = tmp_path / raw.name
    shutil.copy(raw, copy)
    lines = []
    assert install_loader(copy, cc="no-such-compiler-hgrbs", log=lines.append) is False
    assert len(lines) == 1 and "left as pythonfmu built it" in lines[0]
    assert copy.read_bytes() == raw.read_bytes()


def test_without_a_c_compiler_the_fmu_keeps_pythonfmus_binary_and_says_so_once(tmp_path, monkeypatch, capsys):
    """build_fmu.py on a machine without cc/gcc: the FMUs are built as pythonfmu makes them (no loader, no
    recorded environment), and one line says so for the whole build."""
    import hgrbs_tools.build.fmus as build
    import hgrbs_tools.build.native as native
    monkeypatch.setattr(native, "find_compiler", lambda cc=None: None)
    monkeypatch.setattr(build, "_SAID_NO_COMPILER", [])
    a = build.build_model("HelicalGearStage", tmp_path)
    b = build.build_model("DrivetrainWind", tmp_path)
    said = [line for line in capsys.readouterr().out.splitlines() if "no C compiler" in line]
    assert len(said) == 1, said
    for fmu in (a, b):
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
        ident = fmu.stem
        assert f"binaries/linux64/{ident}.so" in names
        assert not any(n.endswith(INNER_SUFFIX) or n.endswith(CONFIG_SUFFIX) for n in names)
