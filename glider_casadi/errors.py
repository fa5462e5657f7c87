"""Exceptions raised by glider_casadi.

Every user-facing failure is a subclass of :class:`GliderError`; each leaf also
subclasses the matching built-in so generic ``except ValueError`` code works.
"""

from __future__ import annotations


class GliderError(Exception):
    """Base class of every error raised on purpose by glider_casadi."""


class VehicleValidationError(GliderError, ValueError):
    """A vehicle definition has a missing, unknown, mistyped or out-of-range value."""


class UnknownVehicleError(GliderError, LookupError):
    """A vehicle preset name or file path could not be resolved."""


class ModelError(GliderError, ValueError):
    """A model was asked for something it does not have (unknown state, input, parameter)."""


class TrimInfeasibleError(GliderError, ValueError):
    """A trim request lies outside the vehicle's envelope; the message names the limit."""


class TrimFailedError(GliderError, RuntimeError):
    """The numerical trim solver did not converge to an accepted equilibrium.

    Attributes
    ----------
    status : str
        Solver return status (e.g. IPOPT's ``Infeasible_Problem_Detected``).
    last_iterate : dict[str, float] | None
        The solver's last iterate by variable name, when available.
    """

    def __init__(self, message: str, status: str = "", last_iterate: dict | None = None):
        super().__init__(message)
        self.status = status
        self.last_iterate = last_iterate


class LinearizationError(GliderError, ValueError):
    """A linearisation or controller design request is inconsistent."""


class ControlDesignError(LinearizationError):
    """A controller could not be designed or failed its verification (closed-loop stability,
    Riccati residual)."""


class SimulationError(GliderError, RuntimeError):
    """A time integration failed or produced non-finite states."""


class DesignInfeasibleError(GliderError, ValueError):
    """No design within the bounds meets the mission's constraints (phase 1 names the blocking one)."""


class ExportError(GliderError, RuntimeError):
    """A model could not be exported to another tool (missing optional package, compile or
    verification failure); the message says what was expected."""


class ManoeuvreError(GliderError, RuntimeError):
    """A trajectory optimisation failed, or its re-simulation does not confirm it."""


class CalibrationError(GliderError, ValueError):
    """A calibration request is inconsistent (unknown parameter or target, missing data series,
    no usable samples) or the fit failed."""


class OceanProfileError(GliderError, ValueError):
    """An ocean profile that cannot be built: bad depths, values or file contents."""


class IdentifiabilityWarning(UserWarning):
    """A calibrated parameter is not identifiable from the data (singular or near-singular
    information matrix, correlation near +-1); its value and covariance are not to be trusted."""


class CalibrationWarning(UserWarning):
    """A calibration result holds with a caveat (e.g. many masked samples without a steady glide)."""
