"""IEC 61400-1 design load cases of the turbine around the gear stage on dask.distributed (``hgrbs dlc``).

- **DLC 1.2** (power production, normal turbulence model, fatigue): wind-speed bins of 2 m/s from cut-in to
  cut-out (bin centres 4, 6, ..., 24 m/s for the turbine's 3-25 m/s), ``seeds`` turbulence seeds each (1..N),
  each case ``record`` s recorded after a start-up transient of ``transient`` s that is discarded.
- **EOG at rated** (extreme): the IEC 61400-1 (ed. 4, 6.3.3.2) extreme operating gust at the rated wind speed
  on a steady wind, V_gust = min(1.35 (V_e1 - V_hub), 3.3 sigma_1 / (1 + 0.1 D / Lambda_1)), T = 10.5 s.
  Why the EOG and not DLC 1.3 (extreme turbulence): it is deterministic, so one case is the load case (an
  ETM extreme needs the seeds of every bin to mean anything), and at rated wind it hits the stage where the
  controller switches from torque to pitch control, the drivetrain's largest torque transient of normal
  operation.  It is an extreme case, not a fatigue one: it lives in the netCDF group ``extreme`` so that
  ``hgrbs life`` (which reads the root group) never counts it as fatigue.

Each case runs ``build/DrivetrainRotorCut.ssp`` (the turbine cut across the rotor's inertia, every part at a 10 ms
communication step; ``--ssp build/Drivetrain.ssp`` runs the reference five-FMU system
at 1 ms, which it equals: docs/dlc.md) through the project's SSP runner (``SSPRunner``, the package's own step
unless ``step`` is given) with its system-level start values (``hgrbs_tools.systems.ssp.turbine_case_values``),
in memory.  Inside the worker the whole record is reduced: mean, std, min, max of every turbine and stage channel
after the transient, the stage's interval statistics over the record (the FMU's per-interval maxima, minima
and rms combined), the stage's online damage sums over the record (the FMU integrates them at every internal
step), and the histories ``hgrbs life`` needs (docs/life.md's contract), sampled every ``dt_out`` s.

Resumable as ``sweep.py``: every finished case is written at once to ``<file>.parts/<case>.nc``; the one
netCDF is assembled from the file's finished cases and the parts (then the parts are removed).  A rerun with
the same file and settings skips every finished case; a failed case is recorded (status -1, its error text),
reported, retried by the next run, and the others go on.
"""
from __future__ import annotations

import hashlib
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hgrbs.params import ParameterError
from hgrbs.turbine.iec61400 import DLC12_SEEDS, EOG_T, RECORD, eog_magnitude
from hgrbs_tools.common.paths import ROOT

FORMAT_VERSION = 1
DEFAULT_SSP = ROOT / "build" / "DrivetrainRotorCut.ssp"     # the fast cut (issue 23); the reference is
REFERENCE_SSP = ROOT / "build" / "Drivetrain.ssp"          # the five FMUs cut at the shaft, at 1 ms
EXTREME_GROUP = "extreme"          # the netCDF group of the extreme cases (hgrbs life reads the root only)

DEFAULT_BINS = (6.0, 10.0, 14.0, 20.0)     # region 2, below rated, above rated, high wind
FULL_SEEDS = DLC12_SEEDS                   # IEC 61400-1 7.5.3: at least six 10-min seeds per bin (DLC 1.2)
FULL_RECORD = RECORD                       # [s] IEC's 10-minute record
DEFAULT_RECORD = 60.0                      # [s] the laptop default (--record; --full: 600 s)
DEFAULT_TRANSIENT = 30.0                   # [s] start-up transient discarded (below: why)
"""The turbine starts near its steady state at the mean wind (turbine_case_values), so what is left to
settle is ROSCO's filters and wind-speed estimator (seconds), the 5 Hz drivetrain mode (decays in < 1 s) and
the rotor's speed against the turbulent wind's first seconds (the rotor's time constant ~10 s at rated):
30 s is three of those, and the usual 30-60 s of OpenFAST DLC practice."""
DEFAULT_DT_OUT = 0.002                     # [s] history interval: hgrbs life within 0.5 % of the online damage
                                           # even on short records (docs/dlc.md, tests/test_dlc.py)
STEP = 1e-3                                # [s] communication step of a package that states none

# the stage's channels (FMU output names without the component: the names docs/life.md's contract uses)
STAGE = "GearStage"


def _life_channels() -> tuple[str, ...]:
    from hgrbs.life import required_channels
    return tuple(required_channels())


STAGE_SUMMARY = ("n_in", "n_out", "mesh.F", "mesh.delta", "mesh.DTE", "shaft1.T", "shaft2.T",
                 *(f"bearing{j}.F_{c}" for j in range(1, 5) for c in ("x", "y", "z", "r")),
                 *(f"bearing{j}.{c}" for j in range(1, 5) for c in "xyz"),
                 *(f"gear{k}.{c}" for k in (1, 2) for c in "xyz"))
STAGE_HISTORY_EXTRA = ("n_in", "shaft1.T", "shaft2.T")      # the speed (revolutions) and the DELs' torques
# with the rotor side in the stage (rotor.inside = 1): the rotor's speed and the low-speed shaft's torque and
# twist are the stage's (the rotor's T_shaft is not offered there)
STAGE_ROTOR_SIDE = ("n_rotor", "lss.T", "lss.twist")


