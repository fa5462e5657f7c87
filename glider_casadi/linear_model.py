"""The linear model xdot = A x + B u about a trim (:class:`LinearModel`), built by
:func:`glider_casadi.linearize.linearize` (12 states, or with the indicial lift states of
``unsteady_lift = "indicial"`` surfaces appended)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from glider_casadi.arguments import names_argument
from glider_casadi.dynamics import OUTPUT_NAMES, STATE_NAMES, flight_outputs
from glider_casadi.errors import LinearizationError
from glider_casadi.names import SYMBOL_OF_LABEL as LABELS_TO_SYMBOLS
from glider_casadi.names import state_symbol
from glider_casadi.trim import TrimPoint

if TYPE_CHECKING:
    import control


@dataclass(frozen=True)
class LinearModel:
    """xdot = A x + B u about a trim, in deviation variables.

    A (n x n), B (n x m) [SI]; state_names, input_names label rows/columns; reduction is one of
    ``REDUCTIONS``; trim is the equilibrium it was taken at. extra_states: the states beyond the
    12 of ``STATE_NAMES`` (the indicial lift states, e.g. ``wing.z1``) with their values at the
    operating point, ((name, value), ...); empty for the quasi-steady model.
    """

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    reduction: str
    trim: TrimPoint
    extra_states: tuple[tuple[str, float], ...] = ()

    @property
    def operating_state(self) -> tuple[tuple[str, ...], np.ndarray]:
        """All state names (``STATE_NAMES`` and the extra states) and their values at the
        operating point (the trim's state and the extra states' steady values)."""
        names = STATE_NAMES + tuple(n for n, _ in self.extra_states)
        return names, np.concatenate([self.trim.x, [v for _, v in self.extra_states]])

    def __repr__(self) -> str:
        """One line: size, names and the trim it was taken at (no matrices)."""
        return (
            f"LinearModel({self.reduction}, {len(self.state_names)} states {list(self.state_names)}, "
            f"inputs {list(self.input_names)}, at {self.name}; max Re(eig) {self.eigenvalues().real.max():.4g} 1/s)"
        )

    @property
    def name(self) -> str:
        """The vehicle and trim, e.g. 'utp-tapered glide gamma=-25.00deg V=0.3000m/s'."""
        t = self.trim
        turn = f" R={t.turn_radius:.4g}m" if t.turn_radius is not None else ""
        return f"{t.vehicle_name} {t.kind} gamma={math.degrees(t.flight_path_angle):.2f}deg V={t.speed:.4f}m/s{turn}"

    @property
    def system_name(self) -> str:
        """:attr:`name` without '.' (python-control reserves it for subsystem signals): the
        flight-path angle in degrees and arc minutes, the speed in mm/s and the turn radius in
        mm, e.g. 'utp-tapered glide gamma=-25deg V=300mm/s' or 'gamma=-25deg30min'."""
        t = self.trim
        minutes = round(abs(math.degrees(t.flight_path_angle)) * 60)
        sign = "-" if t.flight_path_angle < 0 and minutes else ""
        angle = f"{sign}{minutes // 60}deg" + (f"{minutes % 60:02d}min" if minutes % 60 else "")
        turn = f" R={round(1000 * t.turn_radius)}mm" if t.turn_radius is not None else ""
        return f"{t.vehicle_name} {t.kind} gamma={angle} V={round(1000 * t.speed)}mm/s{turn}".replace(".", "_")

    def to_statespace(self, outputs: Sequence[str] | None = None) -> control.StateSpace:
        """python-control StateSpace in deviation variables: x - x_trim, u - u_trim and
        y - y_trim, named :attr:`system_name` (python-control names take no '.'), with states and inputs
        named (an indicial lift state 'wing.z1' as 'wing_z1'). ``outputs``: names among the
        states and the flight outputs ``OUTPUT_NAMES`` (default: the states). The trim is
        kept as ``sys.operating_point`` (``control.OperatingPoint`` of absolute x, u, y) and ``sys.trim``."""
        import control  # imported on use: python-control takes about a second to import

        # states may be named by either label (Fossen symbol or descriptive name)
        if outputs is not None:
            outputs = names_argument(outputs, "outputs", LinearizationError)
        outputs = list(self.state_names) if outputs is None else [LABELS_TO_SYMBOLS.get(o, o) for o in outputs]
        known = list(self.state_names) + list(OUTPUT_NAMES)
        bad = [o for o in outputs if o not in known]
        if bad or not outputs or len(set(outputs)) != len(outputs):
            raise LinearizationError(f"outputs must be distinct names among {known}, got {outputs}")
        full_names, x_full = self.operating_state
        idx = [full_names.index(s) for s in self.state_names]
        y_full, jac = (np.array(v) for v in _output_jacobian()(self.trim.x))
        jac = np.hstack([jac, np.zeros((jac.shape[0], len(self.extra_states)))])  # (outputs: of the 12 only)
        rows, values = [], []
        for name in outputs:
            if name in self.state_names:
                rows.append(np.eye(len(idx))[self.state_names.index(name)])
                values.append(x_full[full_names.index(name)])
            else:
                k = OUTPUT_NAMES.index(name)
                missing = [full_names[j] for j in np.nonzero(jac[k])[0] if j not in idx]
                if missing:
                    raise LinearizationError(
                        f"output {name!r} depends on {missing}, which the {self.reduction} "
                        f"model does not have; use reduce='full' or 'reduced'"
                    )
                rows.append(jac[k, idx])
                values.append(y_full[k, 0])
        sys = control.ss(
            self.A,
            self.B,
            np.array(rows),
            np.zeros((len(outputs), len(self.input_names))),
            states=[n.replace(".", "_") for n in self.state_names],  # (python-control: no '.', 'wing.z1' -> 'wing_z1')
            inputs=list(self.input_names),
            outputs=[n.replace(".", "_") for n in outputs],
            name=self.system_name,
        )
        sys.operating_point = control.OperatingPoint(
            x_full[idx], self.trim.u[[self.trim.input_names.index(n) for n in self.input_names]], np.array(values)
        )
        sys.trim = self.trim
        return sys

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    def state_index(self, name: str) -> int:
        """Row of a state named by Fossen symbol (``'q'``) or descriptive name (``'pitch_rate'``),
        or an extra state's name (``'wing.z1'``)."""
        if isinstance(name, str) and name in self.state_names:
            return self.state_names.index(name)
        symbol = state_symbol(name, LinearizationError)
        if symbol not in self.state_names:
            raise LinearizationError(f"state must be one of {self.state_names}, got {name!r}")
        return self.state_names.index(symbol)


@functools.cache
def _output_jacobian() -> ca.Function:
    """x -> (y, dy/dx) of the flight outputs (they depend on the state only)."""
    x = ca.SX.sym("x", 12)
    y = flight_outputs(x)
    return ca.Function("output_jacobian", [x], [y, ca.jacobian(y, x)])


__all__ = ["LinearModel"]
