"""The model READMEs (``fmu_src/models/<Id>/README.md``, shipped in every FMU's documentation/): the part that
states facts of the code is generated from the code, so that it cannot go stale.

    python -m hgrbs_tools.models.readmes            # rewrite the generated part of every model README
    python -m hgrbs_tools.models.readmes --check    # exit 1 if a README differs from what the code gives

A README is hand-written prose (what the model is, its behaviour and limits, what the host needs) above the
line ``MARKER``; everything below it is generated: every variable of the FMU's table (name, causality, type,
unit, start, the range the model description declares, description), the default experiment
(``build.MODELS``) and the reference case (``references.CASES``).  ``check_prose`` reads the hand-written part:
every backticked dotted name that looks like a variable (``solver.ramp``, ``bearingJ.F_x``) must be one of
the model's variables.  tests/test_models.py runs both checks.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

MARKER = ("<!-- Generated from the code by `python -m hgrbs_tools.models.readmes` (tests/test_models.py checks it): edit "
          "the tables and the code, not the text below this line. -->")

# dotted names in prose that are not variables: modules, files, folders, hosts
_NOT_VARIABLES = re.compile(r"^(hgrbs|hgrbs_fmi|hgrbs_tools|docs|tests|resources|ssp|fmu_src|benchmarks|fmpy|"
                            r"libcosim|libcosimpy|pythonfmu|numba|numpy|scipy|rosco|pyconturb|build)\b|"
                            r"\.(py|md|csv|ssv|ssd|ssp|fmu|txt|nc|png|json|yaml|toml|IN|dbg|so)$|[ =(]")
_DOTTED = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_/]+)+)`")


def _num(x) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        if x == math.nextafter(0.0, 1.0):
            return "> 0"                       # an open bound at 0, declared as the smallest double
        return f"{x:.6g}"
    return str(x)


def _range(v) -> str:
    if v.type not in ("Real", "Integer") or (v.min is None and v.max is None):
        return ""
    lo = "-inf" if v.min is None else _num(v.min)
    hi = "inf" if v.max is None else _num(v.max)
    if lo == "> 0":
        return f"(0, {hi}]" if v.max is not None else "(0, inf)"
    return f"[{lo}, {hi}]"


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def generated(model_id: str) -> str:
    """The generated part of the README of ``model_id`` (after MARKER)."""
    from hgrbs_tools.build.fmus import MODELS, load_variables, model_script
    from hgrbs_tools.models.references import CASES, RTOL
    from hgrbs_fmi.value_references import committed_path

    table = load_variables(model_script(model_id))
    lines = [MARKER, "", "## Variables", "",
             f"Every variable of the model description, in value-reference order ({len(table)}):", "",
             "| value reference | name | causality | type | unit | start | range | description |",
             "|---|---|---|---|---|---|---|---|"]
    for vr, v in enumerate(table):
        start = "" if v.start is None else (v.start if v.type == "String" else _num(v.start))
        lines.append(f"| {vr} | `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | {_cell(start)} | "
                     f"{_range(v)} | {_cell(v.description)} |")
    exp = MODELS[model_id]
    lines += ["", "## Default experiment", "",
              f"Start {exp['startTime']:g} s, stop {exp['stopTime']:g} s, step {exp['stepSize']:g} s "
              "(the model description's DefaultExperiment)."]
    case = CASES.get(model_id)
    if case is not None:
        sv = ", ".join(f"`{k}` = {v!r}" for k, v in case["start_values"].items())
        sv = f" with the start values {sv}" if sv else ""
        cols = ", ".join(f"`{c}`" for c in case["outputs"])
        lines += ["", "## Reference result", "",
                  f"`reference.csv`: {case['stop']:g} s at the defaults{sv}, communication "
                  f"step {case['step']:g} s, the outputs {cols}, floats at full precision (`repr`). "
                  f"tests/test_models.py gates the BUILT FMU against it at {RTOL:g} of each column's "
                  "peak-to-peak. Regenerate (all models) with `PYTHONPATH=fmu_src python -m hgrbs_tools.models.references` "
                  "(`--check` compares only), and commit the CSVs alone, saying why the response changed."]
    vr_file = committed_path(model_id)
    from hgrbs_tools.common.paths import ROOT as root
    try:
        shown = vr_file.resolve().relative_to(root)
    except ValueError:
        shown = vr_file.name
    lines += ["", f"Value references are append-only: `{shown.as_posix() if hasattr(shown, 'as_posix') else shown}` "
                  "(docs/fmu.md).", ""]
    return "\n".join(lines)


def readme_path(model_id: str) -> Path:
    from hgrbs_tools.build.fmus import model_dir
    return model_dir(model_id) / "README.md"


def split(text: str) -> tuple[str, str | None]:
    """(hand-written part, generated part or None)."""
    i = text.find(MARKER)
    return (text, None) if i < 0 else (text[:i], text[i:])


def write(model_id: str) -> Path:
    p = readme_path(model_id)
    prose, _ = split(p.read_text(encoding="utf-8") if p.exists() else f"# {model_id}\n\n")
    p.write_text(prose.rstrip("\n") + "\n\n" + generated(model_id), encoding="utf-8")
    return p


def check_prose(model_id: str) -> list[str]:
    """Backticked dotted names of the hand-written part that look like variables and are not variables of
    the model (``bearingJ``/``gearK`` stand for every bearing/gear)."""
    from hgrbs_tools.build.fmus import load_variables, model_script
    names = {v.name for v in load_variables(model_script(model_id))}
    prose, _ = split(readme_path(model_id).read_text(encoding="utf-8"))
    bad = []
    for tok in _DOTTED.findall(prose):
        if _NOT_VARIABLES.search(tok):
            continue
        alts = [tok]
        if tok.startswith("bearingJ."):
            alts = [f"bearing{j}." + tok[len("bearingJ."):] for j in range(1, 5)]
        elif tok.startswith("gearK."):
            alts = [f"gear{k}." + tok[len("gearK."):] for k in (1, 2)]
        expanded = []
        for a in alts:                          # bearingJ.F_x/F_y/F_z: one name each
            head, _, tail = a.rpartition(".")
            expanded += [f"{head}.{t}" for t in tail.split("/")] if "/" in tail else [a]
        if not all(e in names for e in expanded):
            bad.append(tok)
    return bad


def check(model_id: str) -> list[str]:
    """What is wrong with the committed README of ``model_id`` (empty: nothing)."""
    p = readme_path(model_id)
    if not p.exists():
        return [f"{model_id}: no README.md"]
    _, gen = split(p.read_text(encoding="utf-8"))
    out = []
    if gen is None:
        out.append(f"{p}: no generated part (run python -m hgrbs_tools.models.readmes)")
    elif gen != generated(model_id):
        out.append(f"{p}: the generated part differs from the code (run python -m hgrbs_tools.models.readmes)")
    out += [f"{p}: `{t}` is not a variable of {model_id}" for t in check_prose(model_id)]
    return out


def main(argv=None) -> int:
    from hgrbs_tools.build.fmus import MODELS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 if a README is stale")
    args = ap.parse_args(argv)
    bad = []
    for m in MODELS:
        if args.check:
            bad += check(m)
        else:
            print(write(m))
            bad += [f"{readme_path(m)}: `{t}` is not a variable of {m}" for t in check_prose(m)]
    for b in bad:
        print(b, file=sys.stderr)
    return 1 if bad and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
