"""Plot helpers shared by the tools (matplotlib, Agg, no display) and the plots of a
:class:`hgrbs.results.Result`: ``plot_waveforms(res, names, path)``, ``plot_spectra(res, names, path)``."""
from __future__ import annotations

from pathlib import Path

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams["axes.unicode_minus"] = False     # an ASCII minus survives the small fonts and the palette
    return plt


def save_png(fig, path, dpi: int = 80, colors: int = 128) -> Path:
    """Save and shrink: the PNG is re-encoded with an adaptive 128-colour palette (Pillow, which
    matplotlib already depends on), a 3-4x smaller file for line plots at no visible loss, so the committed
    figures stay under 300 kB."""
    from PIL import Image
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    q.save(path, optimize=True)
    return path


def display(unit: str):
    """Display scale and unit for SI signals (um, mrad, kN)."""
    return {"m": (1e6, "µm"), "rad": (1e3, "mrad"), "N": (1e-3, "kN")}.get(unit, (1.0, unit))


def coord_display(name: str, unit: str):
    if unit == "m":
        return 1e6, "µm"
    if unit == "rpm":
        return 1.0, "r/min"
    return 1.0, unit


# ---- plots of one Result ----------------------------------------------------------------------------
def plot_waveforms(res, names, path: str | Path, t_skip: float = 0.5, title: str = ""):
    w = res.window(t_skip)
    fig, axes = _stack(len(names))
    for ax, n in zip(axes, names):
        scale, unit = display(res.unit(n))
        ax.plot(w.t, w[n] * scale, lw=0.6)
        ax.set_ylabel(f"{n}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
    return _save(fig, axes, "time [s]", title, path)


def plot_spectra(res, names, path: str | Path, t_skip: float = 0.5, fmax: float = 1000.0,
                 lines: dict[str, float] | None = None, title: str = ""):
    fig, axes = _stack(len(names))
    for ax, n in zip(axes, names):
        f, a = res.spectrum(n, t_skip)
        keep = (f > 0) & (f <= fmax)
        scale, unit = display(res.unit(n))
        ax.semilogy(f[keep], a[keep] * scale, lw=0.6)
        ax.set_ylabel(f"{n}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        for lab, fl in (lines or {}).items():
            if 0 < fl <= fmax:
                ax.axvline(fl, color="C3", lw=0.5, alpha=0.5)
                ax.text(fl, ax.get_ylim()[1], lab, fontsize=6, color="C3", rotation=90, va="top")
    return _save(fig, axes, "frequency [Hz]", title, path)


def _stack(n):
    """n axes stacked over a shared x axis (matplotlib without a display)."""
    fig, axes = _plt().subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    return fig, list(axes[:, 0])


def _save(fig, axes, xlabel, title, path):
    import matplotlib.pyplot as plt
    axes[-1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


# ---- shared by the figure set -----------------------------------------------------------------------

def fine_display(unit: str):
    """Display scale and unit for vibration amplitudes (um, urad, kN): the lines of interest are 0.01-100."""
    return {"m": (1e6, "µm"), "rad": (1e6, "µrad"), "N": (1e-3, "kN")}.get(unit, (1.0, unit))


def spread(values, gap: float, lo: float = -float("inf"), hi: float = float("inf")):
    """Positions for labels wanted at ``values`` (1-D, any order) moved apart so that neighbours are at
    least ``gap`` apart, each as close to its wish as the others allow, kept in [lo, hi] where room allows
    (a 1-D least-displacement packing: clusters of overlapping labels are centred on their wishes)."""
    import numpy as np
    v = np.asarray(values, dtype=float)
    order = np.argsort(v)
    want = v[order]
    # clusters: each a run of labels packed at the gap, centred on the mean of its wishes
    clusters = [[w] for w in want]
    starts = [w for w in want]
    changed = True
    while changed:
        changed = False
        k = 0
        while k < len(clusters) - 1:
            end_k = starts[k] + gap * (len(clusters[k]) - 1)
            if end_k + gap > starts[k + 1] + 1e-12:
                merged = clusters[k] + clusters[k + 1]
                n = len(merged)
                centre = float(np.mean(merged))
                clusters[k] = merged
                starts[k] = centre - gap * (n - 1) / 2
                del clusters[k + 1], starts[k + 1]
                changed = True
            else:
                k += 1
    pos = np.concatenate([s + gap * np.arange(len(c)) for s, c in zip(starts, clusters)]) if clusters else want
    if pos.size:
        if pos[0] < lo:
            pos = pos + (lo - pos[0])
        if pos[-1] > hi:
            pos = pos - min(pos[-1] - hi, max(0.0, pos[0] - lo))
    out = np.empty_like(pos)
    out[order] = pos
    return out
