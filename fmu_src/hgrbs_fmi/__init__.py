"""hgrbs_fmi: the FMI layer shared by this project's pythonfmu slaves.

- ``Var`` (variables.py): the module-level metadata table every slave script declares as ``VARIABLES``;
- ``start(__file__)``: the one start-up call of every model script;
- ``slave.Slave``: the one slave base every FMU's script subclasses (``components.TurbineComponentSlave`` for the
  drivetrain components); ``value_references.committed_order``: a table in its committed value-reference
  order (the model folder's ``value_references.csv``, append-only);
- ``register_all(slave, VARIABLES, getter, setter)``: the one registration loop (the base runs it);
- ``physics.load_hgrbs(resources_dir)``: where every slave's physics package comes from (a stable per-user
  copy of the packaged ``hgrbs``, so numba's cache survives extraction folders; one ``hgrbs`` per process);
  ``physics.mismatch(hgrbs, resources_dir)``: how an ``hgrbs`` the host imported before differs from it.

``register_all`` imports pythonfmu when called; ``slave`` imports it at import (it ships in the FMU).

Python keeps ONE ``hgrbs_fmi`` per process, imported from the first FMU's resources folder, and hosts delete
an FMU's extraction folder when they are done with it (fmpy's ``simulate_fmu`` does).  :func:`attach` (called
by every script at import and by the slave base for every instance, with the FMU's own resources folder)
points the package at the live folder, so a submodule first imported by a later FMU (``gear_stage`` for the
drivetrain variant after a drivetrain component, say) is found there.
"""
from __future__ import annotations

import os
from pathlib import Path

from .variables import Var

__all__ = ["Var", "register_all", "escape_log", "attach", "start"]


def attach(resources_dir) -> None:
    """Make ``resources_dir/hgrbs_fmi`` (an FMU's live resources) the first place this package's
    not-yet-imported submodules and its value-reference lists are read from; folders that are gone are
    dropped from the package path.  Never raises."""
    try:
        if resources_dir is None:
            return
        d = Path(resources_dir) / "hgrbs_fmi"
        if not d.is_dir():
            return
        here = str(d)
        path = [p for p in __path__ if p != here and os.path.isdir(p)]
        __path__[:] = [here] + path
    except Exception:
        pass


def start(script):
    """The one start-up call of every model script (``hg = hgrbs_fmi.start(__file__)``, before anything
    imports ``hgrbs``): this FMU's live resources first on the package path (``attach``), the model's committed
    value references registered from the script's folder (``value_references``), and the physics package
    loaded from there (``physics.load_hgrbs``); returns ``hgrbs``."""
    folder = Path(script).resolve().parent
    attach(folder)
    from .value_references import register_folder
    register_folder(Path(script).stem, folder)
    from .physics import load_hgrbs
    return load_hgrbs(folder)


def escape_log(msg: str) -> str:
    """FMI hosts pass log messages to printf-style loggers: a bare '%' would be read as a conversion."""
    return str(msg).replace("%", "%%")


def register_all(slave, variables, getter=None, setter=None) -> dict[str, int]:
    """Register every ``Var`` of ``variables`` on the pythonfmu ``slave`` in table order; returns
    ``{name: value_reference}``.  ``getter(i, var)``/``setter(i, var)`` return the callables for row i
    (default: attributes of the slave named like the variable, as pythonfmu does)."""
    from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Variability
    from pythonfmu.variables import Boolean, Integer, Real, String

    kinds = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
    refs = {}
    for i, v in enumerate(variables):
        kw = dict(causality=getattr(Fmi2Causality, v.causality), variability=getattr(Fmi2Variability, v.variability),
                  description=v.description or None)
        if v.initial is not None:
            kw["initial"] = getattr(Fmi2Initial, v.initial)
        if getter is not None:
            kw["getter"] = getter(i, v)
        if setter is not None and v.causality in ("parameter", "input"):
            kw["setter"] = setter(i, v)
        var = kinds[v.type](v.name, start=v.start, **kw)
        slave.register_variable(var, nested=False)
        refs[v.name] = var.value_reference
    return refs
