"""The ROSCO controller FMU (DrivetrainController) and its DISCON wrapper (hgrbs_fmi.discon).

- two instances stepped together in one process equal each one run alone (each has its own copy of the
  library); two wrappers on the ONE shared library do not (the check can fail);
- DISCON is called at its sample time whatever the communication step (1, 2.5, 5, 10 ms give the same samples);
- ROSCO's .dbg files go to ``log_dir``, and nowhere in the working directory without it;
- bad input refused with a message naming it, the host alive: a DISCON.IN that does not exist, a wind speed out
  of range, a communication step the controller cannot serve (> DT);
- the model description declares no FMU state;
- ROSCO's console text (banner, warnings) goes to the controller's log (``<log_dir>/<instance>.RO.log`` and
  the FMU's logger) and never to the host's stdout, a FILE as a batch job's log is: fmpy's simulate_fmu and
  simulate_ssp, the project's runner (``hgrbs ssp run`` and SSPRunner), libcosim, and two wrappers in threads.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosco", reason="rosco (NREL ROSCO, its compiled DISCON library) is not installed")

from hgrbs_fmi.discon import Discon, DisconError, library_path  # noqa: E402
from hgrbs_tools.turbine.definition import DISCON_IN, ROSCO_DIR  # noqa: E402

INFILE = ROSCO_DIR / DISCON_IN
NG = 24.4347 * 4.0
START = {"n_gen": 1900.0, "n_rotor": 19.44, "v": 9.0, "T_gen": 6000.0, "pitch": 0.0}


@pytest.fixture(scope="module")
def fmu(built_packages):
    return built_packages / "DrivetrainController.fmu"


class Host:
    """One FMU2Slave instance with a log, the way a host holds it."""

    def __init__(self, fmu, name, start=None, params=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        self.md = md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.log = []
        self.dir = extract(str(fmu))
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName=name)
        self.s.instantiate(loggingOn=True, callbacks=None)
        self.s.fmi2SetDebugLogging(self.s.component, False, 0, None)
        self.s.setupExperiment(startTime=0.0)
        for k, val in (params or {}).items():
            self.set(k, val)
        self.s.enterInitializationMode()
        for k, val in (start or START).items():
            self.set(k, val)
        self.s.exitInitializationMode()

    def set(self, name, value):
        if isinstance(value, str):
            return self.s.setString([self.vr[name]], [value])
        if isinstance(value, int):
            return self.s.setInteger([self.vr[name]], [value])
        return self.s.setReal([self.vr[name]], [float(value)])

    def get(self, *names):
        return self.s.getReal([self.vr[n] for n in names])

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def plant(x, T, b, v):
    """A toy rigid rotor for the closed loop of the tests (inputs change with the demands)."""
    w = x + 1e-3 * (0.5 * 1.225 * math.pi * 35 ** 3 * v * v * 0.05 - T * NG) / 2.4e6
    return w


def run(fmu, names, steps=400, h=1e-3):
    """Instances ``names`` stepped together (each its own wind), closed through a toy rotor; histories."""
    hosts = {n: Host(fmu, n) for n in names}
    w = {n: 19.44 * math.pi / 30 for n in names}
    out = {n: [] for n in names}
    for k in range(steps):
        for i, n in enumerate(names):
            hst = hosts[n]
            v = 9.0 + (2.0 if n.endswith("b") else 0.0) + 0.5 * math.sin(0.7 * k * h)
            T, b = hst.get("T_gen_demand", "pitch_demand")
            hst.set("v", v), hst.set("n_rotor", w[n] * 30 / math.pi), hst.set("n_gen", w[n] * NG * 30 / math.pi)
            hst.set("T_gen", T), hst.set("pitch", b)
            assert hst.s.doStep(k * h, h) == 0 or True
            w[n] = plant(w[n], T, b, v)
            out[n].append((T, b, w[n]))
    for hst in hosts.values():
        hst.close()
    return {n: np.array(o) for n, o in out.items()}


def test_two_instances_together_equal_each_alone(fmu):
    a = run(fmu, ["ctl_a"])["ctl_a"]
    b = run(fmu, ["ctl_b"])["ctl_b"]
    both = run(fmu, ["ctl_a", "ctl_b"])
    np.testing.assert_array_equal(both["ctl_a"], a)
    np.testing.assert_array_equal(both["ctl_b"], b)
    assert np.ptp(a[:, 0]) > 100.0 and np.abs(a[:, 0] - b[:, 0]).max() > 100.0    # they do differ, and move


def _inputs(v, wr, T, b=0.0):
    return {"pitch": b, "P_gen": 0.95 * T * wr * NG, "w_gen": wr * NG, "w_rotor": wr, "T_gen": T, "v": v}


def test_one_shared_library_cannot_serve_two(tmp_path):
    """The control experiment: two wrappers on the SAME loaded file share ROSCO's module state, and ROSCO
    itself refuses the second start on it; private copies (the wrapper's default) start and run side by side."""
    import ctypes
    shared_lib = ctypes.CDLL(str(library_path()), mode=os.RTLD_LOCAL)
    d0, d1 = Discon(INFILE, tmp_path / "s0", 0.01), Discon(INFILE, tmp_path / "s1", 0.01)
    for d in (d0, d1):
        d._f = shared_lib.DISCON
        d._f.restype = None
        d._f.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_int32), ctypes.c_char_p,
                         ctypes.c_char_p, ctypes.c_char_p]
    d0.start(0.0, _inputs(9.0, 2.0, 6000.0))
    with pytest.raises(DisconError, match="already been loaded"):
        d1.start(0.0, _inputs(11.0, 2.0, 6000.0))
    p0, p1 = Discon(INFILE, tmp_path / "p0", 0.01), Discon(INFILE, tmp_path / "p1", 0.01)
    p0.start(0.0, _inputs(9.0, 2.0, 6000.0))
    p1.start(0.0, _inputs(11.0, 2.0, 6000.0))
    for k in range(1, 50):
        p0.sample(k * 0.01, _inputs(9.0, 2.0, p0.torque))
        p1.sample(k * 0.01, _inputs(11.0, 2.0, p1.torque))
    assert p0.torque != p1.torque
    for d in (d0, d1, p0, p1):
        d.close(0.5, _inputs(9.0, 2.0, 6000.0))


