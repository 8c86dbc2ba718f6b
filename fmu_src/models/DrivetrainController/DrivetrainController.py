"""pythonfmu slave: NREL's ROSCO controller (the compiled library of the ``rosco`` package) for the drivetrain
turbine.  Inputs the generator and rotor speeds, the hub wind speed, the measured pitch and generator torque;
outputs ROSCO's generator-torque and collective-pitch demands.  DISCON is called at the sample time ``DT``
(zero-order hold between samples) whatever the communication step, each instance with its own copy of the
library (ROSCO keeps its state in Fortran module variables: hgrbs_fmi.discon).  ROSCO's state cannot be
saved or restored through DISCON: the model description says canGetAndSetFMUstate="false"."""
import math
import tempfile
from pathlib import Path

import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs_fmi.slave import Slave, SlaveError  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402
from hgrbs_fmi.variables import Var  # noqa: E402
from hgrbs.units import RPM  # noqa: E402

SAMPLE_EPS = 1e-9          # relative to DT: a sample instant within this of a step's end belongs to the next step

VARIABLES = committed_order("DrivetrainController", [
    Var("n_gen", "input", "continuous", "Real", 2000.0, "rpm", 0.0, 6000.0,
        "Generator speed (the gear stage's n_out)"),
    Var("n_rotor", "input", "continuous", "Real", 20.0, "rpm", 0.0, 60.0, "Rotor speed"),
    Var("v", "input", "continuous", "Real", 10.0, "m/s", 0.0, 50.0,
        "Hub-height wind speed (ROSCO's HorWindV: it initialises the wind-speed estimator)"),
    Var("pitch", "input", "continuous", "Real", 0.0, "rad", -0.5, 1.6, "Measured collective blade pitch"),
    Var("T_gen", "input", "continuous", "Real", 0.0, "N.m", -1e6, 1e6,
        "Measured generator torque (the generator's air-gap torque)"),
    Var("T_gen_demand", "output", "continuous", "Real", None, "N.m",
        description="Generator torque demand of ROSCO (avrSWAP record 47), held between samples"),
    Var("pitch_demand", "output", "continuous", "Real", None, "rad",
        description="Collective pitch demand of ROSCO (avrSWAP record 45), held between samples"),
    Var("rosco_warnings", "output", "discrete", "Real", None, "1",
        description="Lines of ROSCO's console text since the start that say WARNING or ERROR (its start's "
                    "input-file warnings, the wind-speed estimator leaving normal operation); each is in the log "
                    "too. A Real: the count hosts and the DLC records read with the other outputs"),
    Var("DT", "parameter", "fixed", "Real", 0.01, "s", 1e-4, 1.0,
        "Sample time of ROSCO (DISCON.IN holds none: ROSCO discretises its filters at the caller's record 3). "
        "A communication step must not exceed it"),
    Var("gen_eff", "parameter", "fixed", "Real", 0.95, "1", 0.01, 1.0,
        "Generator efficiency: the measured electrical power handed to ROSCO is gen_eff T_gen omega_gen"),
    Var("discon_in", "parameter", "fixed", "String", "",
        description="Path of ROSCO's DISCON.IN ('' = the one this FMU ships, resources/rosco/DISCON.IN, tuned "
                    "by rosco.toolbox for the hgrbs reference turbine); its rotor table path is relative to it"),
    Var("logging_level", "parameter", "fixed", "Integer", -1, None, -1, 3,
        "ROSCO's LoggingLevel: -1 as DISCON.IN says (0 in the shipped one), 0 no files, 1 <name>.RO.dbg, "
        "2 also .dbg2 (local variables), 3 also .dbg3 (the avrSWAP array); files go to log_dir"),
    Var("log_dir", "parameter", "fixed", "String", "",
        description="An existing folder for ROSCO's own files (<instance name>.RO.dbg when DISCON.IN's "
                    "LoggingLevel > 0; <instance name>.RO.log, ROSCO's console text, which also goes to the FMU's "
                    "logger); '' = a private temporary folder removed when the instance terminates"),
])


from pythonfmu.enums import Fmi2Status  # noqa: E402


