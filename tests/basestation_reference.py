"""An independent implementation of the Seaglider basestation's steady-flight model (Eriksen et
al. 2001, IEEE J. Oceanic Eng. 26(4)), written from the paper's equations for the tests: it
shares no code with glider_casadi.

Buoyancy [g, positive up]: B = 1000 (rho (volmax + vbd) 1e-6 exp(-abs_compress P + therm_expan
(T - temp_ref)) - mass), volmax and vbd [cc], P [dbar]. Steady flight at pitch theta with glide
angle gamma = theta - alpha: lift L = a q l^2 alpha and drag D = (b (q/q_ref)^s + c alpha^2) q l^2
(alpha in degrees, q = rho0 U^2 / 2 [Pa]) balance the net weight W = -B g / 1000 [N, heavy
positive]: D = -W sin(gamma), L = W cos(gamma). Solved by a fixed point on alpha (the drag equation solved
for U by bisection at each step) to machine precision.
"""

from __future__ import annotations

import numpy as np

BASESTATION = {
    "hd_a": 3.548133892336e-3,
    "hd_b": 1.122018454302e-2,
    "hd_c": 5.7e-6,
    "hd_s": -0.25,
    "rho0": 1027.5,
    "glider_length": 1.8,
    "volmax": 51436.6,
    "abs_compress": 4.1e-6,
    "therm_expan": 7.05e-5,
    "temp_ref": 15.0,
    "mass": 52.851,
    "gravity": 9.82,
}


def buoyancy_grams(consts, vbd_cc, density, pressure_dbar, temperature):
    """Basestation buoyancy [g, positive up]."""
    factor = np.exp(
        -consts["abs_compress"] * np.asarray(pressure_dbar, float)
        + consts["therm_expan"] * (np.asarray(temperature, float) - consts["temp_ref"])
    )
    volume = (consts["volmax"] + np.asarray(vbd_cc, float)) * 1e-6 * factor
    return 1000.0 * (np.asarray(density, float) * volume - consts["mass"])


def _speed_for_drag(drag, alpha_deg, consts, density):
    """U [m/s] with (b q^s + c alpha^2) q l^2 = drag for arrays (monotone in U for s > -1):
    bisection to the last bit."""
    l2 = consts["glider_length"] ** 2

    def f(u):
        q = 0.5 * density * u * u
        return (consts["hd_b"] * q ** consts["hd_s"] + consts["hd_c"] * alpha_deg**2) * q * l2 - drag

    lo, hi = np.full(np.shape(drag), 1e-6), np.full(np.shape(drag), 10.0)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        up = f(mid) > 0
        hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
    return 0.5 * (lo + hi)


def steady_flight(buoyancy_g, pitch_deg, consts=BASESTATION, force_density=None):
    """Speed through water [m/s] and glide angle [deg] of each sample (NaN where no glide:
    buoyancy and pitch of opposite signs, or no convergence). Forces at rho0 unless
    ``force_density`` [kg/m^3] is given."""
    rho = consts["rho0"] if force_density is None else force_density
    l2 = consts["glider_length"] ** 2
    b = np.atleast_1d(np.asarray(buoyancy_g, float))
    pitch = np.atleast_1d(np.asarray(pitch_deg, float))
    weight = -b * 1e-3 * consts["gravity"]  # net weight [N], heavy positive
    flies = weight * pitch < 0  # a heavy glider must point down, a light one up
    alpha = np.zeros(b.size)
    u = np.full(b.size, np.nan)
    converged = np.zeros(b.size, bool)
    for _ in range(400):
        gamma = np.radians(pitch - alpha)
        drag = np.where(flies, -weight * np.sin(gamma), 1.0)
        flies &= drag > 0
        u = _speed_for_drag(np.abs(drag), alpha, consts, rho)
        q = 0.5 * rho * u * u
        new = weight * np.cos(gamma) / (consts["hd_a"] * q * l2)
        converged = np.abs(new - alpha) <= 1e-13 * np.maximum(1.0, np.abs(new))
        alpha = np.where(converged, new, 0.5 * (alpha + new))  # damped: plain steps overshoot at shallow pitch
        if converged[flies].all():
            break
    ok = flies & converged
    return np.where(ok, u, np.nan), np.where(ok, pitch - alpha, np.nan)
