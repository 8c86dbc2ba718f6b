"""Parameter sweeps on dask.distributed: each case one task running a library simulation (the same compiled
kernel the FMU steps), returning a small summary; all cases in one labelled xarray dataset (netCDF via
h5netcdf) with the swept parameters as coordinates (a full grid, one dimension per swept name).

    >>> spec = SweepSpec({"n_in": [300, 500, 700]}, t_end=1.5)
    >>> ds = run_sweep(spec, "speed.nc")                     # LocalCluster on all cores
    >>> ds = run_sweep(spec, "speed.nc", scheduler="tcp://host:8786")   # an existing cluster

A rerun with the same file skips every case already present (status 1) and computes only the others; a
failed case is recorded (status -1 and its error text), reported, and the rest go on.  The file is
rewritten (atomically) every 2 s while cases finish and at the end, so an interrupted sweep resumes where
it stopped (losing at most the last 2 s of finished cases).

Per case and signal the dataset holds the one-sided amplitude spectrum up to ``fmax`` (Hann window,
amplitude-correct, see analysis.py) of the record after ``t_skip``, and its peak-to-peak, mean and RMS.
"""
from __future__ import annotations


import itertools
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from hgrbs_tools.common.cluster import open_client

from hgrbs.dofs import INPUT_NAMES, OUTPUT_NAMES, OUTPUT_UNITS
from hgrbs.statistics import STATISTICS as _STATISTICS
from hgrbs.params import NAMES, SPEC, ParameterError, Parameters, check_value

# Names that set several parameters at once (both gears' eccentricity; all four bearings' clearance)
ALIASES: dict[str, tuple[str, ...]] = {
    "rho": ("rho_1", "rho_2"),
    "gamma_0": tuple(f"bearing{j}.gamma_0" for j in range(1, 5)),
}

DEFAULT_SIGNALS: tuple[str, ...] = (
    "gear1.x", "gear1.y", "gear1.z", "gear1.theta",
    "gear2.x", "gear2.y", "gear2.z", "gear2.theta",
    "bearing1.x", "bearing1.y", "bearing1.z",
    "bearing3.x", "bearing3.y", "bearing3.z",
    "mesh.F",
    "shaft1.twist", "shaft2.twist", "mesh.DTE",
    *(f"bearing{j}.F_{c}" for j in range(1, 5) for c in "xyz"),      # the loads a bearing engineer reads
)

STAT_NAMES = tuple(st.name for st in _STATISTICS)
STAT_UNITS = tuple(st.unit for st in _STATISTICS)
FORMAT_VERSION = 3          # 2: derived signals (shaft twists, DTE) may be swept; 3: interval statistics per case


def _signal_names() -> tuple[str, ...]:
    from hgrbs.analysis import DERIVED
    return tuple(OUTPUT_NAMES) + tuple(d for d in DERIVED if d not in OUTPUT_NAMES)


def _signal_unit(name: str) -> str:
    from hgrbs.analysis import DERIVED
    return OUTPUT_UNITS[name] if name in OUTPUT_UNITS else DERIVED[name][0]


def unit_of(name: str) -> str:
    """Unit of a sweepable name (parameter, input or alias)."""
    return SPEC[ALIASES.get(name, (name,))[0]].unit


def check_sweep_name(name: str) -> None:
    if name not in ALIASES and name not in NAMES:
        raise ParameterError(name, name, "a name of parameters.csv (parameter or input) or one of "
                             + ", ".join(ALIASES), reason="not a sweepable name")


def expand_case(case: Mapping[str, float]) -> dict[str, float]:
    """Swept names -> parameter/input values (aliases expanded), each validated by its rule."""
    out = {}
    for k, v in case.items():
        check_sweep_name(k)
        for name in ALIASES.get(k, (k,)):
            out[name] = check_value(name, v)
    return out


