"""Modes, stability margins, Routh-Hurwitz tests and LQR design (theory §8, §9).

The eigenvalues of A at trim are the primary stability criterion; the straight-line margins
G_H, G_V are reported in the correct z-down form beside the seed paper's printed G_V.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import float_array, instance_argument
from glider_casadi.dynamics import GliderModel, mass_properties, synchronized
from glider_casadi.errors import ControlDesignError, LinearizationError
from glider_casadi.linearize import LinearModel, linearize
from glider_casadi.names import state_symbol
from glider_casadi.trim import TrimPoint, parameters_of_trim

# typical excursions used to compare eigenvector components of mixed units
LIFT_STATE_SCALE = 0.3  # [rad s] typical indicial lift state z ~ alpha / (b 2V/c) (unsteady_lift)
STATE_SCALES = {
    "N": 1.0,
    "E": 1.0,
    "D": 1.0,
    "phi": 0.1,
    "theta": 0.1,
    "psi": 0.1,
    "u": 0.03,
    "v": 0.03,
    "w": 0.03,
    "p": 0.03,
    "q": 0.03,
    "r": 0.03,
}
ZERO_EIG = 1e-9
CYCLIC = ("N", "E", "D", "psi")


@dataclass(frozen=True)
class Mode:
    """One eigenmode: eigenvalue [1/s], damping ratio [-], natural frequency [rad/s],
    time constant [s] (1/|Re|, inf for neutral), dominant states (largest scaled components
    first, with their shares) and a descriptive name."""

    eigenvalue: complex
    damping_ratio: float
    natural_frequency: float
    time_constant: float
    dominant_states: tuple[tuple[str, float], ...]
    name: str

    @property
    def stable(self) -> bool:
        """Re(eigenvalue) < 0."""
        return self.eigenvalue.real < 0

    def __repr__(self) -> str:
        """One line: name, eigenvalue, damping, frequency, time constant and dominant states."""
        states = ", ".join(f"{name} {share:.2g}" for name, share in self.dominant_states[:3])
        return (
            f"Mode({self.name}: {self.eigenvalue.real:.4g}{self.eigenvalue.imag:+.4g}j 1/s, damping "
            f"{self.damping_ratio:.3g}, natural frequency {self.natural_frequency:.4g} rad/s, time constant "
            f"{self.time_constant:.4g} s; {states})"
        )


def _mode_name(eig: complex, dominant: list[tuple[str, float]]) -> str:
    top = [s for s, share in dominant if share > 0.15] or [dominant[0][0]]
    if abs(eig) < ZERO_EIG:
        return "cyclic (position/heading)"
    oscillatory = abs(eig.imag) > 1e-9
    if all("." in s for s in top):  # the indicial lift states ('wing.z1')
        return "unsteady lift lag"
    lon = set(top) <= {"u", "w", "q", "theta", "D", "N"}
    lat = set(top) <= {"v", "p", "r", "phi", "psi", "E"}
    if lon:
        if top[0] == "u" or ("u" in top and "theta" in top and oscillatory):
            return "phugoid-like" if oscillatory else "surge"
        return "heave-pitch" + (" oscillation" if oscillatory else "")
    if lat:
        if top[0] in ("p", "phi"):
            return "roll" + (" oscillation" if oscillatory else "")
        return "sway-yaw" + (" oscillation" if oscillatory else "")
    return "coupled"


def modes(linear_model: LinearModel) -> list[Mode]:
    """Eigenmodes of a linear model, sorted slowest (largest real part) first.

    linear_model: the LinearModel whose eigenmodes are returned."""
    instance_argument(linear_model, LinearModel, "linear_model", "gc.linearize(...)", LinearizationError)
    eigvals, eigvecs = np.linalg.eig(linear_model.A)
    scales = np.array([STATE_SCALES.get(s, LIFT_STATE_SCALE) for s in linear_model.state_names])
    # position and heading follow from the others kinematically; rank modes by the rest
    weight = np.array([0.0 if s in CYCLIC else 1.0 for s in linear_model.state_names])
    out = []
    for k in np.argsort(-eigvals.real):
        lam = complex(eigvals[k])
        vec = np.abs(eigvecs[:, k]) / scales
        if abs(lam) > ZERO_EIG and np.sum((vec * weight) ** 2) > 1e-24:
            vec = vec * weight
        share = vec**2 / np.sum(vec**2)
        order = np.argsort(-share)
        dominant = [(linear_model.state_names[i], float(share[i])) for i in order[:3]]
        wn = abs(lam)
        zeta = -lam.real / wn if wn > 0 else 1.0
        tc = 1 / abs(lam.real) if abs(lam.real) > ZERO_EIG else np.inf
        out.append(Mode(lam, float(zeta), float(wn), float(tc), tuple(dominant), _mode_name(lam, dominant)))
    # the slowest non-zero real lateral root is the spiral mode, whatever its rate
    lateral = [i for i, md in enumerate(out) if md.name in ("sway-yaw", "spiral")]
    if lateral:
        slowest = min(lateral, key=lambda i: abs(out[i].eigenvalue.real))
        for i in lateral:
            name = "spiral" if i == slowest else "sway-yaw"
            out[i] = dataclasses.replace(out[i], name=name)
    return out


# ----------------------------------------------------------------------------- margins
def routh_hurwitz(coefficients: ArrayLike) -> tuple[bool, list[float]]:
    """Routh-Hurwitz test of a real polynomial (highest power first).

    Returns (all roots in the open left half-plane, first column of the Routh array).
    """
    c = np.asarray(coefficients, float)
    if c.ndim != 1 or c.size < 2 or c[0] == 0 or not np.all(np.isfinite(c)):
        raise LinearizationError(
            f"routh_hurwitz needs finite coefficients, highest power first and nonzero, got {c.tolist()}"
        )
    c = c / c[0]
    n = len(c) - 1
    rows = [c[0::2].copy(), c[1::2].copy()]
    width = len(rows[0])
    rows = [np.pad(r, (0, width - len(r))) for r in rows]
    zero_pivot = False
    for _ in range(n - 1):
        a, b = rows[-2], rows[-1]
        pivot = b[0]
        if pivot == 0:  # a root on or across the imaginary axis: not stable; go on by the epsilon method
            zero_pivot, pivot = True, 1e-100
        new = np.zeros(width)
        for j in range(width - 1):
            new[j] = (pivot * a[j + 1] - a[0] * b[j + 1]) / pivot
        rows.append(new)
    first = [float(r[0]) for r in rows[: n + 1]]
    return bool(not zero_pivot and all(v > 0 for v in first)), first


@dataclass(frozen=True)
class StabilityMargins:
    """Straight-line stability at a glide (theory §9).

    G_H, G_V: correct z-down margins with total derivatives (including added-mass Coriolis and
    Munk terms): > 0 stable, < 0 unstable. G_V_paper: the seed paper's printed form with
    (Z_q - m u) and hydrodynamic-only derivatives. sway_yaw_routh: (a1 > 0, a0 > 0) of the
    controls-fixed sway-yaw pair; longitudinal_routh / lateral_routh: Routh-Hurwitz of
    det(sI - A) for the 4-state blocks; eigen_stable: every non-cyclic eigenvalue of the
    reduced 8-state model has Re < 0 (the primary verdict). derivatives: values used [SI].
    """

    G_H: float
    G_V: float
    G_V_paper: float
    G_H_paper: float
    sway_yaw_routh: dict[str, float]
    longitudinal_routh: bool
    lateral_routh: bool
    eigen_stable: bool
    derivatives: dict[str, float]


def _residual_jacobian(model: GliderModel):
    if "residual_jacobian" not in model.shared:
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        tau, _, _, _ = model.terms(x, u, p)
        nu = x[6:12]
        model.shared["residual_jacobian"] = ca.Function(
            "residual_jacobian",
            [x, u, p],
            [ca.jacobian(model.F(x, u, p), nu), ca.jacobian(tau, nu)],
            ["x", "u", "p"],
            ["dF", "dtau"],
        )
    return model.shared["residual_jacobian"]


@synchronized
def stability_margins(model: GliderModel, trim: TrimPoint, p: ArrayLike | None = None) -> StabilityMargins:
    """G_H, G_V (correct and as printed in the paper), Routh tests and the eigenvalue verdict;
    ``p`` defaults to ``trim.p`` (another p must keep the trim an equilibrium).

    model: the GliderModel of the trim."""
    instance_argument(trim, TrimPoint, "trim", "gc.solve_steady_glide(...)", LinearizationError)
    if trim.kind != "glide":
        raise LinearizationError("straight-line margins are defined at a wings-level glide, got a spiral")
    p = parameters_of_trim(model, trim, p, LinearizationError)
    d_total, d_hyd = (np.array(m) for m in _residual_jacobian(model)(trim.x, trim.u, p))
    _, iv, iw, _, iq, ir = range(6)  # u, v, w, p, q, r
    Yv, Yr, Nv, Nr = d_total[1, iv], d_total[1, ir], d_total[5, iv], d_total[5, ir]
    Zw, Zq, Mw, Mq = d_total[2, iw], d_total[2, iq], d_total[4, iw], d_total[4, iq]
    props = mass_properties(
        model.vehicle_at(p),
        trim.control("net_buoyancy"),
        trim.controls.get("movable_mass_x"),
        trim.control("roll_mass_angle"),
    )
    m = float(props.mass)
    u0 = trim.x[6]
    hyd = {
        name: d_hyd[i, j]
        for name, (i, j) in {
            "Y_v": (1, iv),
            "Y_r": (1, ir),
            "N_v": (5, iv),
            "N_r": (5, ir),
            "Z_w": (2, iw),
            "Z_q": (2, iq),
            "M_w": (4, iw),
            "M_q": (4, iq),
        }.items()
    }
    G_H = 1 - Nv * Yr / (Nr * Yv)
    G_V = 1 - Mw * Zq / (Mq * Zw)
    G_V_paper = 1 - hyd["M_w"] * (hyd["Z_q"] - m * u0) / (hyd["M_q"] * hyd["Z_w"])
    G_H_paper = 1 - hyd["N_v"] * (hyd["Y_r"] - m * u0) / (hyd["N_r"] * hyd["Y_v"])
    # controls-fixed sway-yaw pair (theory §9), total derivatives and the 2x2 mass block
    mass = np.array(model.M(trim.u, p))
    m2 = mass[np.ix_([1, 5], [1, 5])]
    a0 = Yv * Nr - Nv * Yr
    a1 = -(m2[0, 0] * Nr + m2[1, 1] * Yv - m2[0, 1] * Nv - m2[1, 0] * Yr)
    lon = linearize(model, trim, "longitudinal", p=p)
    lat = linearize(model, trim, "lateral", p=p)
    lon_ok, _ = routh_hurwitz(np.poly(lon.A))
    lat_ok, _ = routh_hurwitz(np.poly(lat.A))
    eig = linearize(model, trim, "reduced", p=p).eigenvalues()
    eig_ok = bool(np.all(eig.real[np.abs(eig) > ZERO_EIG] < 0))
    derivs = {
        "Y_v_total": Yv,
        "Y_r_total": Yr,
        "N_v_total": Nv,
        "N_r_total": Nr,
        "Z_w_total": Zw,
        "Z_q_total": Zq,
        "M_w_total": Mw,
        "M_q_total": Mq,
        "mass_kg": m,
        "u0_m_s": u0,
        **{f"{k}_hydro": v for k, v in hyd.items()},
    }
    return StabilityMargins(
        float(G_H),
        float(G_V),
        float(G_V_paper),
        float(G_H_paper),
        {"a1": float(a1), "a0": float(a0), "a1_positive": bool(a1 > 0), "a0_positive": bool(a0 > 0)},
        lon_ok,
        lat_ok,
        eig_ok,
        {k: float(v) for k, v in derivs.items()},
    )


# ----------------------------------------------------------------------------- LQR
@dataclass(frozen=True)
class LqrDesign:
    """LQR state feedback u = -K x for a LinearModel: gain K (m x n), Riccati solution P,
    weights Q, R, closed-loop eigenvalues, Riccati residual norm (relative).

    closed_loop_eigenvalues: eigenvalues of A - B K [1/s]; riccati_residual: relative residual of
    the Riccati equation [-]; linear_model: the LinearModel it was designed for.
    """

    K: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    riccati_residual: float
    linear_model: LinearModel

    def __repr__(self) -> str:
        """One line: gain size, closed-loop decay and Riccati residual (no matrices)."""
        return (
            f"LqrDesign(K {self.K.shape[0]}x{self.K.shape[1]} for inputs {list(self.linear_model.input_names)}, "
            f"closed-loop max Re(eig) {self.closed_loop_eigenvalues.real.max():.4g} 1/s, "
            f"Riccati residual {self.riccati_residual:.1e}, at {self.linear_model.name})"
        )


def paper_weights(linear_model: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """The seed paper's Q = I, R = I (mixed units, theory §11 item 9).

    linear_model: the LinearModel (sizes Q and R)."""
    instance_argument(linear_model, LinearModel, "linear_model", "gc.linearize(...)", ControlDesignError)
    return np.eye(len(linear_model.state_names)), np.eye(len(linear_model.input_names))


# allowed excursions for Bryson scaling [SI]: what a glider pilot would call a large deviation
DEFAULT_MAX_STATE = {
    "N": 10.0,
    "E": 10.0,
    "D": 10.0,
    "phi": np.radians(10),
    "theta": np.radians(5),
    "psi": np.radians(10),
    "u": 0.05,
    "v": 0.05,
    "w": 0.02,
    "p": 0.05,
    "q": 0.05,
    "r": 0.05,
}
DEFAULT_MAX_INPUT = {
    "net_buoyancy": 0.05,
    "movable_mass_x": 0.01,
    "roll_mass_angle": np.radians(20),
    "elevator": np.radians(10),
    "rudder": np.radians(10),
}


def bryson_weights(
    linear_model: LinearModel, max_state: dict[str, float] | None = None, max_input: dict[str, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Bryson's rule Q_ii = 1/x_i,max^2, R_jj = 1/u_j,max^2 from allowed excursions [SI]
    (defaults ``DEFAULT_MAX_STATE``/``DEFAULT_MAX_INPUT``, overridden entry by entry).

    linear_model: the LinearModel; max_state, max_input: largest admissible deviations by state and
    input name [SI units of each]."""
    instance_argument(linear_model, LinearModel, "linear_model", "gc.linearize(...)", ControlDesignError)
    if not all(isinstance(m, (dict, type(None))) for m in (max_state, max_input)):
        raise ControlDesignError(
            "max_state and max_input must be dicts {name: excursion} or None, got "
            f"{max_state!r:.40}, {max_input!r:.40}"
        )
    # states by either label (Fossen symbol or descriptive name)
    given = {state_symbol(name, LinearizationError): value for name, value in (max_state or {}).items()}
    max_state = {**DEFAULT_MAX_STATE, **given}
    max_input = {**DEFAULT_MAX_INPUT, **(max_input or {})}
    for name in linear_model.state_names:
        if name not in max_state or not max_state[name] > 0:
            raise LinearizationError(
                f"max_state must give a positive excursion for every state "
                f"{linear_model.state_names}; missing or non-positive: {name!r}"
            )
    for name in linear_model.input_names:
        if name not in max_input or not max_input[name] > 0:
            raise LinearizationError(
                f"max_input must give a positive excursion for every input "
                f"{linear_model.input_names}; missing or non-positive: {name!r}"
            )
    q = np.diag([1 / max_state[s] ** 2 for s in linear_model.state_names])
    r = np.diag([1 / max_input[s] ** 2 for s in linear_model.input_names])
    return q, r


