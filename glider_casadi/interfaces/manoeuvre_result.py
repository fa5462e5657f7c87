"""The result of an optimal manoeuvre and the pieces the 12-state and the moving-mass
collocations share (:mod:`glider_casadi.interfaces.manoeuvre`,
:mod:`glider_casadi.interfaces.moving_mass_manoeuvre`)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.simulate import SimulationResult
from glider_casadi.trim import TrimPoint

# typical magnitudes of the 12 states for scaling and for the verification error [SI]
STATE_SCALE = np.array([10.0, 10.0, 10.0, 0.5, 0.5, 0.5, 0.3, 0.05, 0.05, 0.05, 0.05, 0.05])
# steady variables that the end trim fixes (position and heading are free at the end)
END_STATES = (3, 4, 6, 7, 8, 9, 10, 11)


@dataclass(frozen=True)
class ManoeuvreResult:
    """An optimal manoeuvre from ``start`` to ``end``.

    t (N+1) interval boundaries [s]; x (N+1 x 12) collocation states there; u (N x m) the input
    held over each interval; duration [s]; objective 'time' or 'energy' and its value (s or J);
    pump_energy_J, the hydraulic work of the buoyancy pump g (D0 + D) dm (pumping to the lighter
    side); simulation: ``simulate`` of the inputs from start.x; max_deviation: the largest scaled
    difference between simulation and collocation at the interval boundaries (scales
    ``STATE_SCALE``); end_deviation: the same for the end trim's steady states; rate_limits
    applied [SI/s]; substeps: collocation elements per interval; p; solver status, iterations and solve_time_s.

    input_names: names of the columns of u; objective_value: the optimal objective (duration [s] or
    pump work [J]).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    input_names: tuple[str, ...]
    duration: float
    objective: str
    objective_value: float
    pump_energy_J: float
    simulation: SimulationResult
    max_deviation: float
    end_deviation: float
    rate_limits: dict[str, float]
    substeps: int
    start: TrimPoint
    end: TrimPoint
    p: np.ndarray
    status: str
    iterations: int
    solve_time_s: float

    def __repr__(self) -> str:
        """One line: duration, objective, intervals and the re-simulation check (no arrays)."""
        return (
            f"ManoeuvreResult({self.objective}: {self.objective_value:.6g}, duration {self.duration:.4g} s, "
            f"{len(self.u)} intervals, pump work {self.pump_energy_J:.4g} J, max scaled deviation "
            f"{self.max_deviation:.2g}; {self.status}, {self.iterations} iterations)"
        )

    def input(self, name: str) -> np.ndarray:
        """The held inputs of one actuator over the N intervals."""
        return self.u[:, self.input_names.index(name)]


def radau_collocation(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Collocation points tau (0 and the Radau points) and the derivative matrix C[r, j]:
    d/dtau of Lagrange polynomial r at point j (j >= 1)."""
    tau = np.append(0.0, ca.collocation_points(degree, "radau"))
    c = np.zeros((degree + 1, degree + 1))
    for r in range(degree + 1):
        basis = np.poly1d([1.0])
        for s in range(degree + 1):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        derivative = np.polyder(basis)
        c[r] = derivative(tau)
    return tau, c


def pump_energy(model: GliderModel, x, u, start: TrimPoint, start_depth: float, p) -> float:
    """Hydraulic work of the pump [J]: g (D0 + D_k) times each decrease of net buoyancy."""
    k = model.input_index("net_buoyancy")
    levels = np.concatenate([[start.u[k]], u[:, k]])
    lighter = np.maximum(0.0, -np.diff(levels))
    return float(np.sum(model.value("gravity", p) * (start_depth + x[:-1, 2]) * lighter))


__all__ = ["END_STATES", "STATE_SCALE", "ManoeuvreResult", "pump_energy", "radau_collocation"]