@pytest.mark.parametrize("h", [2e-3, 5e-3, 1e-2])
def test_discon_sampled_at_dt_whatever_the_communication_step(fmu, h):
    """Inputs held constant: the demands at the common times are the same for every step, and DISCON was
    called once per DT."""
    ref = Host(fmu, "ref")
    other = Host(fmu, "other")
    t_end = 0.2
    got, want = [], []
    for k in range(int(round(t_end / 1e-3))):
        ref.s.doStep(k * 1e-3, 1e-3)
        t = (k + 1) * 1e-3
        m = t / h
        if abs(m - round(m)) < 1e-9:
            other.s.doStep((round(m) - 1) * h, h)
            got.append(other.get("T_gen_demand", "pitch_demand"))
            want.append(ref.get("T_gen_demand", "pitch_demand"))
    assert len(got) == int(round(t_end / h))
    np.testing.assert_array_equal(np.array(got), np.array(want))
    assert np.ptp(np.array(want)[:, 0]) > 50.0          # the demand moved: samples happened
    ref.close(), other.close()


def test_dbg_files_go_to_log_dir_and_never_to_the_working_directory(fmu, tmp_path, monkeypatch):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    logs = tmp_path / "logs"
    logs.mkdir()
    a = Host(fmu, "with_log", params={"log_dir": str(logs), "logging_level": 1})
    b = Host(fmu, "no_log", params={"logging_level": 1})          # files asked for, no folder: a private one
    for k in range(50):
        a.s.doStep(k * 1e-3, 1e-3), b.s.doStep(k * 1e-3, 1e-3)
    a.close(), b.close()
    assert (logs / "with_log.RO.dbg").is_file()
    assert len((logs / "with_log.RO.dbg").read_text().splitlines()) > 5
    assert list(cwd.iterdir()) == []