@dataclass
class SweepSpec:
    grid: dict[str, list[float]]                 # swept name -> values (a full grid over all names)
    t_end: float = 1.5                           # simulated time of each case [s]
    t_skip: float = 0.5                          # transient left out of every spectrum [s]
    dt_out: float = 1e-4                         # output interval [s]
    fmax: float | None = None                    # spectra kept up to [Hz]; None: past the highest speed's f_m
    signals: tuple[str, ...] = DEFAULT_SIGNALS
    base: dict[str, float] = field(default_factory=dict)   # parameter/input overrides for every case
    h: float | None = None                       # RK4 step (None: the model's default)

    def __post_init__(self):
        if not self.grid:
            raise ParameterError("grid", self.grid, "at least one swept name with values", reason="empty")
        for k, vals in self.grid.items():
            check_sweep_name(k)
            if len(vals) == 0:
                raise ParameterError(k, list(vals), "one or more values", reason="an empty list")
            if len(set(float(v) for v in vals)) != len(vals):
                raise ParameterError(k, list(vals), "distinct values", reason="a list with repeats")
            for v in vals:
                expand_case({k: v})
        self.grid = {k: [float(v) for v in vals] for k, vals in self.grid.items()}
        self.signals = tuple(self.signals)
        names = _signal_names()
        for s in self.signals:
            if s not in names:
                raise ParameterError("signals", s, "one of the output or derived names " + ", ".join(names),
                                     reason="not an output")
        self.fmax_auto = self.fmax is None        # the default: a resumed file keeps its own (see _merge_existing)
        if self.fmax is None:
            self.fmax = self.default_fmax()
        for name, lo, hi in (("t_skip", 0.0, math.inf), ("dt_out", 1e-6, 1e-2), ("fmax", 0.0, math.inf)):
            v = getattr(self, name)
            if not (math.isfinite(v) and lo <= v <= hi) or (name == "fmax" and v <= 0):
                raise ParameterError(name, v, f"finite, in [{lo:g}, {hi:g}]" + (", > 0" if name == "fmax" else ""))
        n_keep = int(round((self.t_end - self.t_skip) / self.dt_out))
        if not math.isfinite(self.t_end) or n_keep < 64:
            raise ParameterError("t_end", self.t_end, f"> t_skip + 64 dt_out = {self.t_skip + 64 * self.dt_out:g} s",
                                 reason="too short for a spectrum")
        if self.h is not None:
            from hgrbs.model import SolverSettings
            SolverSettings(h=self.h)                  # raises ParameterError naming solver.h
        self.base = dict(expand_case(self.base)) if self.base else {}
        Parameters(self.base_params_dict())            # validates the base set (raises ParameterError)

    def default_fmax(self) -> float:
        """Past the mesh frequency at the highest speed of the sweep (10 % margin, whole 100 Hz), at most
        the Nyquist frequency of dt_out: a fixed 1000 Hz cut f_m off above 600 r/min."""
        speeds = self.grid.get("n_in") or [self.base.get("n_in", SPEC["n_in"].default)]
        z1 = self.base.get("gear1.teeth", SPEC["gear1.teeth"].default)
        for vals in (self.grid.get("gear1.teeth"),):
            if vals:
                z1 = max(vals)
        f_m = max(float(v) for v in speeds) * float(z1) / 60.0
        return float(min(100.0 * math.ceil(1.1 * f_m / 100.0), 0.5 / self.dt_out))

    def base_params_dict(self) -> dict[str, float]:
        return {k: v for k, v in self.base.items()}

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(self.grid)

    def cases(self) -> list[tuple[float, ...]]:
        return list(itertools.product(*self.grid.values()))

    def frequencies(self) -> np.ndarray:
        n = int(round((self.t_end - self.t_skip) / self.dt_out)) + 1
        f = np.fft.rfftfreq(n, self.dt_out)
        return f[f <= self.fmax]

    def settings(self) -> dict:
        """What makes two sweeps' cases comparable (stored as attributes, checked on resume)."""
        return {"t_end": self.t_end, "t_skip": self.t_skip, "dt_out": self.dt_out, "fmax": self.fmax,
                "signals": ",".join(self.signals), "h": -1.0 if self.h is None else self.h,
                "base": repr(sorted(self.base.items())), "format_version": FORMAT_VERSION}


def run_case(case: dict[str, float], spec_dict: dict) -> dict:
    """One sweep case (runs in a worker): simulate from the static equilibrium, return the summary.

    Kept a plain function of plain data so it pickles to any dask worker."""
    from hgrbs.analysis import amplitude_spectrum, derived_signal
    from hgrbs.model import GearStage, SolverSettings
    t0 = time.perf_counter()
    values = {**spec_dict["base"], **expand_case(case)}
    inputs = {k: v for k, v in values.items() if k in INPUT_NAMES}
    params = Parameters({k: v for k, v in values.items() if k not in INPUT_NAMES})
    solver = SolverSettings() if spec_dict["h"] is None else SolverSettings(h=spec_dict["h"])
    model = GearStage(params, solver)
    u = model.inputs(**inputs)
    dt = spec_dict["dt_out"]
    t_skip, t_end = spec_dict["t_skip"], spec_dict["t_end"]
    # the transient, then the recorded window; the window once more through advance for its interval
    # statistics (peaks between the output samples: the same internal steps, RK4's grid divides dt_out)
    y_skip = model.simulate(t_skip, dt, u).y_final if t_skip > 0 else None
    res = model.simulate(t_end, dt, u, y0=y_skip, t0=t_skip) if y_skip is not None else model.simulate(t_end, dt, u)
    stats = model.new_statistics()
    y0 = y_skip if y_skip is not None else model.static_equilibrium(u).y
    model.advance(y0, t_skip, t_end, u, stats)
    n_keep = int(round((t_end - t_skip) / dt)) + 1    # as SweepSpec.frequencies
    keep = slice(res.t.size - n_keep, None)
    spectra, p2p, mean, rms = [], [], [], []
    for s in spec_dict["signals"]:
        x = derived_signal(res, s)[keep]
        f, a = amplitude_spectrum(x, dt)
        spectra.append(a[f <= spec_dict["fmax"]].astype(np.float32))
        p2p.append(float(np.ptp(x)))
        mean.append(float(np.mean(x)))
        rms.append(float(np.std(x)))
    return {"spectrum": np.array(spectra), "p2p": np.array(p2p), "mean": np.array(mean), "rms": np.array(rms),
            "statistics": stats, "wall": time.perf_counter() - t0}


