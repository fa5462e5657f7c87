"""The parameter vector of a model and its roles: names and indices, checks, the vehicle of a
given p (validated, cached), actuator limits read from p, units, and which entries enter the
dynamics. A mixin of :class:`glider_casadi.dynamics.GliderModel`."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import parameters as parameters_mod
from glider_casadi.errors import ModelError, VehicleValidationError
from glider_casadi.names import INPUT_UNITS, OUTPUT_UNITS, STATE_UNITS, ModelUnits
from glider_casadi.vehicle import Vehicle
from glider_casadi.vehicle_checks import check_layout


class ParameterVector:
    """What a model knows about its parameter vector ``p`` (entries named ``param_names``)."""

    vehicle: Vehicle
    symbolic: str
    input_names: tuple[str, ...]
    param_names: tuple[str, ...]
    p: np.ndarray
    cache: dict[str, Any]
    f: ca.Function
    _param_position: dict[str, int]
    _limit_index: dict[str, tuple[int, ...]]

    def param_index(self, name: str) -> int:
        """Index of a parameter by dotted name (e.g. 'wing.root_chord')."""
        index = self._param_position.get(name)
        if index is None:
            raise ModelError(f"parameter {name!r} is not in this model; see model.param_names")
        return index

    def input_limits(self, p=None) -> dict[str, tuple[float, float]]:
        """Actuator ranges by input name [SI, rad], read from the parameter vector ``p``
        (default ``self.p``), so a vehicle varied through ``p`` has its own limits."""
        p = self.p if p is None else p
        return {
            name: (float(lo), float(hi))
            for name, (lo, hi) in zip(self.input_names, self.input_limit_entries(p), strict=True)
        }

    def input_limit_entries(self, p) -> list[tuple]:
        """(lower, upper) actuator bound of each input (``input_names`` order) as entries of ``p``
        (numbers, or CasADi expressions of a symbolic p)."""
        out = []
        for name in self.input_names:
            index = self._limit_index[name]
            out.append((p[index[0]], p[index[1]]) if len(index) == 2 else (-p[index[0]], p[index[0]]))
        return out

    def input_bounds(self, p=None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper actuator bounds as vectors in ``input_names`` order."""
        limits = self.input_limits(p)
        return (np.array([limits[n][0] for n in self.input_names]), np.array([limits[n][1] for n in self.input_names]))

    def value(self, name: str, p=None) -> float:
        """One named parameter [SI] of ``p`` (default ``self.p``), e.g. 'max_angle_of_attack'."""
        return float((self.p if p is None else p)[self.param_index(name)])

    def check_p(self, p) -> np.ndarray:
        """``p`` as a float vector of this model's length with finite entries (default ``self.p``)."""
        if p is None:
            return self.p
        if type(p) is np.ndarray and p.dtype == np.float64 and p.shape == self.p.shape and np.isfinite(p).all():
            return p  # the common case: a valid float vector, checked without conversions
        try:
            arr = np.asarray(p, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"p must be a vector of {len(self.param_names)} numbers, got {type(p).__name__}") from None
        if arr.shape != (len(self.param_names),):
            raise ModelError(f"p must have {len(self.param_names)} entries (model.param_names), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            bad = [self.param_names[i] for i in np.where(~np.isfinite(arr))[0][:5]]
            raise ModelError(f"p must be finite, got non-finite entries {bad}")
        return arr

    def vehicle_at(self, p=None) -> Vehicle:
        """The validated numeric vehicle of parameter vector ``p`` (cached for the last few p).

        Only what ``p`` changes is rebuilt and re-validated: the changed sub-structures run their
        own checks, and of the layout checks (:func:`~glider_casadi.vehicle_checks.check_layout`)
        those that read a changed part, when the model's own vehicle passes them all (else all)."""
        p = self.check_p(p)
        if p is self.p:
            return self.vehicle
        key = p.tobytes()
        cache = self.cache.setdefault("vehicle_at", {})
        vehicle = cache.get(key)
        if vehicle is None:  # rebuild (and validate) only what p changes
            names, tops = self.param_names, self._param_tops()
            changed = (p != self.p).nonzero()[0].tolist()
            vehicle = parameters_mod.with_changed_leaves(self.vehicle, {names[i]: float(p[i]) for i in changed})
            parts = {tops[i] for i in changed} if self._layout_ok() else None
            vehicle = check_layout(vehicle, numeric=True, changed=parts)
            if len(cache) > 64:
                cache.clear()
            cache[key] = vehicle
        return vehicle

    def _param_tops(self) -> tuple[str, ...]:
        """The top-level vehicle field of every entry of ``p`` ('wing' of 'wing.span')."""
        tops = self.cache.get("param_tops")
        if tops is None:
            tops = self.cache["param_tops"] = tuple(n.split(".")[0].split("[")[0] for n in self.param_names)
        return tops

    def _layout_ok(self) -> bool:
        """Whether the model's own vehicle passes every layout check (then a new p re-runs only
        the checks that read what it changes)."""
        ok = self.cache.get("layout_ok")
        if ok is None:
            try:
                check_layout(self.vehicle)
                ok = True
            except VehicleValidationError:
                ok = False
            self.cache["layout_ok"] = ok
        return ok

    def changed_parameters(self, p) -> dict[str, float]:
        """Entries of ``p`` that differ from the model's own vehicle, by dotted name."""
        p = self.check_p(p)
        return {self.param_names[i]: float(p[i]) for i in np.where(p != self.p)[0]}

    def describe_vehicle(self, p=None) -> str:
        """The vehicle's name, with the parameters ``p`` changes (e.g. 'utp-tapered [wing.taper=0.5]')."""
        changed = self.changed_parameters(p)
        if not changed:
            return self.vehicle.name
        items = [f"{k}={v:.6g}" for k, v in list(changed.items())[:4]]
        more = f", +{len(changed) - 4} more" if len(changed) > 4 else ""
        return f"{self.vehicle.name} [{', '.join(items)}{more}]"

    def parameters_of(self, vehicle: Vehicle) -> np.ndarray:
        """Parameter vector of another vehicle with this model's structure."""
        if parameters_mod.structure_key(vehicle) != parameters_mod.structure_key(self.vehicle):
            raise ModelError(
                f"vehicle '{vehicle.name}' does not have the structure of the model "
                f"built for '{self.vehicle.name}'; build a model for it"
            )
        return parameters_mod.parameter_values(vehicle)

    @property
    def units(self) -> ModelUnits:
        """SI units of every state, input, output and parameter."""
        return ModelUnits(
            dict(STATE_UNITS),
            {n: INPUT_UNITS[n] for n in self.input_names},
            dict(OUTPUT_UNITS),
            {n: parameters_mod.parameter_unit(n, self.vehicle) for n in self.param_names},
        )

    @property
    def parameter_roles(self) -> dict[str, str]:
        """Role of every entry of ``p``: 'dynamics' (enters f), 'limit' (actuator ranges and
        max_angle_of_attack: bounds of trims and optimisers) or 'metadata' (enters neither,
        e.g. the hull geometry of a K-coefficient vehicle or the movable mass's nominal position)."""
        if "parameter_roles" not in self.cache:
            sym = getattr(ca, self.symbolic)
            x, u, p = sym.sym("x", 12), sym.sym("u", len(self.input_names)), sym.sym("p", len(self.param_names))
            used = set(ca.jacobian(self.f(x, u, p), p).sparsity().get_col())
            limits = {name for name in self.param_names if name == "max_angle_of_attack"}
            limits.update(self.param_names[i] for idx in self._limit_index.values() for i in idx)
            self.cache["parameter_roles"] = {
                name: "dynamics" if i in used else "limit" if name in limits else "metadata"
                for i, name in enumerate(self.param_names)
            }
        return dict(self.cache["parameter_roles"])

    @property
    def dynamic_parameter_names(self) -> tuple[str, ...]:
        """The entries of ``p`` that enter the dynamics f (see :attr:`parameter_roles`)."""
        roles = self.parameter_roles
        return tuple(name for name in self.param_names if roles[name] == "dynamics")
