"""Every root of an inverse glide: a non-linear section polar can give several angles of attack
that glide at the same flight-path angle and speed (theory §6; issue 14)."""

from __future__ import annotations

import math
import time

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import ModelError, TrimInfeasibleError
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.point import TrimPoint
from glider_casadi.trim.polar import glide_polar
from glider_casadi.trim.request import as_model, check_arguments, checked_parameters, glide_request
from glider_casadi.trim.solve import square_newton
from glider_casadi.trim.start import inverse_guess_at_alpha
from glider_casadi.trim.verify import verified_trim
from glider_casadi.vehicle import Vehicle

ROOT_TOL = 1e-12  # [rad] bisection tolerance on the polar's root angles of attack
SAME_ROOT = 1e-6  # [rad] a Newton solution belongs to the root it started from within this


def _polar_roots(
    model: GliderModel, controls: dict[str, float], p: np.ndarray, speed: float, gamma: float, samples: int
) -> list[tuple[float, bool]]:
    """Angles of attack [rad] where the straight-flight polar at ``speed`` glides at ``gamma``, on
    the glide's side (alpha > 0 dives), each with whether |gamma| falls as |alpha| grows there."""
    a_max = parameter_context(model, p).max_alpha
    side = -math.copysign(1.0, gamma)
    alphas = side * np.linspace(0.0, a_max, samples)[1:]
    # signed, so that climbs at positive alpha (negative lift at low Re) are not dives; the jump
    # of gamma through +-90 deg where the lift changes sign brackets no root and is dropped below
    excess = side * (gamma - glide_polar(model, controls, alphas, p=p, speed=speed).flight_path_angle)

    def excess_at(a: float) -> float:
        return float(
            side * (gamma - glide_polar(model, controls, np.array([a]), p=p, speed=speed).flight_path_angle[0])
        )

    roots = []
    for k in np.where(np.sign(excess[1:]) != np.sign(excess[:-1]))[0]:
        lo, hi = float(alphas[k]), float(alphas[k + 1])
        f_lo = excess[k]
        while abs(hi - lo) > ROOT_TOL:
            mid = 0.5 * (lo + hi)
            f_mid = excess_at(mid)
            if np.sign(f_mid) == np.sign(f_lo):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        root = 0.5 * (lo + hi)
        if abs(excess_at(root)) < 1e-8:
            roots.append((root, bool(excess[k] > excess[k + 1])))
    return roots


@synchronized
def glide_branches(
    vehicle_or_model: Vehicle | GliderModel,
    *,
    flight_path_angle: float,
    speed: float,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    elevator: float | None = None,
    free: tuple[str, ...] | None = None,
    p: np.ndarray | None = None,
    samples: int = 241,
) -> list[TrimPoint]:
    """Every wings-level glide at ``flight_path_angle`` [rad] and ``speed`` [m/s]: one per root of
    gamma(alpha) = gamma of the straight-flight polar up to ``max_angle_of_attack`` (found on
    ``samples`` angles and refined by bisection), each solved by Newton and verified.

    Returned in order of |alpha|; ``extra["branch"]`` names each ("root k of n" and whether
    |gamma| falls or rises with |alpha| there: the first root on a falling side is the one
    :func:`solve_steady_glide` returns), ``extra["roots_alpha_deg"]`` lists every root and
    ``extra["unreachable"]`` the roots whose controls leave the actuator ranges, with the reason.
    A non-linear section polar (``section_model = "polar"``) can have several roots below the
    best L/D; the thin-airfoil model has two, either side of it. The request must be square
    (two free controls, as :func:`solve_steady_glide` defaults to).

    Raises TrimInfeasibleError when no root is trimmable (with each root's reason).

    vehicle_or_model: a Vehicle or a built GliderModel; net_buoyancy [kg], movable_mass_x [m],
    elevator [rad]: held controls (None: free or nominal); p: parameter vector [SI] (default the
    model's).
    """
    t0 = time.perf_counter()
    if not isinstance(samples, int) or samples < 3:
        raise ModelError(f"samples must be an integer >= 3 (angles of attack scanned for roots), got {samples!r}")
    check_arguments(
        {
            "flight_path_angle": flight_path_angle,
            "speed": speed,
            "net_buoyancy": net_buoyancy,
            "movable_mass_x": movable_mass_x,
            "elevator": elevator,
            "samples": samples,
        },
        free,
    )
    model = as_model(vehicle_or_model)
    p = checked_parameters(model, p)
    req = glide_request(
        model,
        p,
        flight_path_angle=flight_path_angle,
        speed=speed,
        net_buoyancy=net_buoyancy,
        movable_mass_x=movable_mass_x,
        elevator=elevator,
        free=free,
    )
    if not req.square:
        raise ModelError(
            f"glide_branches solves square inverse glides (as many free controls as equations), got "
            f"free controls {sorted(req.free_set)}; free two of them"
        )
    roots = _polar_roots(model, req.held, p, speed, flight_path_angle, samples)
    roots_deg = [math.degrees(a) for a, _ in roots]
    found, unreachable = [], {}
    for k, (alpha, falling) in enumerate(roots):
        label = (
            f"root {k + 1} of {len(roots)}: alpha {math.degrees(alpha):.4g} deg, |gamma| "
            f"{'falls' if falling else 'rises'} with |alpha|"
        )
        try:
            w0 = inverse_guess_at_alpha(model, flight_path_angle, speed, alpha, req.held, req.free_set, p)
        except TrimInfeasibleError as exc:
            unreachable[label] = str(exc)
            continue
        w, ok, checked = square_newton(
            model, "glide", req.start(w0), req.free_vars, req.rows, p, sin_gamma=req.sin_gamma
        )
        if not ok or abs(w[1] - alpha) > SAME_ROOT:
            unreachable[label] = "Newton did not converge to this root"
            continue
        found.append((label, w, checked))
    if not found:
        raise TrimInfeasibleError(
            f"no glide at {math.degrees(flight_path_angle):.4g} deg and {speed:.4g} m/s: the polar has "
            f"{len(roots)} roots (alpha {', '.join(f'{a:.4g}' for a in roots_deg) or 'none'} deg)"
            + (f"; {unreachable}" if unreachable else " up to max_angle_of_attack")
        )
    return [
        verified_trim(
            model,
            "glide",
            w,
            p,
            "Newton_Converged",
            0,
            t0,
            "newton",
            targets=req.targets,
            extra={"branch": label, "roots_alpha_deg": roots_deg, "unreachable": unreachable},
            checked=checked,
        )
        for label, w, checked in found
    ]