def _interval_statistics() -> tuple[tuple[str, str, str], ...]:
    """(name, unit, how it combines over the record) of the stage's interval statistics: the FMU's maxima,
    minima and rms over each 1 ms interval (at every internal step) combine to the record's maximum, minimum
    and rms (equal intervals).  The point values (F_r at the communication point, n_loaded) are not interval
    statistics: F_r is among the summary channels, n_loaded (Integer) is not recorded by the runner."""
    from hgrbs.statistics import STATISTICS
    out = []
    for s in STATISTICS:
        for suffix, how in (("_max", "max"), ("_min", "min"), ("_rms", "rms")):
            if s.name.endswith(suffix) and s.type == "Real":
                out.append((s.name, s.unit, how))
    return tuple(out)


def _online_damage() -> tuple[str, ...]:
    from hgrbs.life_online import LIFE_OUTPUTS
    return tuple(o.name for o in LIFE_OUTPUTS if o.type == "Real" and o.since_start)


# ---- the turbine and IEC 61400-1 --------------------------------------------------------------------------
def turbine():
    from hgrbs_tools.turbine.definition import read_turbine
    return read_turbine()


def rated_wind_speed() -> float:
    from hgrbs_tools.turbine.definition import rated_wind_speed as rws
    return round(rws(turbine()), 2)


def full_bins() -> list[float]:
    """Bin centres of 2 m/s bins from cut-in to cut-out (3-25 m/s: 4, 6, ..., 24)."""
    t = turbine()
    lo, hi = float(t["cut_in"]), float(t["cut_out"])
    n = int(math.floor((hi - lo) / 2.0 + 1e-9))
    return [lo + 1.0 + 2.0 * k for k in range(n)]


def eog_gust(v_hub: float, t: dict | None = None) -> float:
    """IEC 61400-1's extreme operating gust magnitude [m/s] at hub height for the turbine (``iec61400.eog_magnitude``
    with its V_ref, I_ref, rotor diameter and hub height)."""
    t = t or turbine()
    return eog_magnitude(v_hub, float(t["v_ref"]), float(t["i_ref"]), 2.0 * float(t["rotor_radius"]),
                         float(t["hub_height"]))


# ---- the cases --------------------------------------------------------------------------------------------
@dataclass
class DLCCase:
    """One load case: name, DLC ('1.2' or 'EOG'), hub wind speed, seed, the Wind overrides, and its weight
    inside its wind-speed bin (seeds: equal).  ``extra``: further system-level overrides of this case only
    (name -> (value, unit, kind)), applied after the turbine's start values."""
    name: str
    dlc: str
    wind_speed: float
    seed: int = 1
    i_ref: float = 0.16
    gust_V: float = 0.0
    gust_t0: float = 0.0
    weight: float = 1.0
    extra: dict = field(default_factory=dict)

    @property
    def extreme(self) -> bool:
        return self.dlc != "1.2"


@dataclass
class DLCSpec:
    bins: list = field(default_factory=lambda: list(DEFAULT_BINS))   # DLC 1.2 wind bins [m/s]
    seeds: int = 1                                                    # seeds 1..N per bin
    record: float = DEFAULT_RECORD                                    # [s] recorded after the transient
    transient: float = DEFAULT_TRANSIENT                              # [s] discarded
    dt_out: float | None = None                                       # [s] history interval (default below)
    extreme: bool = True                                              # the EOG at rated
    i_ref: float | None = None                                        # default: the turbine class's
    ssp: Path = DEFAULT_SSP
    step: float | None = None                                         # default: the package's own step
    discon: Path | None = None                                        # another DISCON.IN (default: the FMU's)

    def __post_init__(self):
        t = turbine()
        self.ssp = Path(self.ssp)
        if self.step is None:
            from hgrbs_tools.hosts.ssp_runner import package_step
            if not self.ssp.is_file():
                raise FileNotFoundError(f"{self.ssp}: no such SSP package (build it: python build_fmu.py)")
            self.step = package_step(self.ssp) or STEP
        if self.dt_out is None:          # DEFAULT_DT_OUT, or every step of a package whose step is longer
            self.dt_out = max(DEFAULT_DT_OUT, self.step)
        if self.discon is not None:
            self.discon = Path(self.discon).resolve()
            if not self.discon.is_file():
                raise ParameterError("--discon", str(self.discon), "an existing DISCON.IN file (its rotor table "
                                     "path relative to it)", reason="no such file")
        lo, hi = float(t["cut_in"]), float(t["cut_out"])
        self.bins = [float(v) for v in self.bins]
        if not self.bins:
            raise ParameterError("--bins", self.bins, "one or more wind speeds", reason="empty")
        for v in self.bins:
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ParameterError("--bins", v, f"wind speeds in cut-in .. cut-out [{lo:g}, {hi:g}] m/s "
                                     "(DLC 1.2 is power production)", reason="outside the operating range")
        if len(set(self.bins)) != len(self.bins):
            raise ParameterError("--bins", self.bins, "distinct wind speeds", reason="a list with repeats")
        if int(self.seeds) != self.seeds or self.seeds < 1:
            raise ParameterError("--seeds", self.seeds, "an integer >= 1 (seeds 1..N per bin)")
        self.seeds = int(self.seeds)
        if not (math.isfinite(self.step) and 0 < self.step <= 0.01):
            raise ParameterError("step", self.step, "(0, 0.01] s")
        for name, lo_, hi_ in (("--transient", 0.0, 3600.0), ("--record", 10 * self.step, 7200.0)):
            v = getattr(self, name[2:])
            if not (math.isfinite(v) and lo_ <= v <= hi_):
                raise ParameterError(name, v, f"[{lo_:g}, {hi_:g}] s")
        k = self.dt_out / self.step
        if not (math.isfinite(k) and abs(k - round(k)) < 1e-9 and round(k) >= 1):
            raise ParameterError("--dt-out", self.dt_out, f"a whole multiple of the {self.step:g} s step")
        if abs(self.record / self.dt_out - round(self.record / self.dt_out)) > 1e-9 * self.record / self.dt_out:
            raise ParameterError("--record", self.record, f"a whole multiple of --dt-out {self.dt_out:g} s")
        for name in ("transient", "record"):
            v = getattr(self, name) / self.step
            if abs(v - round(v)) > 1e-6:
                raise ParameterError(f"--{name}", getattr(self, name), f"a whole number of {self.step:g} s steps")
        if self.i_ref is None:
            self.i_ref = float(t["i_ref"])
        if not (0.0 <= self.i_ref <= 0.5):
            raise ParameterError("--i-ref", self.i_ref, "[0, 0.5]")
        self.ssp = Path(self.ssp)

    @property
    def t_end(self) -> float:
        return self.transient + self.record

    @property
    def decimation(self) -> int:
        return int(round(self.dt_out / self.step))

    def t_turb(self) -> float:
        """The turbulence series covers the whole run (pyconturb's series is periodic: no repetition inside
        a case), at least the Wind FMU's 660 s default."""
        return max(660.0, math.ceil(self.t_end / 60.0) * 60.0)

    def gust_t0(self) -> float:
        """The gust starts 10 s into the record (earlier in a record too short for 10 s + the gust)."""
        return self.transient + max(0.0, min(10.0, (self.record - EOG_T) / 2.0))

    def cases(self) -> list[DLCCase]:
        out = [DLCCase(f"dlc1.2_v{v:05.2f}_s{s}", "1.2", v, s, self.i_ref)
               for v in self.bins for s in range(1, self.seeds + 1)]
        if self.extreme:
            vr = rated_wind_speed()
            out.append(DLCCase(f"eog_v{vr:05.2f}", "EOG", vr, 1, 0.0, round(eog_gust(vr), 3), self.gust_t0()))
        return out

    def settings(self) -> dict:
        """What makes two runs' cases comparable (attributes of the file, checked on resume)."""
        return {"record": self.record, "transient": self.transient, "dt_out": self.dt_out, "step": self.step,
                "i_ref": self.i_ref, "ssp": self.ssp.name, "ssp_sha1": _sha1(self.ssp),
                "discon": "" if self.discon is None else str(self.discon),
                "discon_sha1": "" if self.discon is None else _sha1(self.discon),
                "dlc_format_version": FORMAT_VERSION}