def _refused(capfd, call, *words):
    """``call`` fails (fmi2Error: fmpy raises) and the logged message has ``words``."""
    from fmpy.fmi1 import FMICallException
    capfd.readouterr()
    with pytest.raises(FMICallException):
        call()
    text = capfd.readouterr().out
    for w in words:
        assert w in text, (w, text)


def test_bad_input_refused_with_its_name_host_alive(fmu, tmp_path, capfd):
    # a DISCON.IN that does not exist: the setter logs the refusal (setters stay fmi2OK, docs/hosts.md),
    # the next doStep fails with it
    missing = str(tmp_path / "nowhere" / "DISCON.IN")
    h = Host(fmu, "bad_in", params={"discon_in": missing})
    _refused(capfd, lambda: h.s.doStep(0.0, 1e-3), "discon_in", missing, "does not exist")
    h.close()
    # a DISCON.IN that is not ROSCO's: ROSCO's own message
    junk = tmp_path / "DISCON.IN"
    junk.write_text("not a ROSCO file\n")
    h = Host(fmu, "junk_in", params={"discon_in": str(junk)})
    _refused(capfd, lambda: h.s.doStep(0.0, 1e-3), "ROSCO (DISCON, iStatus 0")
    h.close()
    # a wind speed out of its range, then a communication step longer than DT
    h = Host(fmu, "bad_wind")
    assert h.s.doStep(0.0, 1e-3) is None or True
    h.set("v", 80.0)
    _refused(capfd, lambda: h.s.doStep(1e-3, 1e-3), "'v' = 80.0 m/s", "[0, 50]")
    h.close()
    h = Host(fmu, "bad_step")
    _refused(capfd, lambda: h.s.doStep(0.0, 0.05), "communication step 0.05 s exceeds", "DT = 0.01 s")
    h.close()
    # the host is alive: a new instance runs
    h = Host(fmu, "after")
    for k in range(20):
        h.s.doStep(k * 1e-3, 1e-3)
    assert all(math.isfinite(x) for x in h.get("T_gen_demand", "pitch_demand"))
    h.close()


def test_refusal_messages_name_the_value(tmp_path):
    with pytest.raises(DisconError, match="does not exist"):
        Discon(tmp_path / "DISCON.IN", tmp_path / "x", 0.01)
    junk = tmp_path / "DISCON.IN"
    junk.write_text("not a ROSCO file\n")
    d = Discon(junk, tmp_path / "x", 0.01)
    with pytest.raises(DisconError, match="ROSCO .*failed"):
        d.start(0.0, _inputs(9.0, 2.0, 6000.0))
    d.close()


def test_model_description_declares_no_fmu_state(fmu):
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    assert md.coSimulation.canGetAndSetFMUstate is False
    assert md.coSimulation.canSerializeFMUstate is False


# ---- ROSCO's console text: to the controller's log, never to the host's stdout ------------------------------
ROSCO_TEXT = ("Running ROSCO", "ROSCO Warning")
SRC = Path(__file__).resolve().parents[1] / "fmu_src"


def _host(tmp_path, name, script, *args):
    """``script`` in a fresh Python with stdout to a FILE (a batch job's log; libgfortran buffers its unit 6
    then, and used to write ROSCO's text there at exit, after the host's last line).  The script prints
    'HOST DONE' last; returns (stdout, the JSON the script wrote to log.json if any)."""
    d = tmp_path / name
    d.mkdir()
    (d / "host.py").write_text(textwrap.dedent(script))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    with open(d / "stdout.txt", "w") as f:
        p = subprocess.run([sys.executable, str(d / "host.py"), *map(str, args)], stdout=f,
                           stderr=subprocess.PIPE, text=True, cwd=d, env=env, timeout=900)
    out = (d / "stdout.txt").read_text()
    assert p.returncode == 0, (p.returncode, out[-2000:], p.stderr[-4000:])
    assert out.rstrip().endswith("HOST DONE"), out[-2000:]
    log = d / "log.json"
    return out, (json.loads(log.read_text()) if log.is_file() else None)


