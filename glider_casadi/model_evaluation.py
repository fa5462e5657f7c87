"""Numeric evaluation of a model: named state and input vectors, xdot, the force residual and the
mass matrices at numbers, and the lock that serialises the solvers cached on a model. A mixin of
:class:`glider_casadi.dynamics.GliderModel`."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from glider_casadi.errors import ModelError
from glider_casadi.names import state_symbol
from glider_casadi.vehicle import Vehicle


def synchronized(function):
    """Run ``function(model, ...)`` holding the model's lock: cached CasADi solvers (IPOPT,
    integrators, evaluation buffers' owners) are not safe to run concurrently, so threads sharing
    a model take turns (re-entrant, so nested calls work). A first argument that is not a
    GliderModel (a Vehicle) runs unlocked: it builds its own model."""

    @functools.wraps(function)
    def locked(model, *args, **kwargs):
        lock = getattr(model, "lock", None)
        if lock is None:
            if not isinstance(model, (Vehicle, NumericEvaluation)):
                raise ModelError(
                    f"{function.__name__}: the first argument must be a GliderModel (gc.build_model(vehicle)) or "
                    f"a Vehicle, got {type(model).__name__}"
                )
            return function(model, *args, **kwargs)
        with lock:
            return function(model, *args, **kwargs)

    return locked


class NumericEvaluation:
    """Numbers from the model's CasADi functions (default parameters ``self.p``)."""

    vehicle: Vehicle
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    p: np.ndarray
    f: ca.Function
    F: ca.Function
    M: ca.Function
    M_acc: ca.Function

    def state_index(self, name: str) -> int:
        """Index of a state by Fossen symbol (``'u'``) or descriptive name (``'surge_velocity'``)."""
        return self.state_names.index(state_symbol(name))

    def input_index(self, name: str) -> int:
        """Index of an input by name."""
        if name not in self.input_names:
            raise ModelError(f"input must be one of {self.input_names} for vehicle '{self.vehicle.name}', got {name!r}")
        return self.input_names.index(name)

    def state_vector(self, **values: float) -> np.ndarray:
        """12-vector from named states (Fossen symbols or descriptive names); unnamed states are 0."""
        x = np.zeros(12)
        for name, value in values.items():
            x[self.state_index(name)] = value
        return x

    def nominal_inputs(self) -> dict[str, float]:
        """Neutral actuator settings: zero net buoyancy and flaps, movable mass at nominal."""
        nominal = {"net_buoyancy": 0.0, "roll_mass_angle": 0.0, "elevator": 0.0, "rudder": 0.0}
        if self.vehicle.mass.movable is not None:
            nominal["movable_mass_x"] = self.vehicle.mass.movable.x_nominal
        return {name: nominal[name] for name in self.input_names}

    def input_vector(self, **values: float) -> np.ndarray:
        """Input vector from named inputs; unnamed inputs take their nominal value."""
        u = self._nominal_vector.copy()
        for name, value in values.items():
            u[self.input_index(name)] = value
        return u

    @functools.cached_property
    def _nominal_vector(self) -> np.ndarray:
        """:meth:`nominal_inputs` as a vector (the vehicle does not change)."""
        return np.array(list(self.nominal_inputs().values()), dtype=float)

    def xdot(self, x, u, p=None) -> np.ndarray:
        """Numeric xdot for state x and input u (default parameters ``self.p``)."""
        return np.array(self.f(x, u, self.p if p is None else p)).ravel()

    def residual(self, x, u, p=None) -> np.ndarray:
        """Numeric force residual F [N, N m]."""
        return np.array(self.F(x, u, self.p if p is None else p)).ravel()

    def mass_matrix(self, u, p=None) -> np.ndarray:
        """Numeric 6x6 mass matrix M_RB + M_A."""
        return np.array(self.M(u, self.p if p is None else p))

    def acceleration_matrix(self, x, u, p=None) -> np.ndarray:
        """Numeric 6x6 matrix of nu_dot in M_acc nu_dot = F (mass matrix plus downwash lag)."""
        return np.array(self.M_acc(x, u, self.p if p is None else p))
