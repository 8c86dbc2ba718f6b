"""Results: plain arrays in a small object.  Plots over them live with the tools (``hgrbs_tools.common.plotting``),
not in the physics package."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dofs import DRIVETRAIN_OUTPUT_UNITS, OUTPUT_UNITS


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
        return OUTPUT_UNITS.get(name) or DRIVETRAIN_OUTPUT_UNITS.get(name, "")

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
