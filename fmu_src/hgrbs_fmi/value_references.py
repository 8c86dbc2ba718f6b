"""The committed value references of each model: ``fmu_src/models/<Id>/value_references.csv`` (append-only),
shipped beside the model's script in its FMU (``resources/value_references.csv``).

A row's value reference is its index in the slave's table (pythonfmu numbers variables in registration order),
so a slave script orders its table with :func:`committed_order`: the committed names at their committed
numbers, then every other row in table order.  A variable is never removed and its number never reused.

Where a model's list is read: the folder its script registered at import (``hgrbs_fmi.start``, the FMU's
live resources folder, or the model folder in the source tree), else the model folder of the source tree.
A registered list is read once, at registration: hosts delete an FMU's extraction folder when they are done
with it, and a later instance in the same process reuses the imported script.
"""
from __future__ import annotations

import csv
from pathlib import Path

from .variables import Var

VR_FILE = "value_references.csv"
_SOURCE_MODELS = Path(__file__).resolve().parent.parent / "models"     # fmu_src/models in the source tree
_FOLDERS: dict[str, Path] = {}
_COMMITTED: dict[str, list[dict]] = {}


def register_folder(model_id: str, folder: Path) -> None:
    """The folder of ``model_id``'s script (which holds its list); its list is read now."""
    folder = Path(folder)
    _FOLDERS[model_id] = folder
    p = folder / VR_FILE
    if p.is_file():
        _COMMITTED[model_id] = _read(p)


def committed_path(model_id: str) -> Path:
    folder = _FOLDERS.get(model_id)
    if folder is None or not folder.is_dir():        # none, or an extraction folder deleted since
        folder = _SOURCE_MODELS / model_id
    return folder / VR_FILE


def _read(p: Path) -> list[dict]:
    with p.open(newline="", encoding="utf-8") as f:
        rows = [{"name": r["name"], "valueReference": int(r["valueReference"]), "causality": r["causality"]}
                for r in csv.DictReader(f)]
    if [r["valueReference"] for r in rows] != list(range(len(rows))):
        raise ValueError(f"{p}: value references must be 0, 1, 2, ... in file order")
    return rows


def read_committed(model_id: str) -> list[dict]:
    """Rows (name, valueReference, causality) of the committed list; [] when there is none yet."""
    p = committed_path(model_id)
    if p.is_file():          # the file, when present: a regeneration in this process sees its own edits
        return _read(p)
    return list(_COMMITTED.get(model_id, []))


def committed_order(model_id: str, rows) -> list[Var]:
    """``rows`` reordered: the committed names at their committed value references, then every other row in
    table order.  A committed name missing from ``rows`` is an error (value references are append-only)."""
    rows = list(rows)
    by_name = {v.name: v for v in rows}
    committed = read_committed(model_id)
    missing = [r["name"] for r in committed if r["name"] not in by_name]
    if missing:
        raise ValueError(f"{model_id}: committed variables {missing} are not in the table; value references "
                         f"are append-only ({committed_path(model_id)})")
    names = {r["name"] for r in committed}
    return [by_name[r["name"]] for r in committed] + [v for v in rows if v.name not in names]


def write_committed(model_id: str, table, path: Path | None = None, renumber: bool = False) -> Path:
    """Append the rows of ``table`` not yet committed (the committed ones must lead the table, unchanged).
    ``renumber``: write the table's order as it is, for a deliberate interface change of a component (its
    own reviewed commit); never for the gear stage FMUs, whose references hosts and SSP files hold."""
    committed = [] if renumber else read_committed(model_id)
    for r, v in zip(committed, table):
        if r["name"] != v.name:
            raise ValueError(f"{model_id}: {v.name!r} sits at committed value reference {r['valueReference']} "
                             f"of {r['name']!r}")
    p = Path(path) if path is not None else committed_path(model_id)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["name", "valueReference", "causality"])
        for i, v in enumerate(table):
            w.writerow([v.name, i, v.causality])
    return p
