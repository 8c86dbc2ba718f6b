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


def save_png(fig, path, dpi: int = 80) -> Path:
    """Save and shrink: the PNG is re-encoded with an adaptive 128-colour palette (Pillow, which
    matplotlib already depends on), a 3-4x smaller file for line plots at no visible loss, so the committed
    figures stay under 300 kB."""
    from PIL import Image
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT)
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
