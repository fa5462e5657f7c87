"""Ocean profiles: depth -> density, temperature, salinity and gauge pressure, from a table,
a CSV or NetCDF file, an analytic pycnocline, or TEOS-10 (``gsw``, optional extra ``ocean``).

A profile sets the water of a trim (``profile.parameters(model, depth)``) and drives
:func:`glider_casadi.simulate` through depth (``simulate(..., ocean=profile)``): the model's
``water_density``, ``sea.pressure`` and ``sea.temperature`` follow the vehicle's depth D as
CasADi expressions (piecewise linear in a table's depths, or the analytic form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.arguments import model_argument, path_argument, real_number
from glider_casadi.errors import ModelError, OceanProfileError
from glider_casadi.ocean.local import with_sea

STANDARD_GRAVITY = 9.81
DBAR = 1e4  # Pa


def _column(name: str, values: Any, n: int | None, lo: float, hi: float, unit: str) -> np.ndarray:
    try:
        arr = np.asarray(values, float).ravel()
    except (TypeError, ValueError):
        raise OceanProfileError(
            f"{name} must be numbers [{unit}], got {type(values).__name__} {values!r:.40}"
        ) from None
    if n is not None and arr.size != n:
        raise OceanProfileError(f"{name} must have one value per depth ({n}), got {arr.size}")
    if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
        bad = arr[~(np.isfinite(arr) & (arr >= lo) & (arr <= hi))][:3]
        raise OceanProfileError(f"{name} must be finite and in [{lo:g}, {hi:g}] [{unit}], got {bad.tolist()}")
    return arr


# a profile file's units: the profile's unit of each role, in the flight-data loader's SI
PROFILE_UNITS = {"depth": 1.0, "density": 1.0, "temperature": 1.0, "salinity": 1.0, "pressure": DBAR}


def _to_profile_units(values: Any, unit: Any, role: str, where: str) -> np.ndarray:
    """``values`` of a profile ``role`` in ``unit`` (a NetCDF ``units`` attribute; None: already
    in the profile's unit) in the profile's units (m, kg/m^3, deg C, PSU, dbar)."""
    from glider_casadi.calibration.units import to_si
    from glider_casadi.errors import CalibrationError

    arr = np.asarray(values, float).ravel()
    if unit is None:
        return arr
    try:
        si = to_si(arr, str(unit), role, where)
    except CalibrationError as exc:
        raise OceanProfileError(str(exc)) from None
    return si / PROFILE_UNITS[role]


def _log_cosh(x, symbolic: bool):
    """log cosh x, overflow-free: |x| + log(1 + exp(-2|x|)) - log 2."""
    if symbolic:
        a = ca.fabs(x)
        return a + ca.log1p(ca.exp(-2 * a)) - math.log(2.0)
    a = np.abs(x)
    return a + np.log1p(np.exp(-2 * a)) - math.log(2.0)


@dataclass(frozen=True)
class OceanProfile:
    """Water properties against depth D [m, positive down].

    Either a table (``depth`` strictly increasing from the surface, with ``density`` [kg/m^3],
    ``temperature`` [deg C], ``salinity`` [g/kg or PSU, informative] and gauge ``pressure`` [Pa]
    at each depth; linear in between) or the analytic pycnocline of :meth:`pycnocline`. Beyond a
    table's ends density and temperature are held at the end values and the pressure continues
    hydrostatically in that held density: P(D) = P_end + g rho_end (D - D_end) below the last
    depth, P(D) = P_0 + g rho_0 (D - D_0) above the first (= g rho_0 D for the default hydrostatic
    pressure), with ``gravity`` g [m/s^2]. Build with the class methods. ``source``: where the
    profile came from (free text).
    """

    depth: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    temperature: tuple[float, ...] = ()
    salinity: tuple[float, ...] = ()
    pressure: tuple[float, ...] = ()
    analytic: tuple[float, ...] = ()  # (rho_top, rho_bottom, T_top, T_bottom, depth, thickness, g)
    source: str = ""
    gravity: float = STANDARD_GRAVITY  # [m/s^2] of a table's hydrostatic extension beyond its ends

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_table(
        cls,
        depth: Any,
        density: Any,
        temperature: Any = None,
        salinity: Any = None,
        pressure: Any = None,
        gravity: float = STANDARD_GRAVITY,
        source: str = "table",
    ) -> OceanProfile:
        """A tabulated profile. ``pressure`` [Pa gauge] default: hydrostatic, g times the
        trapezoidal integral of the density over depth (from the surface, rho_0 above the first
        depth); ``temperature`` default 10 deg C. Beyond the table's ends density and temperature
        are held and the pressure continues hydrostatically (class docstring)."""
        gravity = real_number(gravity, "gravity", OceanProfileError, lower=0.1, upper=100.0, unit="m/s^2")
        d = _column("depth", depth, None, 0.0, 12000.0, "m")
        if d.size < 2 or np.any(np.diff(d) <= 0):
            raise OceanProfileError(f"depth must hold at least 2 strictly increasing values [m], got {d.tolist()[:6]}")
        rho = _column("density", density, d.size, 900.0, 1100.0, "kg/m^3")
        temp = _column("temperature", 10.0 if temperature is None else temperature, None, -5.0, 40.0, "deg C")
        temp = np.broadcast_to(temp, d.shape) if temp.size == 1 else _column("temperature", temp, d.size, -5, 40, "C")
        sal = np.full(d.size, np.nan) if salinity is None else _column("salinity", salinity, d.size, 0.0, 50.0, "g/kg")
        if pressure is None:
            layers = 0.5 * (rho[1:] + rho[:-1]) * np.diff(d)
            pres = gravity * (rho[0] * d[0] + np.concatenate([[0.0], np.cumsum(layers)]))
        else:
            pres = _column("pressure", pressure, d.size, -1e5, 1.2e8, "Pa")
        if not (math.isfinite(gravity) and gravity > 0):
            raise OceanProfileError(f"gravity must be positive [m/s^2], got {gravity!r}")
        return cls(tuple(d), tuple(rho), tuple(temp), tuple(sal), tuple(pres), (), source, float(gravity))

    @classmethod
    def uniform(cls, density: float, temperature: float = 10.0, max_depth: float = 12000.0) -> OceanProfile:
        """Well-mixed water: constant density and temperature, hydrostatic pressure."""
        return cls.from_table([0.0, max_depth], [density] * 2, [temperature] * 2, source="uniform")

    @classmethod
    def pycnocline(
        cls,
        density_top: float,
        density_bottom: float,
        depth: float,
        thickness: float,
        temperature_top: float = 10.0,
        temperature_bottom: float = 10.0,
        gravity: float = STANDARD_GRAVITY,
    ) -> OceanProfile:
        """Two layers joined by a tanh pycnocline at ``depth`` [m] of half-thickness
        ``thickness`` [m]: rho(D) = rho_t + (rho_b - rho_t) (1 + tanh((D - depth)/thickness))/2,
        T likewise; gauge pressure P(D) = g int_0^D rho, in closed form (log cosh)."""
        _column("density", [density_top, density_bottom], 2, 900.0, 1100.0, "kg/m^3")
        _column("temperature", [temperature_top, temperature_bottom], 2, -5.0, 40.0, "deg C")
        _column("depth", [depth], 1, 0.0, 12000.0, "m")
        thickness = real_number(thickness, "thickness", OceanProfileError, lower=0.0, unit="m")
        if thickness <= 0:
            raise OceanProfileError(f"thickness must be positive [m], got {thickness!r}")
        gravity = real_number(gravity, "gravity", OceanProfileError, lower=0.1, upper=100.0, unit="m/s^2")
        values = (density_top, density_bottom, temperature_top, temperature_bottom, depth, thickness, gravity)
        return cls(analytic=tuple(float(v) for v in values), source="tanh pycnocline")

    @classmethod
    def from_teos10(
        cls, depth: Any, practical_salinity: Any, temperature: Any, latitude: float = 0.0, longitude: float = 0.0
    ) -> OceanProfile:
        """TEOS-10 profile (``gsw``): in-situ density from practical salinity [PSU] and in-situ
        temperature [deg C] at each depth [m], pressure from depth at ``latitude``."""
        try:
            import gsw
        except ImportError:
            raise OceanProfileError(
                "OceanProfile.from_teos10 needs the gsw package: pip install 'glider_casadi[ocean]'"
            ) from None
        latitude = real_number(latitude, "latitude", OceanProfileError, lower=-90.0, upper=90.0, unit="deg")
        longitude = real_number(longitude, "longitude", OceanProfileError, lower=-360.0, upper=360.0, unit="deg")
        d = _column("depth", depth, None, 0.0, 12000.0, "m")
        sp = _column("practical_salinity", practical_salinity, d.size, 0.0, 50.0, "PSU")
        t = _column("temperature", temperature, d.size, -5.0, 40.0, "deg C")
        p_dbar = gsw.p_from_z(-d, latitude)
        sa = gsw.SA_from_SP(sp, p_dbar, longitude, latitude)
        ct = gsw.CT_from_t(sa, t, p_dbar)
        rho = gsw.rho(sa, ct, p_dbar)
        gravity = float(gsw.grav(latitude, 0.0))  # of the hydrostatic extension beyond the ends
        return cls.from_table(d, rho, t, sa, np.asarray(p_dbar) * DBAR, gravity=gravity, source="TEOS-10 (gsw)")

    @classmethod
    def from_file(cls, path: str | Path, **names: str) -> OceanProfile:
        """A profile from a CSV (header row) or NetCDF file with variables ``depth`` [m] (or
        ``pressure`` [dbar] to convert), ``density`` [kg/m^3] (or ``salinity`` [PSU] with
        ``temperature`` for TEOS-10), ``temperature`` [deg C], optional ``salinity``.
        ``names`` maps these roles to the file's own names, e.g. ``density="sigma0"``.

        A NetCDF variable's ``units`` attribute is honoured: converted to these units by the
        flight-data loader's table (e.g. ``bar``, ``Pa``, ``cm``, ``g/cm^3``, ``K``); an unknown
        unit raises :class:`OceanProfileError` naming it. CSV columns (no units) and NetCDF
        variables without ``units`` are read in the units above."""
        path = path_argument(path, "profile path", OceanProfileError)
        if not path.is_file():
            raise OceanProfileError(f"profile file {str(path)!r} does not exist or is no file")
        role = {k: names.get(k, k) for k in ("depth", "density", "temperature", "salinity", "pressure")}
        if path.suffix.lower() in (".nc", ".nc4", ".netcdf", ".cdf"):
            import xarray as xr

            with xr.open_dataset(path) as ds:
                columns = {
                    k: _to_profile_units(ds[v].values, ds[v].attrs.get("units"), k, f"{path.name}: {v}")
                    for k, v in role.items()
                    if v in ds
                }
        else:
            table = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
            header = table.dtype.names or ()
            columns = {k: np.asarray(table[v], float).ravel() for k, v in role.items() if v in header}
        if "depth" not in columns:
            if "pressure" not in columns:
                raise OceanProfileError(f"{path.name}: needs a {role['depth']!r} or {role['pressure']!r} column")
            columns["depth"] = columns["pressure"] * DBAR / (1025.0 * STANDARD_GRAVITY)  # dbar -> m
        pressure = columns["pressure"] * DBAR if "pressure" in columns else None
        if "density" not in columns:
            if "salinity" not in columns or "temperature" not in columns:
                raise OceanProfileError(
                    f"{path.name}: needs {role['density']!r}, or {role['salinity']!r} and {role['temperature']!r}"
                )
            return cls.from_teos10(columns["depth"], columns["salinity"], columns["temperature"])
        return cls.from_table(
            columns["depth"],
            columns["density"],
            columns.get("temperature"),
            columns.get("salinity"),
            pressure,
            source=path.name,
        )

    # ------------------------------------------------------------------ evaluation
    def _expressions(self, depth, symbolic: bool):
        if self.analytic:
            rho_t, rho_b, t_t, t_b, center, h, g = self.analytic
            tanh = ca.tanh if symbolic else np.tanh
            s = 0.5 * (1 + tanh((depth - center) / h))
            rho = rho_t + (rho_b - rho_t) * s
            temp = t_t + (t_b - t_t) * s
            integral = 0.5 * (rho_t + rho_b) * depth + 0.5 * (rho_b - rho_t) * h * (
                _log_cosh((depth - center) / h, symbolic) - _log_cosh(-center / h, symbolic)
            )
            return rho, g * integral, temp
        d = list(self.depth)
        g, rho_0, rho_end = self.gravity, self.density[0], self.density[-1]
        if symbolic:
            clipped = ca.fmin(ca.fmax(depth, d[0]), d[-1])
            rho, pres, temp = (
                ca.pw_lin(clipped, ca.DM(d), ca.DM(list(v))) for v in (self.density, self.pressure, self.temperature)
            )
            beyond, above = ca.fmax(depth - d[-1], 0.0), ca.fmin(depth - d[0], 0.0)
        else:
            rho, pres, temp = (np.interp(depth, d, v) for v in (self.density, self.pressure, self.temperature))
            beyond, above = np.maximum(depth - d[-1], 0.0), np.minimum(depth - d[0], 0.0)
        # hydrostatic beyond the ends, in the held end densities
        return rho, pres + g * rho_end * beyond + g * rho_0 * above, temp

    def at(self, depth: Any) -> dict[str, np.ndarray]:
        """Density [kg/m^3], gauge pressure [Pa] and temperature [deg C] at ``depth`` [m]."""
        try:
            d = np.asarray(depth, float)
        except (TypeError, ValueError):
            raise ModelError(f"depth must be numbers [m] (positive down), got {type(depth).__name__}") from None
        if not np.all(np.isfinite(d)) or np.any(d < -1.0):
            raise ModelError(f"depth must be finite and >= 0 [m] (positive down), got {d.ravel()[:3].tolist()}")
        rho, pres, temp = self._expressions(np.maximum(d, 0.0), symbolic=False)
        return {"density": np.asarray(rho), "pressure": np.asarray(pres), "temperature": np.asarray(temp)}

    def parameters(self, model, depth: float, p: Any = None) -> np.ndarray:
        """The parameter vector ``p`` (default the model's) in the water at ``depth`` [m]."""
        model_argument(model)
        w = self.at(real_number(depth, "depth", ModelError, lower=-1.0, upper=12000.0, unit="m"))
        return with_sea(
            model, p, density=float(w["density"]), pressure=float(w["pressure"]), temperature=float(w["temperature"])
        )

    def local_parameters(self, model, p, depth):
        """CasADi: ``p`` (a symbol) with its water entries as functions of the depth symbol."""
        rho, pres, temp = self._expressions(ca.fmax(depth, 0.0), symbolic=True)
        entries = ca.vertsplit(p)
        entries[model.param_index("water_density")] = rho
        entries[model.param_index("sea.pressure")] = pres
        entries[model.param_index("sea.temperature")] = temp
        return ca.vertcat(*entries)

    def key(self) -> tuple:
        """Hashable identity of the profile (for caches)."""
        return (self.depth, self.density, self.temperature, self.pressure, self.analytic, self.gravity)


__all__ = ["OceanProfile", "OceanProfileError"]