def _sha1(path: Path) -> str:
    if not Path(path).is_file():
        raise FileNotFoundError(f"{path}: no such SSP package (build it: python build_fmu.py)")
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:16]


def case_values(case: DLCCase, spec: DLCSpec) -> dict:
    """System-level overrides of one case: the turbine's start values at the case's mean wind (the lead's
    ``systems.turbine_case_values``), then the case's own ``extra``."""
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = dict(turbine_case_values(case.wind_speed, seed=case.seed, i_ref=case.i_ref, gust_V=case.gust_V,
                                    gust_t0=case.gust_t0, T_turb=spec.t_turb()))
    if case.gust_V:
        vals["Wind.gust_T"] = (EOG_T, "s", "Real")
    if spec.discon is not None:                       # the controller FMU's String parameter
        vals["Controller.discon_in"] = (str(spec.discon), "", "String")
    vals.update(case.extra)
    return vals


# ---- channels -----------------------------------------------------------------------------------------
def system_channels(ssp: Path) -> dict:
    """The channels of the system (read from the package without running it): ``turbine`` (every Real output
    of the components other than the stage, Component.name), ``stage`` (summary), ``history`` (the stage's
    life channels, its speed and shaft torques, and the turbine's), ``interval``, ``damage`` (online)."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    with SSPRunner(ssp) as r:
        turb = [f"{c.name}.{n}" for c in r.components if c.name != STAGE
                for n, (kind, _) in c.connectors.items() if kind == "output"
                and c.variables[n].type == "Real"]
        units = {f"{c.name}.{n}": (_unit(v)) for c in r.components for n, v in c.variables.items()}
        if STAGE not in r.by_name:
            raise ParameterError("--ssp", str(ssp), f"a system with a component {STAGE!r}", reason="no gear stage")
        stage_vars = r.by_name[STAGE].variables
        bound = r.values.get(STAGE, {}).get("rotor.inside")
        inside = bound is not None and int(bound[0]) == 1
    rotor_side = list(STAGE_ROTOR_SIDE) if inside else []
    missing = [n for n in (*_life_channels(), *STAGE_SUMMARY, *(s for s, _, _ in _interval_statistics()),
                           *_online_damage()) if n not in stage_vars]
    if missing:
        raise ParameterError("--ssp", str(ssp), "a stage with the outputs " + ", ".join(missing),
                             reason="missing outputs")
    history = list(dict.fromkeys((*_life_channels(), *STAGE_HISTORY_EXTRA, *rotor_side)))
    return {"turbine": turb, "stage": list(STAGE_SUMMARY) + rotor_side, "history": history + turb,
            "interval": [s for s, _, _ in _interval_statistics()], "damage": list(_online_damage()),
            "units": {**{n: units[n] for n in turb},
                      **{n: units[f"{STAGE}.{n}"] for n in (*STAGE_SUMMARY, *history, *_online_damage(),
                                                             *(s for s, _, _ in _interval_statistics()))}}}


def _unit(v) -> str:
    from hgrbs_tools.hosts.ssp_runner import _fmu_unit
    return _fmu_unit(v) or "1"


def _full(name: str) -> str:
    """Component.variable of a channel name (stage channels carry no component)."""
    return name if name.partition(".")[0] in ("Wind", "Rotor", "Generator", "Controller") else f"{STAGE}.{name}"


# ---- one case (runs in a worker) -------------------------------------------------------------------------
def run_case(case: DLCCase, spec: DLCSpec, channels: dict, values: dict | None = None) -> dict:
    """Run one case through the SSP runner and reduce it; returns plain data (pickles to any worker).
    ``values``: the case's overrides (default ``case_values``; the client computes them, so that a worker
    does not load rosco.toolbox for the start values).  Raises on a failure (the client records it)."""
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    t0 = time.perf_counter()
    values = case_values(case, spec) if values is None else values
    summary = channels["turbine"] + channels["stage"]
    record = list(dict.fromkeys([*(_full(n) for n in summary), *(_full(n) for n in channels["history"]),
                                 *(_full(n) for n in channels["interval"]),
                                 *(_full(n) for n in channels["damage"])]))
    with SSPRunner(spec.ssp, values=values) as r:          # the case's values in memory, no .ssv file
        t_load = time.perf_counter()
        t, res = r.run(spec.t_end, spec.step, record=record)
        timing, timing_io = dict(r.timing), dict(r.timing_io)
    wall_run = time.perf_counter() - t_load
    i0 = int(round(spec.transient / spec.step))          # the sample at the end of the transient
    win = slice(i0, None)                                 # [transient, t_end]: the record's points
    after = slice(i0 + 1, None)                           # the intervals (transient, t_end]
    stats = np.empty((4, len(summary)))
    for j, n in enumerate(summary):
        x = res[_full(n)][win]
        stats[:, j] = (x.mean(), x.std(), x.min(), x.max())
    interval = []
    for name, _, how in _interval_statistics():
        x = res[_full(name)][after]
        interval.append(x.max() if how == "max" else x.min() if how == "min" else math.sqrt(np.mean(x * x)))
    damage = [float(res[_full(n)][-1] - res[_full(n)][i0]) for n in channels["damage"]]
    k = spec.decimation
    hist = {n: res[_full(n)][i0::k].astype(np.float32) for n in channels["history"]}
    values_text = ", ".join(f"{n} = {v[0]!s}" if isinstance(v[0], str) else f"{n} = {v[0]:.10g} {v[1]}"
                            for n, v in sorted(values.items()))
    for n, x in hist.items():
        if not np.all(np.isfinite(x)):
            raise FloatingPointError(f"channel {n} is not finite in the record")
    return {"stats": stats, "interval": np.array(interval), "damage": np.array(damage), "hist": hist,
            "wall": time.perf_counter() - t0, "wall_run": wall_run, "values": values_text, "timing": timing,
            "timing_io": timing_io}


# ---- the dataset -------------------------------------------------------------------------------------------
def _case_dataset(case: DLCCase, spec: DLCSpec, channels: dict, result: dict | None, error: str = ""):
    """One case as a dataset with a 'case' dimension of length 1 (the part file, and a row of the file)."""
    import xarray as xr
    summary = channels["turbine"] + channels["stage"]
    nt = int(round(spec.record / spec.dt_out)) + 1
    time_ = spec.transient + spec.dt_out * np.arange(nt)
    ok = result is not None
    nan = np.nan

    def row(x, shape):
        return np.asarray(x, float).reshape((1,) + shape) if ok else np.full((1,) + shape, nan)
    st = result["stats"] if ok else None
    data = {
        "mean": (("case", "channel"), row(st[0] if ok else 0, (len(summary),))),
        "std": (("case", "channel"), row(st[1] if ok else 0, (len(summary),))),
        "min": (("case", "channel"), row(st[2] if ok else 0, (len(summary),))),
        "max": (("case", "channel"), row(st[3] if ok else 0, (len(summary),))),
        "interval_statistics": (("case", "statistic"),
                                row(result["interval"] if ok else 0, (len(channels["interval"]),))),
        "online_damage": (("case", "damage"), row(result["damage"] if ok else 0, (len(channels["damage"]),))),
        "wind_speed": (("case",), [case.wind_speed]),
        "seed": (("case",), [case.seed]),
        "weight": (("case",), [case.weight]),
        "case_name": (("case",), [case.name]),
        "dlc": (("case",), [case.dlc]),
        "i_ref": (("case",), [case.i_ref]),
        "gust_V": (("case",), [case.gust_V]),
        "gust_t0": (("case",), [case.gust_t0]),
        "status": (("case",), np.array([1 if ok else -1], np.int8)),
        "error": (("case",), [error]),
        "wall_time": (("case",), [result["wall"] if ok else nan]),
        "realtime_factor": (("case",), [spec.t_end / result["wall_run"] if ok else nan]),
        "values": (("case",), [result["values"] if ok else ""]),
    }
    for n in channels["history"]:
        x = result["hist"][n].reshape(1, -1) if ok else np.full((1, nt), nan, np.float32)
        if x.shape[1] != nt:
            raise ValueError(f"history {n}: {x.shape[1]} samples, expected {nt}")
        data[n] = (("case", "time"), x.astype(np.float32), {"units": channels["units"][n]})
    ds = xr.Dataset(data, coords={"case": [case.name], "time": time_, "channel": summary,
                                  "statistic": channels["interval"], "damage": channels["damage"]})
    return ds


def _describe(ds, spec: DLCSpec, channels: dict, extreme: bool):
    from hgrbs import Parameters
    ds["time"].attrs.update(units="s", long_name="time since the start of the run (the record: after the "
                            f"{spec.transient:g} s transient), every {spec.dt_out:g} s")
    summary = channels["turbine"] + channels["stage"]
    ds["channel"].attrs["units"] = ",".join(channels["units"][n] for n in summary)
    for v in ("mean", "std", "min", "max"):
        ds[v].attrs.update(long_name=f"{v} of each channel over the record at every {spec.step:g} s "
                           "communication point (units: the channel coordinate's 'units', in its order)")
    how = {n: h for n, _, h in _interval_statistics()}
    ds["interval_statistics"].attrs.update(
        long_name="the stage's interval statistics (at every internal step) combined over the record: "
                  "_max the largest, _min the smallest, _rms the rms over all intervals",
        units=",".join(u for _, u, _ in _interval_statistics()),
        combine=",".join(how[n] for n in channels["interval"]))
    ds["online_damage"].attrs.update(long_name="the stage's online sums over the record (the FMU's "
                                     "bearingJ.damage, damage_balls, gearK.damage_F/H, the per-engagement "
                                     "gearK.damage_F/H_peaks, mesh.engagements and mesh.coarse_steps at the "
                                     "record's end minus at its start): integrated at every internal step",
                                     units="1")
    ds["wind_speed"].attrs.update(units="m/s", long_name="mean hub-height wind speed of the case")
    ds["weight"].attrs.update(long_name="relative weight within its wind-speed bin (seeds: equal)")
    ds["status"].attrs.update(long_name="1 done, -1 failed")
    ds["wall_time"].attrs.update(units="s", long_name="wall time of the case in its worker (load + run + reduce)")
    ds["realtime_factor"].attrs.update(units="1", long_name="simulated time / wall time of the runner's run "
                                       "(start, transient and record; on the machine as loaded then)")
    ds["values"].attrs.update(long_name="the case's system-level overrides (the extra .ssv)")
    ds["gust_V"].attrs.update(units="m/s")
    ds["gust_t0"].attrs.update(units="s")
    ds.attrs.update(spec.settings())
    ds.attrs.update({f"param.{k}": v for k, v in Parameters().to_dict().items()})
    ds.attrs["description"] = (
        ("extreme cases (EOG at rated, IEC 61400-1 6.3.3.2), not for fatigue" if extreme else
         "IEC 61400-1 DLC 1.2 (normal turbulence model): the fatigue cases, read by 'hgrbs life'")
        + f"; group '{EXTREME_GROUP}' holds the extreme cases" * (not extreme))
    return ds


def open_dlc(path: str | Path):
    """(fatigue, extreme) datasets of a DLC file, loaded (the extreme one None if the file has none)."""
    import h5netcdf
    import xarray as xr
    path = Path(path)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        fat = ds.load()
    with h5netcdf.File(path, "r") as f:
        has = EXTREME_GROUP in f.groups
    ext = None
    if has:
        with xr.open_dataset(path, engine="h5netcdf", group=EXTREME_GROUP) as ds:
            ext = ds.load()
    return fat, ext


def _strings(ds):
    out = ds.copy()
    for v in ("error", "case_name", "dlc", "values"):
        if v in out:
            out[v] = out[v].astype(str)
    return out


def _write(fat, ext, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    if tmp.exists():
        tmp.unlink()
    _strings(fat).to_netcdf(tmp, engine="h5netcdf")
    if ext is not None:
        _strings(ext).to_netcdf(tmp, engine="h5netcdf", mode="a", group=EXTREME_GROUP)
    os.replace(tmp, path)


def _parts_dir(path: Path) -> Path:
    return path.with_name(path.name + ".parts")


def _load_existing(spec: DLCSpec, path: Path) -> dict:
    """Finished (and failed) cases already on disk: case name -> one-case dataset, from the file and the
    parts.  Refuses a file computed with other settings (naming the setting)."""
    import xarray as xr
    have = {}
    mine = spec.settings()

    def check(attrs, where):
        for k, v in mine.items():
            h = attrs.get(k, "" if k.startswith("discon") else None)     # files from before --discon: the FMU's
            same = (math.isclose(float(h), v, rel_tol=1e-12) if isinstance(v, float) and h is not None
                    else str(h) == str(v))
            if not same:
                raise ParameterError(k, v, f"{h!r}, the value {where} was computed with (use another file "
                                     "for other settings)", reason="different from the file's")
    if path.exists():
        fat, ext = open_dlc(path)
        for ds in (fat, ext):
            if ds is None:
                continue
            check(ds.attrs, path)
            for name in ds["case"].values:
                have[str(name)] = ds.sel(case=[name])
    parts = _parts_dir(path)
    if parts.is_dir():
        for p in sorted(parts.glob("*.nc")):
            with xr.open_dataset(p, engine="h5netcdf") as ds:
                ds = ds.load()
            check(ds.attrs, p)
            have[str(ds["case"].values[0])] = ds
    return have


def _assemble(spec: DLCSpec, channels: dict, have: dict, path: Path, names: list[str]):
    import xarray as xr
    # every case of the file stays (a smaller rerun does not drop cases), the spec's order first
    order = names + sorted(n for n in have if n not in names)
    rows = [have[n] for n in order if n in have]
    fat = [r for r in rows if str(r["dlc"].values[0]) == "1.2"]
    ext = [r for r in rows if str(r["dlc"].values[0]) != "1.2"]

    def cat(rs, extreme):
        if not rs:
            return None
        ds = xr.concat([_strings(r) for r in rs], dim="case", data_vars="all", coords="minimal",
                       compat="override", join="override")
        return _describe(ds, spec, channels, extreme)
    f, e = cat(fat, False), cat(ext, True)
    if f is None:
        raise ParameterError("--bins", spec.bins, "at least one DLC 1.2 case", reason="no fatigue case")
    _write(f, e, path)
    return f, e


def run_dlc(spec: DLCSpec, path: str | Path, scheduler: str | None = None, n_workers: int | None = None,
            progress: bool = True, client=None, log=print, cases: list[DLCCase] | None = None):
    """Run every case of ``spec`` (or the given ``cases``) not yet finished in ``path`` on dask.distributed;
    returns ``(fatigue, extreme)`` datasets with attributes ``computed``, ``failed``, ``skipped``."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    from hgrbs_tools.common.cluster import open_client
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    channels = system_channels(spec.ssp)
    all_cases = list(cases) if cases is not None else spec.cases()
    have = _load_existing(spec, path)
    todo = [c for c in all_cases if c.name not in have or int(have[c.name]["status"].values[0]) != 1]
    computed, failed = [], []
    parts = _parts_dir(path)
    if todo:
        parts.mkdir(exist_ok=True)
        client, own_client, own_cluster = open_client(scheduler, n_workers, client)
        try:
            tag = hashlib.sha1(repr(sorted(spec.settings().items())).encode()).hexdigest()[:10]
            futures = {client.submit(run_case, c, spec, channels, case_values(c, spec), pure=False,
                                     key=f"hgrbs-dlc-{tag}-{c.name}-{time.time_ns()}"): c for c in todo}
            bar = tqdm(total=len(todo), desc=f"dlc {path.name}", unit="case", disable=not progress)
            for fut in as_completed(futures):
                c = futures[fut]
                try:
                    r = fut.result()
                    ds = _case_dataset(c, spec, channels, r)
                except Exception as exc:          # a failed case is recorded; the others go on
                    msg = f"{type(exc).__name__}: {exc}"
                    ds = _case_dataset(c, spec, channels, None, msg)
                    failed.append((c.name, msg))
                    log(f"case {c.name} failed: {msg}")
                else:
                    computed.append(c.name)
                    bar.set_postfix_str(f"{c.name}: {spec.t_end / r['wall_run']:.2f}x real time")
                ds = _describe(ds, spec, channels, c.extreme)
                tmp = parts / f"{c.name}.nc.tmp"
                _strings(ds).to_netcdf(tmp, engine="h5netcdf")
                os.replace(tmp, parts / f"{c.name}.nc")
                have[c.name] = ds
                bar.update(1)
            bar.close()
        finally:
            if own_client is not None:
                own_client.close()
            if own_cluster is not None:
                own_cluster.close()
    fat, ext = _assemble(spec, channels, have, path, [c.name for c in all_cases])
    if parts.is_dir():
        shutil.rmtree(parts)
    for ds in (fat, ext):
        if ds is not None:
            ds.attrs.update(computed=len(computed), failed=len(failed), skipped=len(all_cases) - len(todo))
    log(f"{path}: {len(computed)} computed, {len(failed)} failed, {len(all_cases) - len(todo)} already present")
    return fat, ext


