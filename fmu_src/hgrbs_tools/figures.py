"""The paper's figures (matplotlib, PNG, axes labelled with units), from library runs and sweep datasets.

- Figs. 5-7 / 8-10: waveforms and labelled spectra of the driving gear and bearing 1, the driven gear and
  bearing 3 in x, y, z, and the torsion of both gears, at 500 and 700 r/min.
- Figs. 13-15: the same at rho_1 = rho_2 = 100 um, drawn over the 50 um run (the comparison of Sec. 3.2).
- Figs. 11-12, 16-17, 18-19: 3-D spectrum waterfalls against speed, eccentricity and clearance (the
  clearance ones for both clearance models side by side), from ``sweep.run_sweep`` datasets.
- The Campbell diagram (campbell.py).

``make_all(out_dir, ...)`` produces the set (``hgrbs figures``); every figure function returns its path.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hgrbs.analysis import identify_lines, skip_transient, spectrum_of
from hgrbs_tools.plotting import _plt, coord_display, display, save_png  # noqa: F401

LATERAL_DRIVING = ("gear1.x", "gear1.y", "gear1.z", "bearing1.x", "bearing1.y", "bearing1.z")
LATERAL_DRIVEN = ("gear2.x", "gear2.y", "gear2.z", "bearing3.x", "bearing3.y", "bearing3.z")
TORSION = ("gear1.theta", "gear2.theta")
WATERFALL_LATERAL = ("gear1.x", "gear1.y", "gear1.z", "gear2.x", "gear2.y", "gear2.z",
                     "bearing1.x", "bearing1.y", "bearing1.z", "bearing3.x", "bearing3.y", "bearing3.z")


# ---- waveforms and spectra of single runs (Figs. 5-10, 13-15) --------------------------------------

def waveforms_and_spectra(results, names, path, t_skip: float = 0.5, t_show: float = 0.36, fmax: float = 1000.0,
                          n_labels: int = 7, title: str = "", legends=None):
    """Left column: the waveform (the last ``t_show`` s); right: the amplitude spectrum after ``t_skip``
    with the strongest identified lines labelled.  ``results``: one Result or several (overlaid, e.g. the
    50 vs 100 um comparison; the last one is labelled)."""
    plt = _plt()
    results = results if isinstance(results, (list, tuple)) else [results]
    legends = legends or [None] * len(results)
    fig, axes = plt.subplots(len(names), 2, figsize=(12, 1.75 * len(names) + 0.8), squeeze=False,
                             gridspec_kw={"width_ratios": [1, 1.5]})
    colors = ["0.55", "C0"] if len(results) == 2 else [f"C{i}" for i in range(len(results))]
    for row, n in enumerate(names):
        axw, axs = axes[row]
        for res, col, leg in zip(results, colors, legends):
            scale, unit = display(res.unit(n))
            t, x = res.t, res[n]
            keep = t >= t[-1] - t_show
            axw.plot(t[keep], x[keep] * scale, lw=0.7, color=col, label=leg)
            f, a = spectrum_of(t, x, t_skip, fmax)
            axs.semilogy(f[1:], a[1:] * scale, lw=0.6, color=col, label=leg)
        res = results[-1]
        n_in = float(res.u[1]) if res.u is not None else None
        lines = [ln for ln in identify_lines(res.t, res[n], res.params, n_in, t_skip, fmax=fmax, unlabelled=0)
                 if ln.present]
        lines.sort(key=lambda ln: ln.amplitude, reverse=True)
        for ln in lines[:n_labels]:
            axs.annotate(ln.label, (ln.f_found, ln.amplitude * scale), fontsize=6.5, color="C3",
                         xytext=(0, 3), textcoords="offset points", ha="center")
        axw.set_ylabel(f"{n} [{unit}]", fontsize=8)
        axs.set_ylabel(f"amplitude [{unit}]", fontsize=8)
        axs.set_xlim(0, fmax)
        for ax in (axw, axs):
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        if row == 0 and any(legends):
            axs.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("frequency [Hz]")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_png(fig, path, dpi=80)
    plt.close(fig)
    return Path(path)


# ---- 3-D waterfalls from a sweep dataset -----------------------------------------------------------

def _waterfall_axis(ax, ds, signal: str, dim: str, sel: dict, fmax: float, fmin: float = 0.5, log: bool = True,
                    decades: float = 3.0):
    from .sweep import unit_of
    da = ds["spectrum"].sel(signal=signal, **sel)
    unit = ds.attrs["signal_units"].split(",")[list(ds["signal"].values).index(signal)]
    scale, dunit = display(unit)
    cs, cunit = coord_display(dim, unit_of(dim))
    f = ds["frequency"].values
    keep = (f >= fmin) & (f <= fmax)
    vals = ds[dim].values
    status = ds["status"].sel(**sel).values
    import matplotlib
    from matplotlib.collections import PolyCollection
    cmap = matplotlib.colormaps["viridis"]
    spectra = da.values[..., keep] * scale
    top = np.nanmax(spectra) if np.isfinite(spectra).any() else 1.0
    floor = top * 10.0 ** -decades if log else 0.0
    fk = f[keep]
    verts, colors, zs = [], [], []
    for k, v in enumerate(vals):
        if status[k] != 1:
            continue
        a = spectra[k]
        a = np.log10(np.maximum(a, floor)) if log else a
        base = np.log10(floor) if log else 0.0
        verts.append(np.column_stack([np.r_[fk[0], fk, fk[-1]], np.r_[base, a, base]]))
        colors.append(cmap(k / max(1, len(vals) - 1)))
        zs.append(v * cs)
    # filled (white) polygons hide the spectra behind each one: the classic hidden-line waterfall
    pc = PolyCollection(verts, facecolors="white", edgecolors=colors, linewidths=0.5)
    ax.add_collection3d(pc, zs=zs, zdir="y")
    ax.set_xlim(fk[0], fk[-1])
    if zs:
        ax.set_ylim(min(zs), max(zs) if max(zs) > min(zs) else min(zs) + 1)
        lo = np.log10(floor) if log else 0.0
        hi = np.log10(top) if log else top
        ax.set_zlim(lo, hi + 0.05 * (hi - lo) if hi > lo else lo + 1)
    ax.set_xlabel("frequency [Hz]", fontsize=7, labelpad=-2)
    ax.set_ylabel(f"{dim} [{cunit}]", fontsize=7, labelpad=-2)
    ax.set_zlabel(f"log10 amplitude [{dunit}]" if log else f"amplitude [{dunit}]", fontsize=7, labelpad=-2)
    ax.set_title(signal + ("" if not sel else "  (" + ", ".join(f"{k} = {v:g}" for k, v in sel.items()) + ")"),
                 fontsize=8)
    ax.tick_params(labelsize=6, pad=-2)
    ax.view_init(elev=30, azim=-75)


def waterfall(ds, signals, path, dim: str | None = None, fmax: float = 1000.0, select: dict | None = None,
              side_by_side: str | None = None, ncols: int = 3, title: str = "", log: bool = True):
    """3-D spectrum waterfalls: one panel per signal (amplitude over frequency and the swept ``dim``).

    ``side_by_side``: a second swept dimension whose every value gets its own column (e.g. the clearance
    model); ``select``: fixed values of further dimensions.  ``log``: log10 amplitude (three decades below the largest line), so
    the weak lines (f3, f4, combinations) show beside the strong f_t and f2; else linear as in the paper."""
    plt = _plt()
    select = dict(select or {})
    dims = [d for d in ds["status"].dims if d not in select and d != side_by_side]
    if dim is None:
        if len(dims) != 1:
            raise ValueError(f"dim = None is ambiguous for a dataset over {list(ds['status'].dims)}; allowed: "
                             "one of them (the others fixed by select or side_by_side)")
        dim = dims[0]
    if dim not in ds["status"].dims:
        raise ValueError(f"dim = {dim!r} is not a swept dimension; allowed: one of {list(ds['status'].dims)}")
    rest = [d for d in dims if d != dim]
    if rest:
        raise ValueError(f"select = {select!r} leaves {rest} unfixed; allowed: a value for each of them")
    for s in signals:
        if s not in ds["signal"].values:
            raise ValueError(f"signal = {s!r} is not in the dataset; allowed: one of {list(ds['signal'].values)}")
    panels = []
    if side_by_side:
        for s in signals:
            for v in ds[side_by_side].values:
                panels.append((s, {**select, side_by_side: v}))
        nv = ds[side_by_side].size
        ncols = nv * max(1, 4 // nv) if len(signals) > 1 else nv
    else:
        panels = [(s, select) for s in signals]
        ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    w, h = (5.6, 4.6) if len(panels) <= 2 else (4.2, 3.4)
    fig = plt.figure(figsize=(w * ncols, h * nrows + 0.6))
    for i, (s, sel) in enumerate(panels):
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        _waterfall_axis(ax, ds, s, dim, sel, fmax, log=log)
    if title:
        fig.suptitle(title, fontsize=10)
    top = 1.0 - (0.6 if title else 0.25) / (h * nrows + 0.6)      # keep the title clear of the panel titles
    fig.subplots_adjust(left=0.02, right=0.97, bottom=0.04, top=top, wspace=0.12, hspace=0.2)
    save_png(fig, path, dpi=75)
    plt.close(fig)
    return Path(path)


# ---- numbers for the reproduction report -----------------------------------------------------------

def line_summary(res, names, t_skip: float, fmax: float = 1000.0, threshold: float = 5.0) -> dict:
    """Per signal: peak-to-peak and the amplitude of every present named line (in SI)."""
    out = {}
    n_in = float(res.u[1])
    for n in names:
        lines = identify_lines(res.t, res[n], res.params, n_in, t_skip, fmax=fmax, threshold=threshold,
                               unlabelled=0)
        _, xs = skip_transient(res.t, res[n], t_skip)
        out[n] = {"p2p": float(np.ptp(xs)),
                  "lines": {ln.label: ln.amplitude for ln in lines if ln.present}}
    return out


def line_amplitude_over(ds, signal: str, f_of_case, dim: str, sel: dict | None = None) -> np.ndarray:
    """Amplitude of one line along a swept dimension; ``f_of_case(value)`` gives its frequency [Hz]."""
    from hgrbs.analysis import hann_line
    sel = sel or {}
    f = ds["frequency"].values
    out = []
    for v in ds[dim].values:
        a = ds["spectrum"].sel(signal=signal, **{dim: v}, **sel).values.astype(float)
        out.append(hann_line(f, a, f_of_case(v), 2)[0] if np.all(np.isfinite(a)) else np.nan)
    return np.array(out)


# ---- the whole set ---------------------------------------------------------------------------------

def make_all(out_dir, data_dir=None, t_end: float = 2.5, t_skip: float = 0.5, speeds=None, rhos=None,
             gammas=None, campbell_speeds=None, scheduler=None, n_workers=None, progress: bool = True,
             log=print) -> list[Path]:
    """Produce the paper's figure set into ``out_dir``; sweep datasets go to ``data_dir`` (reused: a rerun
    computes only missing cases).  Returns the PNG paths; also writes ``numbers.json`` (the values the
    reproduction report quotes)."""
    from .campbell import campbell
    from hgrbs.model import GearStage
    from hgrbs.params import Parameters
    from .sweep import SweepSpec, run_sweep

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = Path(data_dir) if data_dir else out / "data"
    data.mkdir(parents=True, exist_ok=True)
    speeds = list(speeds) if speeds is not None else list(np.arange(300.0, 901.0, 20.0))
    rhos = list(rhos) if rhos is not None else list(np.linspace(0.0, 1e-4, 11))
    gammas = list(gammas) if gammas is not None else list(np.linspace(0.0, 1e-4, 11))
    campbell_speeds = list(campbell_speeds) if campbell_speeds is not None else speeds
    paths, numbers = [], {"t_end": t_end, "t_skip": t_skip}

    # Figs. 5-10 and 13-15: single runs through the library
    runs = {}
    for key, n_in, rho in (("500", 500.0, 5e-5), ("700", 700.0, 5e-5), ("500_rho100", 500.0, 1e-4)):
        m = GearStage(Parameters())
        runs[key] = m.simulate(t_end, 1e-4, m.inputs(n_in=n_in, rho_1=rho, rho_2=rho))
        log(f"run n_in = {n_in:g} r/min, rho = {rho * 1e6:g} um: done")
    def fmax_of(r):    # spectra shown up to past the mesh frequency (1 kHz at 500 r/min, 1.4 kHz at 700)
        return max(1000.0, 100.0 * math.ceil(1.15 * r.params.frequencies(float(r.u[1]))["f_m"] / 100.0))

    for key, figs in (("500", (5, 6, 7)), ("700", (8, 9, 10))):
        r = runs[key]
        for fig_no, names, what in zip(figs, (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION),
                                       ("driving gear and bearing 1", "driven gear and bearing 3",
                                        "torsion of the driving and driven gears")):
            p = out / f"fig{fig_no:02d}_{key}rpm_{'torsion' if names is TORSION else names[0].split('.')[0]}.png"
            paths.append(waveforms_and_spectra(r, names, p, t_skip, fmax=fmax_of(r),
                                               title=f"Fig. {fig_no}: {what}, n_in = {key} r/min, "
                                                     "rho = 50 µm"))
    legends = ["ρ = 50 µm", "ρ = 100 µm"]
    for fig_no, names, what in zip((13, 14, 15), (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION),
                                   ("driving gear and bearing 1", "driven gear and bearing 3", "torsion")):
        p = out / f"fig{fig_no:02d}_rho100_{'torsion' if names is TORSION else names[0].split('.')[0]}.png"
        paths.append(waveforms_and_spectra([runs["500"], runs["500_rho100"]], names, p, t_skip, legends=legends,
                                           title=f"Fig. {fig_no}: {what}, 500 r/min, eccentricity 50 vs 100 µm"))
    sig = LATERAL_DRIVING + LATERAL_DRIVEN + TORSION + ("mesh.F",)
    numbers["runs"] = {k: line_summary(r, sig, t_skip, fmax=fmax_of(r)) for k, r in runs.items()}

    # Figs. 11-12, 16-17, 18-19: sweeps on dask
    kw = dict(t_end=t_end, t_skip=t_skip)
    # the speed sweep keeps its spectra up to past the highest mesh frequency (1.5 kHz at 900 r/min)
    fmax_speed = max(1000.0, 100.0 * math.ceil(1.05 * Parameters().frequencies(max(speeds))["f_m"] / 100.0))
    sweeps = {
        "speed": SweepSpec({"n_in": speeds}, fmax=fmax_speed, **kw),
        "eccentricity": SweepSpec({"rho": rhos}, **kw),
        "clearance": SweepSpec({"clearance_model": [0, 1], "gamma_0": gammas}, **kw),
    }
    ds = {}
    client = cluster = None
    if scheduler is None:
        from dask.distributed import Client, LocalCluster
        import os
        cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        client = Client(cluster)
    else:
        from dask.distributed import Client
        client = Client(scheduler)
    try:
        import time
        numbers["workers"] = len(client.scheduler_info()["workers"])
        for name, spec in sweeps.items():
            t0 = time.perf_counter()
            ds[name] = run_sweep(spec, data / f"{name}.nc", client=client, progress=progress, log=log)
            numbers[f"{name}_sweep"] = {"cases": len(spec.cases()), "computed": int(ds[name].attrs["computed"]),
                                        "wall_s": time.perf_counter() - t0,
                                        "case_wall_sum_s": float(np.nansum(ds[name]["wall_time"].values))}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    for fig_no, name, dim, signals, what, extra in (
            (11, "speed", "n_in", WATERFALL_LATERAL, "lateral and axial spectra against speed", {}),
            (12, "speed", "n_in", TORSION, "torsional spectra against speed", {}),
            (16, "eccentricity", "rho", WATERFALL_LATERAL, "lateral and axial spectra against eccentricity", {}),
            (17, "eccentricity", "rho", TORSION, "torsional spectra against eccentricity", {}),
            (18, "clearance", "gamma_0", ("gear1.x", "gear1.y", "gear1.z", "gear2.x", "gear2.y", "gear2.z"),
             "lateral spectra against clearance: clearance_model 0 (physical) | 1 (as printed)",
             {"side_by_side": "clearance_model"}),
            (19, "clearance", "gamma_0", TORSION,
             "torsional spectra against clearance: clearance_model 0 (physical) | 1 (as printed)",
             {"side_by_side": "clearance_model"})):
        p = out / f"fig{fig_no:02d}_waterfall_{name}_{'torsion' if signals is TORSION else 'lateral'}.png"
        paths.append(waterfall(ds[name], signals, p, dim=dim, title=f"Fig. {fig_no}: {what}",
                               fmax=float(ds[name].attrs["fmax"]), **extra))

    # line amplitudes along the sweeps (numbers for the report)
    p0 = Parameters()
    fr = lambda lab: (lambda n: p0.frequencies(n)[lab])            # noqa: E731
    fixed = lambda val: (lambda _v: val)                           # noqa: E731
    sp = ds["speed"]
    numbers["speed"] = {"n_in": [float(v) for v in sp["n_in"].values]}
    for s, lab in (("gear1.x", "f1"), ("gear1.y", "f2"), ("gear1.z", "f2"), ("gear2.x", "f2"), ("gear1.x", "f_m"),
                   ("gear1.y", "f_m"), ("gear2.y", "f_m"), ("gear1.theta", "f1"), ("gear2.theta", "f2"),
                   ("bearing3.x", "f4"), ("bearing1.z", "f3")):
        numbers["speed"][f"{s}@{lab}"] = [float(v) for v in line_amplitude_over(sp, s, fr(lab), "n_in")]
    for s in ("gear1.y", "gear2.y", "gear1.theta", "bearing3.x"):
        numbers["speed"][f"{s}@p2p"] = [float(v) for v in sp["p2p"].sel(signal=s).values]
    ec = ds["eccentricity"]
    numbers["eccentricity"] = {"rho": [float(v) for v in ec["rho"].values]}
    f500 = p0.frequencies(500.0)
    for s, lab in (("gear1.x", "f1"), ("gear1.y", "f1"), ("gear1.y", "f2"), ("gear2.x", "f2"), ("gear1.z", "f3"),
                   ("gear1.y", "f_m"), ("gear1.theta", "f1"), ("gear2.theta", "f2"), ("gear1.theta", "f_t"),
                   ("gear1.theta", "f_m")):
        numbers["eccentricity"][f"{s}@{lab}"] = [float(v) for v in line_amplitude_over(ec, s, fixed(f500[lab]),
                                                                                         "rho")]
    for s in ("gear1.y", "gear2.y", "gear1.theta", "gear2.theta"):
        numbers["eccentricity"][f"{s}@p2p"] = [float(v) for v in ec["p2p"].sel(signal=s).values]
    cl = ds["clearance"]
    numbers["clearance"] = {"gamma_0": [float(v) for v in cl["gamma_0"].values]}
    for cm in (0, 1):
        for s, lab in (("gear1.x", "f1"), ("gear2.x", "f2"), ("gear1.y", "f2"), ("gear1.z", "f3"),
                       ("gear1.theta", "f_t"), ("bearing3.x", "f4")):
            numbers["clearance"][f"cm{cm}:{s}@{lab}"] = [
                float(v) for v in line_amplitude_over(cl, s, fixed(f500[lab]), "gamma_0", {"clearance_model": cm})]
        for s in ("gear1.y", "gear2.y", "bearing1.y", "gear1.theta", "mesh.F"):
            numbers["clearance"][f"cm{cm}:{s}@p2p"] = [
                float(v) for v in cl["p2p"].sel(signal=s, clearance_model=cm).values]

    # Campbell diagram
    c = campbell(campbell_speeds, p0, fmax=1500.0)     # modes tracked to 1.5 kHz (f_m crossings), drawn to 1 kHz
    p = out / "campbell.png"
    c.plot(p, fmax=1000.0)
    paths.append(p)
    numbers["campbell"] = {"natural_at_500": [float(v) for v in
                                              c.natural[int(np.argmin(np.abs(c.speeds - 500))), :]],
                           "crossings": [{"excitation": x.excitation, "n_in": x.n_in, "frequency": x.frequency,
                                          "mode": x.mode, "dofs": list(x.dofs)} for x in c.crossings]}
    (out / "campbell_crossings.txt").write_text(c.crossings_table() + "\n")
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1))
    return paths
