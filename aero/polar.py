"""Section aerodynamics of a thin cambered membrane, attached to stalled.

Angles are measured from the section's zero-lift line, alpha' = alpha - alpha0
(alpha0 < 0 for a cambered section), rad. A fraction f of the section's
suction is attached (f = 1 attached, f -> 0 fully separated), Kirchhoff's
idea in the smooth form of Leishman and Beddoes:

    f_static(alpha') = (1 + e^(-a1/S)) / (1 + e^((|alpha'| - a1)/S))

which is exactly 1 at alpha' = 0 and falls to 0 past the separation angle a1
over a width S. The section's force, in the axes of its zero-lift line
(normal n, chordwise c, forward), is the attached force weighted by f plus
the separated flat plate's cross-flow normal force weighted by 1 - f:

    c_n = f a0 sin a' cos a' + (1 - f) c_n90 sin a'
    c_c = f eta_s a0 sin^2 a'                  (leading-edge suction)

and profile drag c_d0 along the flow. With full suction (eta_s = 1) the
attached force a0 sin a' is normal to the flow; a lower eta_s leaves drag;
when the flow separates the suction is lost and the normal force c_n90 sin a'
(Hoerner's flat plate, c_n90 about 1.98) remains, so the drag rises with
alpha. In lift and drag: c_l = c_n cos a' + c_c sin a',
c_d = c_n sin a' - c_c cos a' + c_d0. Lift slope at alpha0 is exactly a0.

A user gives the polar by what one measures on a section: a0, alpha0, the
static c_l,max and the angle at which it occurs, c_n90, eta_s and c_d0;
:class:`MembranePolar` finds a1 and S that put the static polar's maximum
there (tests check that it does). docs/model.md gives the sources.

Dynamic stall (Goman and Khrabrov): f becomes a state that lags f_static,
    tau1 (c / 2V) df/dt = f_static(alpha' - tau2 (c / 2V) dalpha/dt) - f,
so a fast downstroke stalls late (aero.unsteady).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from aero.errors import ParameterError, check_range

# -- the polar's parameter vector (MembranePolar.as_array) -------------------
PL_A0, PL_ALPHA0, PL_SEP, PL_WIDTH, PL_CN90, PL_ETA, PL_CD0, PL_STALL = range(8)
N_POLAR = 8     # PL_STALL: 1.0 with stall, 0.0 for the attached (inviscid-like) section


@njit(cache=True)
def attached_fraction(alpha_p_rad: float, sep_rad: float, width_rad: float) -> float:
    """f_static: the attached fraction of a section at alpha' (rad) from its
    zero-lift line; 1 at alpha' = 0, 0.5 (1 + e^(-a1/S)) at |alpha'| = a1."""
    x = (abs(alpha_p_rad) - sep_rad) / width_rad
    if x > 700.0:
        return 0.0
    return (1.0 + math.exp(-sep_rad / width_rad)) / (1.0 + math.exp(x))


@njit(cache=True)
def section_forces(alpha_p_rad: float, f: float, polar: np.ndarray) -> tuple[float, float]:
    """(c_n, c_c): normal and chordwise (suction, forward) force coefficients
    in the zero-lift line's axes at alpha' (rad from it) with attached
    fraction f; polar: the (N_POLAR,) vector of MembranePolar. Profile drag
    is not in them (module docstring)."""
    cn, cc, _ = forces_from_trig(math.sin(alpha_p_rad), math.cos(alpha_p_rad), f, polar)
    return cn, cc


@njit(cache=True)
def forces_from_trig(s: float, c: float, f: float, polar: np.ndarray) -> tuple[float, float, float]:
    """(c_n, c_c, c_l) from s = sin alpha', c = cos alpha' (section_forces
    and section_coefficients, with the trigonometry done once by the caller)."""
    a0 = polar[PL_A0]
    cn = f * a0 * s * c + (1.0 - f) * polar[PL_CN90] * s
    cc = f * polar[PL_ETA] * a0 * s * s
    return cn, cc, cn * c + cc * s


@njit(cache=True)
def lift_and_slope(s: float, c: float, f: float, polar: np.ndarray) -> tuple[float, float]:
    """(c_l, dc_l/dalpha') at alpha' (s, c its sine and cosine) with the
    attached fraction f held."""
    a0, eta, cn90 = polar[PL_A0], polar[PL_ETA], polar[PL_CN90]
    cl = forces_from_trig(s, c, f, polar)[2]
    slope = f * a0 * (c * c * c - 2.0 * s * s * c + 3.0 * eta * s * s * c) + (1.0 - f) * cn90 * (c * c - s * s)
    return cl, slope


@njit(cache=True)
def section_coefficients(alpha_p_rad: float, f: float, polar: np.ndarray) -> tuple[float, float]:
    """(c_l, c_d) of the section at alpha' (rad from the zero-lift line) with
    attached fraction f: c_l normal to the flow, c_d along it, profile drag
    included (module docstring)."""
    s = math.sin(alpha_p_rad)
    c = math.cos(alpha_p_rad)
    cn, cc, cl = forces_from_trig(s, c, f, polar)
    return cl, cn * s - cc * c + polar[PL_CD0]


@njit(cache=True)
def static_fraction(alpha_p_rad: float, polar: np.ndarray) -> float:
    """f_static of the polar (1 everywhere without stall)."""
    if polar[PL_STALL] == 0.0:
        return 1.0
    return attached_fraction(alpha_p_rad, polar[PL_SEP], polar[PL_WIDTH])


def static_coefficients(alpha_rad: float | np.ndarray, polar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The static polar: (c_l, c_d) arrays at geometric angles alpha_rad from
    the chord, for a polar vector (MembranePolar.as_array)."""
    a = np.atleast_1d(np.asarray(alpha_rad, dtype=float))
    cl, cd = np.empty(a.shape), np.empty(a.shape)
    for i, x in enumerate(a.flat):
        ap = x - polar[PL_ALPHA0]
        cl.flat[i], cd.flat[i] = section_coefficients(ap, static_fraction(ap, polar), polar)
    return cl, cd


def _peak(polar: np.ndarray) -> tuple[float, float]:
    """(alpha at c_l max from the chord, c_l max) of a static polar, found on a
    0.005 deg grid in 0 ... 45 deg from the zero-lift line."""
    a = polar[PL_ALPHA0] + np.radians(np.arange(0.0, 45.0, 0.005))
    cl, _ = static_coefficients(a, polar)
    i = int(np.argmax(cl))
    return float(a[i]), float(cl[i])


@dataclass(frozen=True)
class MembranePolar:
    """A thin cambered membrane section (module docstring).

    lift_slope_per_rad: a0; zero_lift_aoa_rad: alpha0 (<= 0 with camber);
    cl_max: static maximum lift coefficient; stall_aoa_rad: the angle from
    the chord where it occurs; cn90: separated normal-force coefficient at
    90 deg; suction_efficiency: eta_s; cd0: profile drag at zero lift;
    stall: False for the attached section (f = 1, no separation), the
    inviscid setting of the UVLM comparison.
    """
    lift_slope_per_rad: float = 2.0 * math.pi
    zero_lift_aoa_rad: float = 0.0
    cl_max: float = 1.2
    stall_aoa_rad: float = math.radians(12.0)
    cn90: float = 1.98
    suction_efficiency: float = 1.0
    cd0: float = 0.0
    stall: bool = True

    def __post_init__(self) -> None:
        check_range("polar.lift_slope_per_rad", self.lift_slope_per_rad, 0.0, 10.0, "1/rad", low_open=True)
        check_range("polar.zero_lift_aoa", math.degrees(self.zero_lift_aoa_rad), -15.0, 5.0, "deg")
        check_range("polar.cn90", self.cn90, 0.0, 3.0)
        check_range("polar.suction_efficiency", self.suction_efficiency, 0.0, 1.0)
        check_range("polar.cd0", self.cd0, 0.0, 0.5)
        if self.stall:
            check_range("polar.stall_aoa", math.degrees(self.stall_aoa_rad - self.zero_lift_aoa_rad), 3.0, 30.0,
                        "deg from the zero-lift line")
            attached = self.lift_slope_per_rad * math.sin(self.stall_aoa_rad - self.zero_lift_aoa_rad)
            # the separated plate alone reaches c_n90 sin 45 cos 45 = c_n90 / 2: a lower maximum cannot be the peak
            check_range("polar.cl_max", self.cl_max, 0.5 * self.cn90, 0.97 * attached, low_open=True)
        object.__setattr__(self, "_shape", self._solve_shape() if self.stall else (math.inf, 1.0))

    def _vector(self, sep_rad: float, width_rad: float) -> np.ndarray:
        v = np.zeros(N_POLAR)
        v[PL_A0], v[PL_ALPHA0], v[PL_CN90] = self.lift_slope_per_rad, self.zero_lift_aoa_rad, self.cn90
        v[PL_ETA], v[PL_CD0], v[PL_STALL] = self.suction_efficiency, self.cd0, 1.0 if self.stall else 0.0
        v[PL_SEP], v[PL_WIDTH] = sep_rad, width_rad
        return v

    def _solve_shape(self) -> tuple[float, float]:
        """Separation angle and width that put the static maximum at
        (stall_aoa, cl_max): c_l = cl_max and dc_l/dalpha = 0 there."""
        from scipy.optimize import fsolve  # here: importing scipy.optimize costs 0.3 s

        ap = self.stall_aoa_rad - self.zero_lift_aoa_rad

        def residual(x: np.ndarray) -> list[float]:
            sep, width = x[0], math.exp(min(max(x[1], -9.0), 1.0))
            v = self._vector(sep, width)
            h = 1e-6
            c0 = section_coefficients(ap, attached_fraction(ap, sep, width), v)[0]
            cp = section_coefficients(ap + h, attached_fraction(ap + h, sep, width), v)[0]
            cm = section_coefficients(ap - h, attached_fraction(ap - h, sep, width), v)[0]
            return [c0 - self.cl_max, (cp - cm) / (2 * h)]

        best = None
        starts = [(ap + d, w) for w in (0.01, 0.02, 0.04, 0.08, 0.16) for d in (0.0, -0.03, 0.05, 0.1, 0.2)]
        for sep0, width0 in starts:
            x, _, ok, _ = fsolve(residual, [sep0, math.log(width0)], full_output=True, xtol=1e-12)
            r = residual(x)
            if ok == 1 and abs(r[0]) < 1e-9 and abs(r[1]) < 1e-7:
                sep, width = float(x[0]), math.exp(min(max(float(x[1]), -9.0), 1.0))
                peak_a, peak_cl = _peak(self._vector(sep, width))
                if abs(peak_a - self.stall_aoa_rad) < math.radians(0.05):   # the maximum, not a saddle
                    best = (sep, width)
                    break
        if best is None:
            raise ParameterError(
                f"polar: no smooth stall reaches cl_max {self.cl_max:g} at {math.degrees(self.stall_aoa_rad):g} deg"
                f" with a0 {self.lift_slope_per_rad:g} /rad and cn90 {self.cn90:g}: so late a stall needs a higher cl_max"
                " (or an earlier stall, or more camber)")
        return best

    @property
    def separation_aoa_rad(self) -> float:
        """a1: where f_static has fallen half way, rad from the zero-lift line."""
        return self._shape[0]

    @property
    def separation_width_rad(self) -> float:
        """S: the width of the fall of f_static, rad."""
        return self._shape[1]

    def as_array(self) -> np.ndarray:
        """The (N_POLAR,) vector the njit kernels take (PL_* indices)."""
        return self._vector(*self._shape)

    def coefficients(self, alpha_rad: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Static (c_l, c_d) at angles from the chord, rad."""
        return static_coefficients(alpha_rad, self.as_array())

    def peak(self) -> tuple[float, float]:
        """(angle from the chord, rad; c_l) of the static polar's maximum."""
        return _peak(self.as_array())