# ---- figures (the project's figure standard: plotting.save_figure, 17 cm, >= 8 pt, 300 dpi) ----------------
TURBINE_PANELS = (        # (channel, label, display scale, unit, lower bound of the quantity or None)
    ("Generator.P_el", "electrical power", 1e-3, "kW", None),
    ("Rotor.n_rotor", "rotor speed", 1.0, "r/min", 0.0),
    ("Rotor.pitch", "pitch angle", 180.0 / math.pi, "deg", 0.0),
    ("Generator.T_gen", "generator torque", 1e-3, "kN·m", None),
)
# one grey-safe look per bearing (marker and colour of distinct luminance): no two differ by colour alone
BEARING_STYLES = {1: dict(color="#0072B2", marker="o"), 2: dict(color="#E69F00", marker="s"),
                  3: dict(color="#009E73", marker="^"), 4: dict(color="#CC79A7", marker="D")}


TRIP_OVERSPEED = float(turbine()["controller"]["overspeed_trip"])
"""[1] The overspeed the safety system trips at, as a fraction over rated rotor speed: turbine.yaml's
``controller.overspeed_trip`` (the DTU Wind Energy controller's +25 %), written there once.  The trip itself is
ROSCO's own shutdown (``SD_EnableGenSpeed`` at ``SD_MaxGenSpd`` = (1 + it) x rated generator speed, which
definition.tuning_yaml writes into DISCON.IN, on the speed low-passed at ``SD_GenSpdCornerFreq``): the blades
feather to ``PC_MaxPit`` and the torque ramps down, so a tripped case's record from then on is a shutdown's.
This number is what the flags compare the unfiltered peak with."""

