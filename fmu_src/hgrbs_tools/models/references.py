"""The committed reference results of the models: ``fmu_src/models/<Id>/reference.csv``.

    python -m hgrbs_tools.models.references                 # build every FMU (temp dir), run, write every CSV
    python -m hgrbs_tools.models.references --check         # run and compare with the committed CSVs (exit 1 if off)
    python -m hgrbs_tools.models.references --fmu-dir build --models HelicalGearStage     # prebuilt FMUs, one model

Each model has one case (``CASES``, from its folder's ``model.json``): the defaults (plus the listed start values), a fixed communication step,
a few outputs, run through fmpy's ``simulate_fmu`` on the BUILT FMU.  The CSV holds ``time`` and the outputs
at every communication point, each float written with ``repr`` (shortest round-trip, full precision).
``tests/test_models.py`` gates every built FMU against its CSV at ``RTOL`` of each column's peak-to-peak
(``compare``).  A changed reference is a reviewed commit of its own: regenerate, look at ``git diff --stat``
and the ``--check`` deviations printed before, and commit the CSVs alone saying why the response changed.
"""
from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

import numpy as np

from hgrbs_tools.build.fmus import MODEL_FILES, MODELS, build_model, model_dir

RTOL = 1e-6          # of each column's peak-to-peak (its largest |value| when the column is constant)

# model identifier -> the case (models/<Id>/model.json "reference": why, stop time, communication step,
# start values, outputs)
CASES = {m: dict(f["reference"]) for m, f in MODEL_FILES.items() if "reference" in f}


class ReferenceError(RuntimeError):
    pass


def reference_path(model_id: str) -> Path:
    return model_dir(model_id) / "reference.csv"


def simulate(model_id: str, fmu: Path) -> tuple[list[str], np.ndarray]:
    """Run the case of ``model_id`` on the built ``fmu``; returns (column names, data with time first)."""
    from fmpy import simulate_fmu
    case = CASES[model_id]
    messages = []
    res = simulate_fmu(str(fmu), stop_time=case["stop"], step_size=case["step"], output_interval=case["step"],
                       output=list(case["outputs"]), start_values=dict(case["start_values"]),
                       debug_logging=True, logger=lambda *a: messages.append(a[-1]))
    from hgrbs_tools.hosts.fmpy_host import rearm_logger_proxy
    rearm_logger_proxy()                     # simulate_fmu pointed fmpy's logger proxy at its own logger
    n = int(round(case["stop"] / case["step"])) + 1
    if len(res) != n or abs(res["time"][-1] - case["stop"]) > 1e-9 * case["stop"]:
        raise ReferenceError(f"{model_id}: the run ended at t = {res['time'][-1]:.9g} s of {case['stop']:g} s "
                             f"({len(res)} of {n} points); FMU messages: {messages[-5:]}")
    cols = ["time", *case["outputs"]]
    return cols, np.column_stack([np.asarray(res[c], dtype=float) for c in cols])


def write(path: Path, cols: list[str], data: np.ndarray) -> Path:
    with Path(path).open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for row in data:
            w.writerow([repr(float(x)) for x in row])
    return Path(path)


def read(path: Path) -> tuple[list[str], np.ndarray]:
    with Path(path).open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]], dtype=float)


def compare(model_id: str, cols: list[str], data: np.ndarray, path: Path | None = None) -> dict[str, float]:
    """Deviation of a run from the committed reference, per column, in units of its scale (peak-to-peak;
    the largest |value| for a constant column): {column: deviation}.  Raises ReferenceError when the
    columns or the time grid differ."""
    ref_cols, ref = read(path or reference_path(model_id))
    if ref_cols != cols:
        raise ReferenceError(f"{model_id}: columns {cols} differ from the reference's {ref_cols}")
    if ref.shape != data.shape or np.max(np.abs(ref[:, 0] - data[:, 0])) > 1e-12:
        raise ReferenceError(f"{model_id}: time grid {data.shape} differs from the reference's {ref.shape}")
    out = {}
    for j, c in enumerate(cols[1:], start=1):
        scale = float(np.ptp(ref[:, j])) or float(np.max(np.abs(ref[:, j]))) or 1.0
        out[c] = float(np.max(np.abs(data[:, j] - ref[:, j]))) / scale
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", choices=list(CASES), default=list(CASES), help="default: all")
    ap.add_argument("--fmu-dir", type=Path, help="use the FMUs in this folder (default: build them afresh)")
    ap.add_argument("--check", action="store_true", help="compare with the committed CSVs, write nothing")
    args = ap.parse_args(argv)
    missing = [m for m in CASES if m not in MODELS]
    if missing:
        raise ReferenceError(f"cases for unknown models {missing}")
    bad = 0
    with tempfile.TemporaryDirectory(prefix="hgrbs_references_") as tmp:
        for m in args.models:
            fmu = args.fmu_dir / f"{m}.fmu" if args.fmu_dir else build_model(m, Path(tmp))
            cols, data = simulate(m, fmu)
            p = reference_path(m)
            if p.exists():
                try:
                    dev = compare(m, cols, data)
                    worst = max(dev, key=dev.get)
                    ok = dev[worst] <= RTOL
                    print(f"{m}: largest deviation from the committed reference {dev[worst]:.3g} of peak-to-peak "
                          f"({worst}) -> {'same' if ok else 'CHANGED'}")
                except ReferenceError as exc:
                    ok = False
                    print(f"{m}: {exc}")
                bad += not ok
            else:
                print(f"{m}: no committed reference yet")
                bad += 1
            if not args.check:
                print(f"  wrote {write(p, cols, data)} ({len(data)} rows: {', '.join(cols[1:])})")
    return 1 if args.check and bad else 0


if __name__ == "__main__":
    sys.exit(main())