RICCATI_TOL = 1e-8  # relative Riccati residual a verified LQR design must reach


def design_lqr(linear_model: LinearModel, Q: ArrayLike, R: ArrayLike) -> LqrDesign:
    """Continuous LQR, returned only when verified: finite gains, relative Riccati residual <=
    RICCATI_TOL and every closed-loop eigenvalue in the open left half-plane (else
    ControlDesignError).

    The Riccati equation is solved by SciPy's ``solve_continuous_are`` and K = R^-1 B^T P, which
    is what python-control's ``lqr`` computes without Slycot (the same numbers), without
    importing python-control (about 2.5 s of CPU on first use).

    linear_model: the LinearModel; Q, R: state and input weights (n x n, m x m, symmetric, Q >= 0, R
    > 0) [1/SI^2]."""
    instance_argument(linear_model, LinearModel, "linear_model", "gc.linearize(...)", ControlDesignError)
    a, b = linear_model.A, linear_model.B
    n, m = b.shape
    Q = np.atleast_2d(float_array(Q, "Q", ControlDesignError))
    R = np.atleast_2d(float_array(R, "R", ControlDesignError))
    if Q.shape != (n, n) or R.shape != (m, m):
        raise LinearizationError(
            f"Q must be {n}x{n} and R {m}x{m} for states {linear_model.state_names} "
            f"and inputs {linear_model.input_names}, got Q {Q.shape}, R {R.shape}"
        )
    for name, mat in (("Q", Q), ("R", R)):
        if not np.all(np.isfinite(mat)):
            raise LinearizationError(f"{name} must be finite, got {mat.tolist()}")
    if not np.allclose(Q, Q.T) or np.linalg.eigvalsh(0.5 * (Q + Q.T)).min() < -1e-12:
        raise LinearizationError(f"Q must be symmetric positive semi-definite, got {Q.tolist()}")
    if not np.allclose(R, R.T) or np.linalg.eigvalsh(0.5 * (R + R.T)).min() <= 0:
        raise LinearizationError(f"R must be symmetric positive definite, got {R.tolist()}")
    try:
        from scipy.linalg import solve_continuous_are  # imported on use (SciPy's linalg, ~0.5 s)

        P = np.asarray(solve_continuous_are(a, b, Q, R))
        K = np.linalg.solve(R, b.T @ P)
    except Exception as exc:  # LinAlgError, ValueError for unstabilisable pairs or singular pencils
        raise ControlDesignError(f"LQR design failed ({type(exc).__name__}: {exc}); is (A, B) stabilisable?") from None
    res = a.T @ P + P @ a - P @ b @ np.linalg.solve(R, b.T @ P) + Q
    rel = float(np.linalg.norm(res) / max(1.0, float(np.linalg.norm(Q)), float(np.linalg.norm(P))))
    closed = np.linalg.eigvals(a - b @ K)
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(closed))):
        raise ControlDesignError(
            f"LQR design gave non-finite gains or closed-loop eigenvalues (R = {R.tolist()}); "
            "choose weights of moderate size"
        )
    if not rel <= RICCATI_TOL:
        raise ControlDesignError(
            f"LQR design rejected: the relative Riccati residual is {rel:.3g}, expected "
            f"<= {RICCATI_TOL:g} (ill-conditioned weights: Q norm {np.linalg.norm(Q):.3g}, "
            f"R norm {np.linalg.norm(R):.3g})"
        )
    worst = float(np.max(closed.real))
    if not worst < 0:
        raise ControlDesignError(
            f"LQR design rejected: the closed loop is not stable (largest real part {worst:.3g} "
            "1/s, expected < 0); check the weights and that (A, B) is stabilisable"
        )
    return LqrDesign(K, P, Q, R, closed, rel, linear_model)


__all__ = [
    "Mode",
    "modes",
    "routh_hurwitz",
    "StabilityMargins",
    "stability_margins",
    "LqrDesign",
    "paper_weights",
    "bryson_weights",
    "design_lqr",
]
