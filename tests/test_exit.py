"""Tier 3: a user's script that runs the built FMU through fmpy and libcosim in one process ends normally.

The defect this guards (docs/hosts.md, "The abort at process exit"): pythonfmu 0.7's binary, at process
exit, decrements a counter inside a block it has already freed (its global ``shared_ptr<PyState>``, released
by exit()'s C++ destructors, then assigned by its ``__attribute__((destructor))`` from ``_dl_fini``).  The
process then aborted now and then with "corrupted double-linked list" (SIGABRT, exit code 134) after every
result had been written.  The C loader empties that pointer after each instantiation
(``release_pythonfmu_state`` in hgrbs_tools/build/native/loader.c).

Each run is a fresh Python process running ``SCRIPT``: one ``fmpy.simulate_fmu`` run of the built
``HelicalGearStage.fmu``, ``COPIES`` fmpy ``FMU2Slave`` instantiate/free cycles, each of a fresh extraction
(each a loaded copy of pythonfmu's binary, and each copy did the bad write at exit: more copies, more
chances that one hits a free chunk's link), one libcosim execution, then a normal exit.  ``RUNS`` runs,
``PARALLEL`` at a time.  Where glibc has its malloc debugging library (glibc >= 2.34) the runs use it
(``MALLOC_CHECK_=3``, tcache off): every free is checked, so a corrupted heap aborts more often.
Measured on the code before the fix (1be8073): this test failed with 6 of its 20 runs aborted (another
20 runs of the script: 4 aborted); after the fix 0 of 20.  About 3 s of CPU a run (60 s for the test;
wall time about half that on two idle cores, 167 s measured with the machine's 2 cores at load 7).
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

pytest.importorskip("fmpy", reason="fmpy is not installed: no FMU host")
pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed: second host missing")
pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMU cannot be built")

RUNS, PARALLEL = 20, 2
COPIES = 30               # fresh FMU2Slave instantiations a run: each copy of the binary did the bad write
TIMEOUT = 180.0            # s, one run (a run takes 2-5 s; more on a loaded machine)

SCRIPT = textwrap.dedent("""\
    import shutil, sys
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave
    fmu, copies = sys.argv[1], int(sys.argv[2])
    simulate_fmu(fmu, stop_time=1e-3, output_interval=1e-3)
    md = read_model_description(fmu)
    for k in range(copies):          # a fresh extraction each: one more loaded copy of pythonfmu's binary
        d = extract(fmu)
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"i{k}")
        s.instantiate()
        s.freeInstance()
        shutil.rmtree(d, ignore_errors=True)
    ex = CosimExecution.from_step_size(int(1e6))
    ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="stage"))
    assert ex.simulate_until(int(3e6))
    print("ok")
""")



def libc_malloc_debug() -> Path | None:
    """glibc's malloc debugging library next to the libc this process runs on, None if there is none."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return None
    for line in maps.splitlines():
        path = line.split()[-1] if line.split() else ""
        if Path(path).name.startswith("libc.so"):
            lib = Path(path).with_name("libc_malloc_debug.so.0")
            return lib if lib.exists() else None
    return None


@pytest.fixture(scope="module")
def fmu(built_packages):
    from hgrbs_tools.build.native import find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler: the FMU keeps pythonfmu's binary alone, whose exit corrupts the heap "
                    "(docs/hosts.md); the fix is in the C loader")
    return built_packages / "HelicalGearStage.fmu"


def test_fmpy_and_libcosim_in_one_process_exit_normally(fmu, tmp_path):
    script = tmp_path / "exit_script.py"
    script.write_text(SCRIPT)
    env = dict(os.environ)
    debug = libc_malloc_debug()
    if debug is not None:
        env.update(LD_PRELOAD=str(debug), MALLOC_CHECK_="3", GLIBC_TUNABLES="glibc.malloc.tcache_count=0")

    def run(i: int):
        work = tmp_path / f"run{i}"
        work.mkdir()
        p = subprocess.run([sys.executable, str(script), str(fmu), str(COPIES)], cwd=work, env=env, capture_output=True,
                           text=True, timeout=TIMEOUT)
        return i, p.returncode, p.stdout, p.stderr

    with ThreadPoolExecutor(max_workers=PARALLEL) as pool:
        results = list(pool.map(run, range(RUNS)))
    # libcosim writes its log (lines "[<date> ...") to stdout, after "ok" too: the script's line is looked for
    failed = [(i, rc, err.splitlines()[-3:]) for i, rc, out, err in results
              if rc != 0 or "ok" not in out.splitlines()]
    assert not failed, (f"{len(failed)} of {RUNS} runs did not exit normally "
                        f"(malloc checking {'on' if debug else 'off'}): {failed}")


LOGGER_SCRIPT = textwrap.dedent("""\
    import gc, shutil, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from hgrbs_tools.hosts.fmpy_host import GearStageInstance
    fmu = sys.argv[1]
    with GearStageInstance(fmu, instance_name="own") as g:    # its own callbacks through fmpy's logger proxy
        g.initialize({"n_in": 500.0})
        g.step(1e-3)
    del g
    gc.collect()                                             # its callbacks object is freed
    md = read_model_description(fmu)
    d = extract(fmu)
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="default")
    s.instantiate()                                          # fmpy's default callbacks: the proxy again
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([md.modelVariables[[v.name for v in md.modelVariables].index("n_in")].valueReference], [5000.0])
    s.exitInitializationMode()                               # the refused n_in is logged: a message
    s.freeInstance()
    shutil.rmtree(d, ignore_errors=True)
    print("ok")
""")


def test_a_freed_host_logger_never_crashes_a_later_fmu(fmu, tmp_path):
    """fmpy's logger proxy forwards to one process-wide target, the last callbacks given to it: a host's
    callbacks freed, the next message of an FMU on fmpy's default callbacks called freed memory (a segfault
    seen in the suite).  The project's hosts route through one permanent dispatcher (hgrbs_tools.hosts.fmpy_host),
    so a message after a freed host instance is printed, not a crash."""
    script = tmp_path / "logger_script.py"
    script.write_text(LOGGER_SCRIPT)
    p = subprocess.run([sys.executable, str(script), str(fmu)], cwd=tmp_path, capture_output=True, text=True,
                       timeout=TIMEOUT)
    assert p.returncode == 0 and "ok" in p.stdout.splitlines(), (p.returncode, p.stderr[-2000:])
    assert "n_in" in p.stdout                                 # the message reached fmpy's default logger
