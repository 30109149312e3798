"""The outcome of a simulation: :class:`SimulationResult` (states, outputs, inputs, bond
signals, a status that says whether and where it failed)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .compile import CompiledModel
from .errors import SimulationError, UnknownElementError


@dataclass
class SimulationResult:
    """The outcome of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
    y : ndarray, shape (n_states, n_t)
        The **states**, as in SciPy's ``solve_ivp`` (``y`` is SciPy's name for the
        solution); ``x`` is the same array under the control-theory name. The model's
        outputs (the ``y`` of ``y = g(x, u)`` in the docs) are :attr:`outputs`, never
        ``y``.
    outputs : ndarray, shape (n_outputs, n_t)
        Evaluated from the states on first access (``None`` given: computed lazily).
    u : ndarray, shape (n_inputs, n_t)
        The inputs as applied.
    status : int
        0 finished, -1 solver failure, 1 diverged.
    message : str
    t_stop : float
        Last time reached with valid data.
    """

    t: np.ndarray
    y: np.ndarray
    _outputs: np.ndarray | None
    u: np.ndarray
    state_names: list[str]
    output_names: list[str]
    input_names: list[str]
    status: int
    message: str
    method: str
    model: CompiledModel | None = field(default=None, repr=False)
    wall_time: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict)
    quadratures: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def outputs(self) -> np.ndarray:
        """The outputs over time, shape (n_outputs, n_t)."""
        if self._outputs is None:
            m = self.model
            if m is None or not self.output_names:
                self._outputs = np.zeros((len(self.output_names), self.t.size))
            else:
                gfun = m.g.map(self.t.size)
                self._outputs = gfun(self.y, self.u, self.t[None, :], m.param_values).full() \
                    .reshape(len(self.output_names), self.t.size)
        return self._outputs

    @property
    def x(self) -> np.ndarray:
        return self.y

    @property
    def t_stop(self) -> float:
        return float(self.t[-1]) if self.t.size else float("nan")

    def raise_for_status(self) -> None:
        """Raise :class:`SimulationError` if the run did not finish."""
        if not self.success:
            raise SimulationError(self.message)

    def __getitem__(self, name: str) -> np.ndarray:
        """Any signal by name: a state, output, input, ``e:BOND``, ``f:BOND``, ``P:BOND``.

        A state may also be named by its element or integrator (``theta`` for the state
        ``x_theta``, ``m`` for ``p_m``), as expressions name it.
        """
        if name in self.output_names:
            return self.outputs[self.output_names.index(name)]
        if name in self.state_names:
            return self.y[self.state_names.index(name)]
        if name in self.input_names:
            return self.u[self.input_names.index(name)]
        if self.model is not None and name[:2] not in ("e:", "f:", "P:"):
            try:
                return self.y[self.model.state_index(name)]
            except UnknownElementError:
                pass
        if name[:2] in ("e:", "f:", "P:") and self.model is not None:
            e, f = self.bond_signals()
            names = self.model.system.bond_names
            if name[2:] in names:
                i = names.index(name[2:])
                return {"e": e[i], "f": f[i], "P": e[i] * f[i]}[name[0]]
        def brief(xs: list[str]) -> str:
            return ", ".join(xs[:8]) + (" ..." if len(xs) > 8 else "") if xs else "none"

        raise UnknownElementError(
            f"no signal {name!r} in this result; states: {brief(self.state_names)}; "
            f"outputs: {brief(self.output_names)}; inputs: {brief(self.input_names)}",
            elements=[name])

    def bond_signals(self) -> tuple[np.ndarray, np.ndarray]:
        """Efforts and flows of every bond over time, shape (n_bonds, n_t) each."""
        if self.model is None:
            raise SimulationError("this result does not keep its model")
        if "_bonds" not in self.stats:
            fn = self.model.bond_function().map(self.t.size)
            e, f = fn(self.y, self.u, self.t[None, :], self.model.param_values)
            self.stats["_bonds"] = (np.asarray(e), np.asarray(f))
        return self.stats["_bonds"]

    def bond_power(self) -> dict[str, np.ndarray]:
        """Power ``e * f`` on every bond (positive along its half-arrow)."""
        e, f = self.bond_signals()
        assert self.model is not None
        return {n: e[i] * f[i] for i, n in enumerate(self.model.system.bond_names)}

    def to_pandas(self) -> Any:
        """A DataFrame indexed by time with a column per state, output and input."""
        import pandas as pd

        data: dict[str, np.ndarray] = {}
        for names, arr in ((self.state_names, self.y), (self.output_names, self.outputs),
                           (self.input_names, self.u)):
            for i, n in enumerate(names):
                data.setdefault(n, arr[i])
        df = pd.DataFrame(data, index=pd.Index(self.t, name="t"))
        df.attrs.update(status=self.status, message=self.message, method=self.method)
        return df

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with one variable per signal and the status as attributes."""
        import xarray as xr

        return xr.Dataset.from_dataframe(self.to_pandas()).assign_attrs(
            status=self.status, message=self.message, method=self.method)

    def to_csv(self, path: str) -> None:
        """Write every signal as CSV (the first line comments status and message)."""
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(f"# status={self.status} method={self.method} message={self.message}\n")
            self.to_pandas().to_csv(fh)


__all__ = ["SimulationResult"]
