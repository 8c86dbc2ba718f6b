"""Results: plain arrays in a small object, with plotting methods beside it (not in the physics)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dofs import OUTPUT_UNITS


@dataclass
class Result:
    t: np.ndarray                  # [s]
    data: np.ndarray               # (len(t), len(names))
    names: tuple[str, ...]
    params: object = None
    u: np.ndarray | None = None
    y_final: np.ndarray | None = field(default=None, repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self.names.index(name)]

    signal = __getitem__

    def unit(self, name: str) -> str:
        return OUTPUT_UNITS.get(name, "")

    def window(self, t_skip: float = 0.5) -> "Result":
        keep = self.t >= self.t[0] + t_skip - 1e-12
        return Result(self.t[keep], self.data[keep], self.names, self.params, self.u, self.y_final)

    def spectrum(self, name: str, t_skip: float = 0.5, window: str = "hann"):
        from .analysis import amplitude_spectrum
        w = self.window(t_skip)
        return amplitude_spectrum(w[name], w.t[1] - w.t[0], window=window)

    def to_csv(self, path: str | Path, names=None) -> Path:
        names = list(names or self.names)
        cols = [self.names.index(n) for n in names]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = "time," + ",".join(names)
        np.savetxt(path, np.column_stack([self.t, self.data[:, cols]]), delimiter=",", header=header,
                   comments="", fmt="%.10g")
        return path

    # ---- plots -------------------------------------------------------------------------------------
    def plot_waveforms(self, names, path: str | Path, t_skip: float = 0.5, title: str = ""):
        w = self.window(t_skip)
        fig, axes = _stack(len(names))
        for ax, n in zip(axes, names):
            scale, unit = _display_scale(self.unit(n))
            ax.plot(w.t, w[n] * scale, lw=0.6)
            ax.set_ylabel(f"{n}\n[{unit}]", fontsize=8)
            ax.grid(alpha=0.3)
        return _save(fig, axes, "time [s]", title, path)

    def plot_spectra(self, names, path: str | Path, t_skip: float = 0.5, fmax: float = 1000.0,
                     lines: dict[str, float] | None = None, title: str = ""):
        fig, axes = _stack(len(names))
        for ax, n in zip(axes, names):
            f, a = self.spectrum(n, t_skip)
            keep = (f > 0) & (f <= fmax)
            scale, unit = _display_scale(self.unit(n))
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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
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


def _display_scale(unit: str):
    if unit == "m":
        return 1e6, "µm"
    if unit == "N":
        return 1e-3, "kN"
    if unit == "rad":
        return 1e3, "mrad"
    return 1.0, unit