# ---- the dataset -----------------------------------------------------------------------------------

def _empty_dataset(spec: SweepSpec, coords: dict[str, list[float]]):
    import xarray as xr
    shape = tuple(len(v) for v in coords.values())
    nf = spec.frequencies().size
    ns = len(spec.signals)
    dims = spec.dims
    ds = xr.Dataset(
        {"spectrum": (dims + ("signal", "frequency"), np.full(shape + (ns, nf), np.nan, np.float32)),
         "p2p": (dims + ("signal",), np.full(shape + (ns,), np.nan)),
         "mean": (dims + ("signal",), np.full(shape + (ns,), np.nan)),
         "rms": (dims + ("signal",), np.full(shape + (ns,), np.nan)),
         "statistics": (dims + ("statistic",), np.full(shape + (len(STAT_NAMES),), np.nan)),
         "status": (dims, np.zeros(shape, np.int8)),
         "wall_time": (dims, np.full(shape, np.nan)),
         "error": (dims, np.full(shape, "", dtype=object))},
        coords={**{k: np.array(v, dtype=float) for k, v in coords.items()},
                "signal": list(spec.signals), "frequency": spec.frequencies(), "statistic": list(STAT_NAMES)})
    for k in dims:
        ds[k].attrs.update(units=unit_of(k), long_name=k,
                           description=SPEC[ALIASES.get(k, (k,))[0]].description
                           + (f" (sets {', '.join(ALIASES[k])})" if k in ALIASES else ""))
    ds["frequency"].attrs.update(units="Hz")
    ds["spectrum"].attrs.update(long_name="one-sided amplitude spectrum (Hann, amplitude-correct)",
                                units="unit of the signal (see signal_units)")
    ds["p2p"].attrs.update(long_name="peak-to-peak after t_skip")
    ds["statistics"].attrs.update(long_name="interval statistics of (t_skip, t_end] at every internal step "
                                            "(hgrbs.statistics.STATISTICS)", units=",".join(STAT_UNITS))
    ds["status"].attrs.update(long_name="1 done, 0 not computed, -1 failed")
    ds["wall_time"].attrs.update(units="s", long_name="wall time of the case in its worker")
    ds.attrs.update(spec.settings())
    ds.attrs["signal_units"] = ",".join(_signal_unit(s) for s in spec.signals)
    return ds


def open_sweep(path: str | Path):
    """Load a sweep dataset fully into memory (the file is closed on return)."""
    import xarray as xr
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def _write(ds, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    out = ds.copy()
    out["error"] = out["error"].astype(str)
    out.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)


def _merge_existing(spec: SweepSpec, path: Path):
    """A dataset over the union of the file's grid and the spec's, holding the file's finished cases."""
    coords = {k: list(v) for k, v in spec.grid.items()}
    old = None
    if path.exists():
        old = open_sweep(path)
        if getattr(spec, "fmax_auto", False) and "fmax" in old.attrs:
            spec.fmax = float(old.attrs["fmax"])  # a default fmax follows the file being extended
        mine = spec.settings()
        for k, v in mine.items():
            have = old.attrs.get(k)
            if isinstance(v, float) and have is not None:
                same = math.isclose(float(have), v, rel_tol=1e-12)
            else:
                same = str(have) == str(v)
            if not same:
                raise ParameterError(k, v, f"{have!r}, the value {path} was computed with "
                                     "(use another file for other settings)", reason="different from the file's")
        if tuple(d for d in old["status"].dims) != spec.dims:
            raise ParameterError("grid", list(spec.dims), f"the swept names of {path}: {list(old['status'].dims)}",
                                 reason="different from the file's")
        for k in spec.dims:
            coords[k] = sorted(set(coords[k]) | set(float(v) for v in old[k].values))
    ds = _empty_dataset(spec, coords)
    if old is not None:
        ds_old = old.copy()
        ds_old["error"] = ds_old["error"].astype(object)
        sel = {k: ds_old[k].values for k in spec.dims}
        for var in ("spectrum", "p2p", "mean", "rms", "statistics", "status", "wall_time", "error"):
            ds[var].loc[sel] = ds_old[var].values
    return ds