SHUTDOWN_PITCH_FRACTION = 0.9
"""[1] A record whose pitch reaches this fraction of the largest pitch (ROSCO's ``PC_MaxPit``, the rotor's
``pitch_max``: 90 deg) has been feathered by ROSCO's shutdown: normal operation needs under 50 deg up to the
37 m/s a class-A 24 m/s record reaches (tests/test_turbine.py), and ROSCO's pitch loop never commands the
feathered position.  ROSCO reports no shutdown flag through the Bladed interface, so the record's pitch is
how the runner learns of it."""


def safety_flags(ds, trip: float = TRIP_OVERSPEED, t: dict | None = None) -> list[dict]:
    """Per finished case of a DLC dataset (fatigue or extreme), from the record's statistics: the peak rotor
    speed and its overspeed over rated, the time off the rotor table during the record (``Rotor.t_off_table``
    is a running total: its max - min), ROSCO's warnings, whether the peak passed the trip (``trip`` over
    rated) and whether the case ended in ROSCO's shutdown (``shutdown``: the record's pitch reached
    ``SHUTDOWN_PITCH_FRACTION`` of the largest pitch)."""
    t = t or turbine()
    rated = float(t["rated_rotor_speed"])
    feathered = SHUTDOWN_PITCH_FRACTION * float(t["controller"]["max_pitch"])
    ch = list(ds["channel"].values)
    jn, jt = ch.index("Rotor.n_rotor"), ch.index("Rotor.t_off_table")
    jp = ch.index("Rotor.pitch")
    jw = ch.index("Controller.rosco_warnings") if "Controller.rosco_warnings" in ch else None
    out = []
    for k in range(ds.sizes["case"]):
        if int(ds["status"].values[k]) != 1:
            continue
        peak = float(ds["max"].values[k, jn])
        out.append({"case": str(ds["case_name"].values[k]), "wind_speed": float(ds["wind_speed"].values[k]),
                    "seed": int(ds["seed"].values[k]), "peak_rpm": peak, "overspeed": peak / rated - 1.0,
                    "t_off_table": float(ds["max"].values[k, jt] - ds["min"].values[k, jt]),
                    # ROSCO's WARNING/ERROR lines in the record (a running count: its max - min)
                    "rosco_warnings": (None if jw is None else
                                       int(round(ds["max"].values[k, jw] - ds["min"].values[k, jw]))),
                    "peak_pitch": float(ds["max"].values[k, jp]),
                    "trip": peak > (1.0 + trip) * rated,
                    "shutdown": float(ds["max"].values[k, jp]) >= feathered})
    return out