class DrivetrainController(Slave):
    description = ("NREL ROSCO (rosco package's compiled DISCON) for the hgrbs reference turbine: generator "
                   "torque and collective pitch demands from the measured speeds, wind and pitch")
    VARIABLES = VARIABLES
    _status_error = Fmi2Status.error
    PLAIN_REAL_CHECK = True       # check_value below handles the String parameters only

    def setup(self):
        self._ctl = None
        self._tmp = None
        self._next = 1
        self._t0 = 0.0

    # ---- values ----------------------------------------------------------------------------------------
    def check_value(self, i, value):
        v = self._table[i]
        if v.type != "String":
            return super().check_value(i, value)
        if v.causality != "parameter":
            raise ValueError(f"variable '{v.name}' cannot be set")
        s = "" if value is None else str(value)
        if v.name == "discon_in" and s and not Path(s).is_file():
            raise ValueError(f"parameter 'discon_in' = {s!r}: DISCON.IN does not exist; allowed: an existing "
                             "file, or '' for the FMU's own")
        if v.name == "log_dir" and s and not Path(s).is_dir():
            raise ValueError(f"parameter 'log_dir' = {s!r} is not an existing folder; allowed: an existing "
                             "folder, or '' for a private temporary one")
        return s

    def _inputs(self):
        g = self.value
        w_gen = g("n_gen") * RPM
        T = g("T_gen")
        return {"w_gen": w_gen, "w_rotor": g("n_rotor") * RPM, "v": g("v"), "pitch": g("pitch"), "T_gen": T,
                "P_gen": g("gen_eff") * T * w_gen}

    def _write(self):
        self._values[self.vr("T_gen_demand")] = self._ctl.torque
        self._values[self.vr("pitch_demand")] = self._ctl.pitch

    # ---- life cycle ---------------------------------------------------------------------------------------
    def initialize(self):
        from hgrbs_fmi.discon import Discon, DisconError
        infile = self.value("discon_in") or str(Path(self.resources) / "rosco" / "DISCON.IN")
        if not Path(infile).is_file():
            raise SlaveError(f"DISCON.IN '{infile}' does not exist (parameter 'discon_in')")
        log_dir = self.value("log_dir")
        if not log_dir:
            self._tmp = tempfile.mkdtemp(prefix="hgrbs_rosco_log_")
            log_dir = self._tmp
        name = "".join(c if c.isalnum() or c in "-_" else "_" for c in (self.instance_name or "controller"))
        level = self.value("logging_level")
        if level >= 0:                       # a copy of DISCON.IN with that LoggingLevel, its table path absolute
            infile = self._with_logging(Path(infile), level)
        try:
            # ROSCO's console text (banner, warnings): to <log_dir>/<name>.RO.log and this FMU's logger, never
            # to the host's stdout
            self._values[self.vr("rosco_warnings")] = 0.0
            self._ctl = Discon(infile, Path(log_dir) / name, self.value("DT"), log=self._console_line)
            self._t0 = self._t
            self._next = 1
            self._ctl.start(self._t, self._inputs())
        except DisconError as exc:
            self._release()
            raise SlaveError(str(exc)) from None
        # the start's sample is ROSCO's first: like every sample in [t, t + h) it reaches the outputs at the
        # end of the step, so the outputs keep the bumpless values of initialization mode until then (and a
        # host that reads nothing after exitInitializationMode, libcosim, sees what one that does sees)

    def _console_line(self, line: str) -> None:
        """One line of ROSCO's console text: to the FMU's log (status OK: a host that prints its FMUs' warnings
        on its console would print ROSCO's there, which this FMU keeps off the host's stdout), and counted in
        ``rosco_warnings`` when it says WARNING or ERROR."""
        up = line.upper()
        if "WARNING" in up or "ERROR" in up:
            self._values[self.vr("rosco_warnings")] += 1.0
        self._log(f"ROSCO: {line}", Fmi2Status.ok)

    def changed(self, i):
        """Before ROSCO's first sample the demands are the measurements (bumpless): the generator keeps its
        torque and the pitch stays where it is while a host settles the initial values."""
        if self._ctl is None and self._table[i].name in ("T_gen", "pitch"):
            self._values[self.vr("T_gen_demand")] = self.value("T_gen")
            self._values[self.vr("pitch_demand")] = self.value("pitch")

    def _with_logging(self, infile: Path, level: int) -> str:
        import re
        if self._tmp is None:
            self._tmp = tempfile.mkdtemp(prefix="hgrbs_rosco_log_")
        text = infile.read_text()
        text, n = re.subn(r"(?m)^\s*-?\d+(\s+!\s*LoggingLevel\b)", f"{level}\\1", text, count=1)
        if n != 1:
            raise SlaveError(f"DISCON.IN '{infile}' has no LoggingLevel line (parameter 'logging_level' = {level})")

        def absolute(m):
            p = Path(m.group(1))
            return f'"{p if p.is_absolute() else (infile.parent / p).resolve()}"{m.group(2)}'
        text = re.sub(r'(?m)^\s*"([^"]*)"(\s+!\s*PerfFileName\b)', absolute, text, count=1)
        out = Path(self._tmp) / "DISCON.IN"
        out.write_text(text)
        return str(out)

    def advance(self, t, dt):
        from hgrbs_fmi.discon import DisconError
        DT = self.value("DT")
        if dt > DT * (1.0 + SAMPLE_EPS):
            raise SlaveError(f"communication step {dt!r} s exceeds ROSCO's sample time DT = {DT!r} s: the "
                             "controller would run several samples on one measurement; allowed: a step <= DT")
        inp = self._inputs()
        end = t + dt
        try:
            while True:
                tk = self._t0 + self._next * DT
                if tk >= end - SAMPLE_EPS * DT:
                    break
                self._ctl.sample(tk, inp)
                self._next += 1
        except DisconError as exc:
            raise SlaveError(str(exc)) from None
        out = (self._ctl.torque, self._ctl.pitch)
        if not all(math.isfinite(x) for x in out):
            raise SlaveError(f"ROSCO returned a non-finite demand (torque {out[0]!r} N.m, pitch {out[1]!r} rad) "
                             f"at t = {t:.9g} s")
        self._write()

    def _release(self):
        ctl, self._ctl = self._ctl, None
        if ctl is not None:
            try:
                ctl.close(self._t, self._inputs())
            except Exception:
                pass
        if self._tmp is not None:
            import shutil
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def terminate(self):
        self._release()

    def __del__(self):
        try:
            self._release()
        except Exception:
            pass

    # ---- no FMU state: ROSCO's Fortran module state is not reachable through DISCON ----------------------
    def _get_fmu_state(self):
        self._log("getFMUstate: DrivetrainController cannot save ROSCO's state (Fortran module variables of "
                   "the DISCON library); canGetAndSetFMUstate is false", self._status_error)
        return {"format": "invalid"}

    def _set_fmu_state(self, state):
        self._log("setFMUstate: DrivetrainController cannot restore ROSCO's state; canGetAndSetFMUstate is false",
                  self._status_error)