def run_sweep(spec: SweepSpec, path: str | Path, scheduler: str | None = None, n_workers: int | None = None,
              progress: bool = True, client=None, log=print, write_every: float = 2.0):
    """Run every case of ``spec`` not yet in ``path`` on dask.distributed; returns the dataset.

    ``scheduler``: address of an existing cluster; else a LocalCluster with ``n_workers`` processes
    (default: all cores), one thread each (the kernel is compiled, single threaded; processes avoid the GIL).
    ``client``: an existing ``distributed.Client`` (then neither is used).  Attributes ``computed`` and
    ``failed`` of the returned dataset list the cases this call ran and those that failed."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = _merge_existing(spec, path)
    todo = [c for c in spec.cases() if int(ds["status"].loc[dict(zip(spec.dims, c))]) != 1]
    computed, failed = [], []
    if todo:
        client, own_client, own_cluster = open_client(scheduler, n_workers, client)
        try:
            spec_dict = {k: getattr(spec, k) for k in ("t_end", "t_skip", "dt_out", "fmax", "h")}
            spec_dict["signals"] = list(spec.signals)
            spec_dict["base"] = dict(spec.base)
            futures = {}
            # the key names the sweep's settings too: two sweeps sharing a case (n_in = 500 in the speed
            # sweep and in a fine scan with another fmax) must not share a dask result
            import hashlib
            tag = hashlib.sha1(repr(sorted(spec.settings().items())).encode()).hexdigest()[:10]
            for c in todo:
                case = dict(zip(spec.dims, c))
                fut = client.submit(run_case, case, spec_dict, pure=False,
                                    key=f"hgrbs-case-{tag}-{_case_key(case)}")
                futures[fut] = c
            bar = tqdm(total=len(todo), desc=f"sweep {path.name}", unit="case", disable=not progress)
            last_write = time.perf_counter()
            for fut in as_completed(futures):
                c = futures[fut]
                sel = dict(zip(spec.dims, c))
                try:
                    r = fut.result()
                    if r["spectrum"].shape != ds["spectrum"].loc[sel].shape:
                        raise ValueError(f"spectrum shape {r['spectrum'].shape} != the dataset's "
                                         f"{ds['spectrum'].loc[sel].shape}")
                except Exception as exc:       # a failed case is reported; the others go on
                    msg = f"{type(exc).__name__}: {exc}"
                    ds["status"].loc[sel] = -1
                    ds["error"].loc[sel] = msg
                    failed.append((sel, msg))
                    log(f"case {_case_str(sel)} failed: {msg}")
                else:
                    ds["spectrum"].loc[sel] = r["spectrum"]
                    for var in ("p2p", "mean", "rms", "statistics"):
                        ds[var].loc[sel] = r[var]
                    ds["wall_time"].loc[sel] = r["wall"]
                    ds["status"].loc[sel] = 1
                    ds["error"].loc[sel] = ""
                    computed.append(sel)
                # the file is rewritten at most every write_every seconds (a 6 MB rewrite takes ~40 ms of
                # the client's core): an interrupted sweep loses at most that much finished work
                if time.perf_counter() - last_write >= write_every:
                    _write(ds, path)
                    last_write = time.perf_counter()
                bar.update(1)
            bar.close()
            _write(ds, path)
        finally:
            if own_client is not None:
                own_client.close()
            if own_cluster is not None:
                own_cluster.close()
    else:
        _write(ds, path)
    ds.attrs["computed"] = len(computed)
    ds.attrs["failed"] = len(failed)
    ds.attrs["skipped"] = len(spec.cases()) - len(todo)
    log(f"{path}: {len(computed)} computed, {len(failed)} failed, {len(spec.cases()) - len(todo)} already present")
    return ds


def _case_key(case: dict) -> str:
    return "-".join(f"{k}={v:.9g}" for k, v in case.items()).replace("/", "_")


def _case_str(case: dict) -> str:
    return ", ".join(f"{k} = {v:.6g} {unit_of(k)}" for k, v in case.items())