def format_safety(rows: list[dict], trip: float = TRIP_OVERSPEED) -> str:
    """The safety flags as lines for ``hgrbs dlc``: per case its peak overspeed, time off the rotor table and
    ROSCO's warnings; TRIP where the peak passed the trip, SHUTDOWN where ROSCO shut the turbine down; a last
    line counts both."""
    lines = [f"safety (ROSCO's overspeed shutdown at +{trip:.0%} of rated generator speed, the DTU controller's "
             "limit): per case the peak rotor speed over rated, the time off the rotor table and ROSCO's "
             "WARNING/ERROR lines in the record"]
    for r in rows:
        warn = "" if r.get("rosco_warnings") is None else f"  ROSCO warnings {r['rosco_warnings']}"
        lines.append(f"  {r['case']:24s} peak {r['peak_rpm']:6.2f} r/min ({r['overspeed']:+6.1%})  off the table "
                     f"{r['t_off_table']:7.2f} s{warn}" + ("  TRIP (peak past the limit)" if r["trip"] else "")
                     + (f"  SHUTDOWN (feathered to {math.degrees(r['peak_pitch']):.0f} deg)"
                        if r.get("shutdown") else ""))
    n, m = sum(r["trip"] for r in rows), sum(bool(r.get("shutdown")) for r in rows)
    lines.append(f"  {n} of {len(rows)} case(s) past the trip, {m} ended in a shutdown" +
                 (" (their records after it are a shutdown's, in the loads as run)" if m else ""))
    return "\n".join(lines)


