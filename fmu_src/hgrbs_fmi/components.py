"""The slave base of the drivetrain components (``hgrbs.turbine``: wind, rotor, generator): a
``TurbineComponentSlave`` is a ``Slave`` over one physics object, its table built by ``variables`` from the
component's rule rows."""
from __future__ import annotations

from .slave import Slave, SlaveError, spec_var
from .variables import Var


def variables(inputs, outputs, params) -> list[Var]:
    """Rows of a drivetrain component: ``inputs`` (name, unit, start, description), ``outputs`` (name, unit,
    description), ``params`` its rule rows (hgrbs.turbine tables)."""
    rows = [Var(n, "input", "continuous", "Real", float(s), u, description=d) for n, u, s, d in inputs]
    rows += [Var(n, "output", "continuous", "Real", None, u, description=d) for n, u, d in outputs]
    return rows + [spec_var(p, "parameter") for p in params]


_OUT = 1


class TurbineComponentSlave(Slave):
    """A slave over one ``hgrbs.turbine`` class.  Subclasses set ``VARIABLES``, ``PARAMS`` (the
    component's ParamSpec table), ``COMPONENT`` (its name in messages) and implement ``make(params)``,
    ``start(obj, inputs)``, ``step(obj, t, dt, inputs)``, ``outputs(obj, inputs) -> dict`` and the state
    adapters ``physics_state(obj) -> JSON-able`` / ``restore_physics(obj, data)``.

    The physics object is built at exitInitializationMode from the parameters set before.  In initialization
    mode the outputs follow the values set (a throw-away object, built when an output is read after a
    change), so a master that iterates initial values starts its loop consistent.  After it, an input set
    between steps reaches the direct-feedthrough outputs on the next read."""

    PARAMS: tuple = ()
    COMPONENT = "component"

    def setup(self):
        t = self._table
        self._specs = {p.name: p for p in self.PARAMS}
        self._in = [i for i, v in enumerate(t) if v.causality == "input"]
        self._outs = [i for i, v in enumerate(t) if v.causality == "output"]
        self._params = [i for i, v in enumerate(t) if v.causality == "parameter"]
        self._needs[self._outs] = _OUT
        self._obj = None
        self._stale = _OUT

    def spec_of(self, name):
        return self._specs.get(name)

    def _param_dict(self):
        return {self._table[i].name: self.value(self._table[i].name) for i in self._params}

    def _input_dict(self):
        return {self._table[i].name: float(self._values[i]) for i in self._in}

    def _write(self, out: dict):
        for i in self._outs:
            self._values[i] = float(out[self._table[i].name])

    def _new_object(self):
        hg = self._hg
        try:
            params = hg.turbine.check_params(self.PARAMS, self._param_dict(), self.COMPONENT)
            return self.make(params)
        except hg.ParameterError as exc:
            raise SlaveError(str(exc)) from None

    def changed(self, i):
        self._stale |= _OUT           # outputs follow inputs (feedthrough) and, before init, parameters

    def refresh(self, need):
        self._stale &= ~_OUT
        inp = self._input_dict()
        if self._initialized:
            self._write(self.outputs(self._obj, inp))
            return
        try:                          # initialization mode: a throw-away object of the current values
            obj = self._new_object()
            self.start(obj, inp)
            self._write(self.outputs(obj, inp))
        except Exception:
            pass                      # an invalid value is reported when the host leaves initialization

    def initialize(self):
        self._obj = self._new_object()
        inp = self._input_dict()
        self.start(self._obj, inp)
        self._write(self.outputs(self._obj, inp))
        self._stale &= ~_OUT

    def advance(self, t, dt):
        inp = self._input_dict()
        self.step(self._obj, float(t), float(dt), inp)
        self._write(self.outputs(self._obj, inp))
        self._stale &= ~_OUT

    def get_state(self):
        return None if self._obj is None else self.physics_state(self._obj)

    def set_state(self, data):
        self._stale = 0
        if data is None:
            self._obj = None
            self._stale = _OUT
            return
        self._obj = self._new_object()            # from the restored parameters, then its state
        self.restore_physics(self._obj, data)

    # ---- the component ----------------------------------------------------------------------------------
    def make(self, params):
        raise NotImplementedError

    def start(self, obj, inputs):
        pass

    def step(self, obj, t, dt, inputs):
        raise NotImplementedError

    def outputs(self, obj, inputs) -> dict:
        raise NotImplementedError

    def physics_state(self, obj):
        raise NotImplementedError

    def restore_physics(self, obj, data) -> None:
        raise NotImplementedError