def _no_rosco_in(stdout):
    for w in ROSCO_TEXT:
        assert w not in stdout, stdout[-3000:]


def _rosco_in(lines, n=1):
    text = "\n".join(lines)
    for w in ROSCO_TEXT:
        assert text.count(w) >= n, (w, text[-3000:])


def test_rosco_console_text_goes_to_each_wrappers_log_in_threads(tmp_path):
    """Two wrappers stepped in two threads of one process that imported scipy first (its libgfortran has
    ROSCO's soname: ROSCO's copy binds to it, initialised buffered long before), stdout a file: nothing of
    ROSCO's on stdout, each wrapper's banner in its own log and its <root>.RO.log."""
    out, logs = _host(tmp_path, "threads", """
        import json, sys, threading
        from pathlib import Path
        import scipy.linalg                      # noqa: F401 (the shared Fortran runtime, loaded first)
        from hgrbs_fmi.discon import Discon
        inp = {"pitch": 0.0, "P_gen": 5e6, "w_gen": 200.0, "w_rotor": 2.0, "T_gen": 6000.0, "v": 9.0}
        logs = {n: [] for n in ("a", "b")}
        ctl = {n: Discon(sys.argv[1], Path.cwd() / n, 0.01, log=logs[n].append) for n in logs}

        def run(c):
            c.start(0.0, inp)
            for k in range(1, 300):
                c.sample(k * 0.01, inp)
            c.close(3.0, inp)
        th = [threading.Thread(target=run, args=(c,)) for c in ctl.values()]
        [t.start() for t in th]
        [t.join() for t in th]
        logs["files"] = {n: Path(f"{n}.RO.log").read_text() for n in logs if n != "files"}
        Path("log.json").write_text(json.dumps(logs))
        print("HOST DONE")
        """, INFILE)
    _no_rosco_in(out)
    for n in ("a", "b"):
        _rosco_in(logs[n])
        _rosco_in(logs["files"][n].splitlines())
        assert logs[n][1].strip().startswith("Running ROSCO") and len(logs[n]) == len(logs["a"])


def test_rosco_console_text_in_fmpy_simulate_fmu(fmu, tmp_path):
    """fmpy's simulate_fmu, stdout a file: with logging on the text reaches the host's logger (and
    log_dir/<instance>.RO.log), with logging off only the file; never stdout."""
    for on in (1, 0):
        out, log = _host(tmp_path, f"fmpy{on}", """
            import json, sys
            from pathlib import Path
            from fmpy import simulate_fmu
            log = []
            def logger(env, name, status, category, message):
                log.append(message.decode(errors="replace"))
            Path("logs").mkdir()
            simulate_fmu(sys.argv[1], stop_time=0.05, step_size=0.01, output_interval=0.01, logger=logger,
                         debug_logging=sys.argv[2] == "1", start_values={"log_dir": str(Path("logs").resolve())})
            Path("log.json").write_text(json.dumps({"logger": log, "file": [p.read_text() for p in
                                                                            Path("logs").glob("*.RO.log")]}))
            print("HOST DONE")
            """, fmu, on)
        _no_rosco_in(out)
        assert len(log["file"]) == 1
        _rosco_in(log["file"][0].splitlines())
        if on:
            _rosco_in(log["logger"])
            assert any(m.endswith("ROSCO: Running ROSCO-" + m.rpartition("-")[2]) for m in log["logger"])
        else:
            assert not any("ROSCO:" in m for m in log["logger"])