def bin_statistics(ds, channel: str):
    """Per wind-speed bin (the seeds pooled): wind speeds, mean, std, min, max of ``channel`` over the
    records of the bin's finished cases (pooled std: sqrt(mean(std^2 + mean^2) - mean^2), equal records)."""
    ok = ds["status"].values == 1
    j = list(ds["channel"].values).index(channel)
    ws = ds["wind_speed"].values
    out = []
    for v in sorted(set(ws[ok])):
        sel = ok & (ws == v)
        m, s = ds["mean"].values[sel, j], ds["std"].values[sel, j]
        mean = m.mean()
        out.append((v, mean, math.sqrt(max(np.mean(s * s + m * m) - mean * mean, 0.0)),
                    ds["min"].values[sel, j].min(), ds["max"].values[sel, j].max()))
    return np.array(out).reshape(-1, 5)


def _against_wind(ax, fat, ext, channel, scale, color="0.15", label=None, extreme=True, lower=None, marker="o"):
    """Mean ± std (bars) and min..max (band) per wind-speed bin; a bounded quantity (``lower``: pitch >= 0)
    has its bars and band clipped at the bound (a mean − std below it is not a value the quantity takes)."""
    b = bin_statistics(fat, channel)
    lo_band = b[:, 3] * scale if lower is None else np.maximum(b[:, 3] * scale, lower)
    ax.fill_between(b[:, 0], lo_band, b[:, 4] * scale, color=color, alpha=0.15, lw=0,
                    label="min..max" if label is None else None)
    m, sd = b[:, 1] * scale, b[:, 2] * scale
    down = sd if lower is None else np.minimum(sd, np.maximum(m - lower, 0.0))
    ax.errorbar(b[:, 0], m, yerr=np.vstack([down, sd]), color=color, marker=marker, ms=3, mfc="white", capsize=0,
                lw=0.8, label="mean ± std" if label is None else label)
    if extreme and ext is not None and channel in list(ext["channel"].values):
        e = bin_statistics(ext, channel)
        if e.size:
            ax.vlines(e[:, 0], e[:, 3] * scale, e[:, 4] * scale, color="#D55E00", lw=1.6,
                      label="EOG at rated: min..max" if label is None else None)