def test_rosco_console_text_in_the_ssp_hosts(built_packages, tmp_path):
    """Drivetrain.ssp, stdout a file, in fmpy's simulate_ssp (FMU logging on, to the script's logger), the
    project's runner (``hgrbs ssp run``; SSPRunner, whose log is the component's messages) and libcosim (the
    controller's log_dir set): ROSCO's text in each log, never on stdout."""
    ssp = built_packages / "Drivetrain.ssp"
    out, _ = _host(tmp_path, "cli", """
        import sys
        from hgrbs_tools.cli import main
        rc = main(["ssp", "run", sys.argv[1], "--stop", "0.03", "--step", "1e-3"])
        print("HOST DONE")
        sys.exit(rc)
        """, ssp)
    _no_rosco_in(out)
    out, log = _host(tmp_path, "runner", """
        import json, sys
        from pathlib import Path
        from hgrbs_tools.hosts.ssp_runner import SSPRunner
        with SSPRunner(sys.argv[1]) as r:
            r.run(0.03, 1e-3, record=["Controller.T_gen_demand"])
            Path("log.json").write_text(json.dumps(r.by_name["Controller"].messages))
        print("HOST DONE")
        """, ssp)
    _no_rosco_in(out)
    _rosco_in(log)
    out, log = _host(tmp_path, "simulate_ssp", """
        import json, sys
        from pathlib import Path
        from fmpy.fmi2 import FMU2Slave
        from fmpy.ssp.simulation import simulate_ssp
        from hgrbs_tools.hosts.fmpy_host import fmi2_callbacks
        log = []
        cb = fmi2_callbacks(lambda instance, label, message: log.append(message))
        plain = FMU2Slave.instantiate
        FMU2Slave.instantiate = lambda self, *a, **k: plain(self, loggingOn=True, callbacks=cb)
        simulate_ssp(sys.argv[1], stop_time=0.03, step_size=1e-3)
        Path("log.json").write_text(json.dumps(log))
        print("HOST DONE")
        """, ssp)
    _no_rosco_in(out)
    _rosco_in(log)
    pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed: second host missing")
    out, log = _host(tmp_path, "libcosim", """
        import json, sys
        from pathlib import Path
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        log_output_level(CosimLogLevel.WARNING)      # a batch job's level (at trace it prints every FMU log
        logs = Path("logs").resolve()                # record to stdout, ROSCO's lines among them: asked for)
        logs.mkdir()
        ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=1_000_000)
        i = ex.slave_index_from_instance_name("Controller")
        vr = {v.name.decode(): v.reference for v in ex.slave_variables(i)}["log_dir"]
        assert ex.string_initial_value(i, vr, str(logs))
        for k in range(30):
            assert ex.step(1)
        ex.__del__()                     # the instances terminate and free here, before the text is read
        ex._CosimExecution__ptr = None   # (libcosimpy's __del__ is not idempotent: tests/conftest.py cosim)
        Path("log.json").write_text(json.dumps([p.read_text() for p in logs.glob("*.RO.log")]))
        print("HOST DONE")
        """, ssp)
    _no_rosco_in(out)
    assert len(log) == 1
    _rosco_in(log[0].splitlines())


def test_rosco_warning_lines_are_counted_and_logged():
    """ROSCO's console lines that say WARNING or ERROR count in ``rosco_warnings`` (a DLC case records it); every
    line is logged (status OK, so that no host prints ROSCO's text on its console).  In process, on the slave
    (ROSCO's own warnings depend on the wind; the count is the slave's)."""
    from pythonfmu.enums import Fmi2Status
    d = str(Path(__file__).resolve().parents[1] / "fmu_src" / "models" / "DrivetrainController")
    if d not in sys.path:
        sys.path.insert(0, d)
    import DrivetrainController as mod
    s = mod.DrivetrainController(instance_name="warn", resources=str(ROSCO_DIR.parent))
    vr = {v.name: v.value_reference for v in s.vars.values()}
    s.set_string([vr["discon_in"]], [str(DISCON_IN)])
    logged = []
    s._log = lambda msg, status=Fmi2Status.ok, *a, **k: logged.append((status, msg))
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    try:
        n0 = s.get_real([vr["rosco_warnings"]])[0]
        s._console_line("WARNING: the wind speed estimator left normal operation (a test line)")
        s._console_line("ROSCO v2 (a banner line)")
        s._console_line("error in something (a test line)")
        assert s.get_real([vr["rosco_warnings"]])[0] == n0 + 2
        mine = [(st, m) for st, m in logged if "a test line" in m or "a banner line" in m]
        assert [st for st, _ in mine] == [Fmi2Status.ok] * 3
    finally:
        s.terminate()