def figures(fat, ext, out_dir: str | Path) -> list[Path]:
    """The DLC figures of a file's datasets into ``out_dir``: the turbine against wind speed, the stage's
    loads against wind speed, and the time series of one turbulent case."""
    from hgrbs_tools.common.plotting import journal_figure, save_figure
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ok = fat["status"].values == 1
    if not ok.any():
        raise ValueError("no finished DLC 1.2 case in the file: nothing to plot")
    n_seeds = len(set(fat["seed"].values[ok]))
    rec = float(fat.attrs["record"])
    what = (f"DLC 1.2, {len(set(fat['wind_speed'].values[ok]))} bins x {n_seeds} seed(s), "
            f"{rec:g} s records")
    paths = []

    v_r = float(fat.attrs.get("v_rated", float("nan")))
    if not math.isfinite(v_r):
        try:
            v_r = rated_wind_speed()
        except Exception:           # noqa: BLE001 - a file without the turbine's tables: no rated line
            v_r = float("nan")
    fig, axes = journal_figure(12.0, nrows=2, ncols=2)
    for ax, (ch, lab, sc, unit, lower) in zip(axes.flat, TURBINE_PANELS):
        _against_wind(ax, fat, ext, ch, sc, lower=lower)
        if lower is not None:
            ax.set_ylim(bottom=lower)
        if math.isfinite(v_r):
            ax.axvline(v_r, color="0.3", lw=0.7, ls=(0, (4, 2)), label=f"rated wind speed {v_r:.1f} m/s")
        ax.set_ylabel(f"{lab} [{unit}]")
        ax.set_xlabel("mean hub wind speed [m/s]")
        ax.grid(alpha=0.3)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=4, frameon=False)
    fig.text(0.5, 0.995, f"Turbine against wind speed: {what}", ha="center", va="top")
    fig.subplots_adjust(left=0.09, right=0.98, top=0.93, bottom=0.17, wspace=0.3, hspace=0.35)
    paths.append(save_figure(fig, out_dir / "dlc_turbine.png"))

    fig, axes = journal_figure(15.0, nrows=3, ncols=1)
    _against_wind(axes[0], fat, ext, "mesh.F", 1e-3)
    j = list(fat["statistic"].values).index("mesh.F_max")
    okw = fat["wind_speed"].values[ok]
    fmax = [fat["interval_statistics"].values[ok][okw == v, j].max() for v in sorted(set(okw))]
    axes[0].plot(sorted(set(okw)), np.array(fmax) * 1e-3, "k^", ms=3,
                 label="max at every internal step (interval statistic)")
    axes[0].set_ylabel("mesh force $F_m$ [kN]")
    axes[0].legend(loc="upper left", ncol=2)
    axes[0].set_ylim(top=axes[0].get_ylim()[1] * 1.25)
    for ax, comp, lab in ((axes[1], "r", "radial load $F_r$"), (axes[2], "z", "axial load $F_z$")):
        for jb in range(1, 5):
            _against_wind(ax, fat, ext, f"bearing{jb}.F_{comp}", 1e-3, color=BEARING_STYLES[jb]["color"],
                          marker=BEARING_STYLES[jb]["marker"], label=f"bearing {jb}", extreme=False,
                          lower=0.0 if comp == "r" else None)
        ax.set_ylabel(f"{lab} [kN]")
        lo, hi = ax.get_ylim()
        ax.set_ylim(top=hi + 0.6 * (hi - lo))
        ax.legend(loc="upper left", ncol=4, title="mean ± std (bars), min..max (bands)", title_fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.set_xlabel("mean hub wind speed [m/s]")
    fig.text(0.5, 0.995, f"Gear stage loads against wind speed: {what}", ha="center", va="top")
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.07, hspace=0.5)
    paths.append(save_figure(fig, out_dir / "dlc_stage.png"))

    # the time series of the turbulent case nearest 14 m/s (above rated: pitch control active), seed 1 first
    ws = fat["wind_speed"].values
    cand = [i for i in np.flatnonzero(ok)]
    i = min(cand, key=lambda k: (abs(ws[k] - 14.0), int(fat["seed"].values[k])))
    sub = fat.isel(case=i)
    t = sub["time"].values
    rows = (("Wind.v", "wind [m/s]", 1.0), ("Rotor.n_rotor", "rotor [r/min]", 1.0),
            ("Rotor.pitch", "pitch [deg]", 180 / math.pi), ("Generator.T_gen", "$T_{gen}$ [kN·m]", 1e-3),
            ("bearing3.F_r", "$F_{r,b3}$ [kN]", 1e-3))
    fig, axes = journal_figure(17.0, nrows=len(rows), ncols=1)
    for ax, (n, lab, sc) in zip(axes, rows):
        x = (np.hypot(sub["bearing3.F_x"].values, sub["bearing3.F_y"].values) if n == "bearing3.F_r"
             else sub[n].values)              # the radial load of the most damaged bearing (docs/life.md)
        ax.plot(t - t[0], x * sc, lw=0.5, color="0.1")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.set_xlabel(f"time after the {float(fat.attrs['transient']):g} s start-up transient [s]", labelpad=1)
    fig.text(0.5, 0.995, f"{str(sub['case_name'].values)}: {float(sub['wind_speed']):g} m/s mean, turbulence seed "
             f"{int(sub['seed'])}, {t[-1] - t[0]:g} s record every {float(fat.attrs['dt_out']) * 1e3:g} ms",
             ha="center", va="top")
    fig.align_ylabels(axes)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.06, hspace=0.75)
    paths.append(save_figure(fig, out_dir / "dlc_timeseries.png"))
    import matplotlib.pyplot as plt
    plt.close("all")
    return paths
