"""The wake lag's coefficients: Wagner's function as exponentials.

alpha_circ / alpha_qs = 1 - sum_i A_i i k / (b_i + i k) at reduced frequency
k = omega c / (2V): states x_i with dx_i/dt = b_i (2V/c) (A_i alpha_qs - x_i)
(aero.unsteady). Plain numpy, so that the vehicle file can name the kinds
without loading the numba kernels.
"""
from __future__ import annotations

import numpy as np

# Jones' (1938) two-term exponential form of Wagner's function
JONES_A = (0.165, 0.335)
JONES_B = (0.0455, 0.3)
# the lag coefficient vector (A1, A2, b1, b2, wake): b in units of 2V/c, or for
# the vortex wake (wake = 1) the inverse filter lengths 1/l_m in 1/m (aero.wake)
LAG_A1, LAG_A2, LAG_B1, LAG_B2, LAG_WAKE = range(5)
N_LAG = 5
LAG_KINDS = ("vortex-wake", "jones-2d", "finite-span", "quasi-steady")


def lag_coefficients(kind: str, aspect_ratio: float, filter_lengths_m: tuple[float, float] | None = None) -> np.ndarray:
    """(A1, A2, b1, b2, wake) of the wake lag.

    vortex-wake: the 3-D shed and trailing wake as two filters of each
    strip's circulation (aero.wake), whose lengths l_m (m) the caller fits
    to the wing (filter_lengths_m): (0, 0, 1/l_1, 1/l_2, 1); the lag states
    are then circulations (m^2/s), not angles.

    jones-2d: Wagner's function in Jones' form (aero.wagner). finite-span:
    Jones' (1940) finite-wing form as DeLaurier (1993) writes it,
    C'(k) = AR/(2 + AR) (F' + i G') with F' + i G' = 1 - C1 i k / (C2 + i k),
    C1 = 0.5 AR / (2.32 + AR), C2 = 0.181 + 0.772 / AR: one state (A1 = C1,
    b1 = C2); the steady factor AR/(2 + AR) is the lifting line's own.
    quasi-steady: no lag.
    """
    if kind == "vortex-wake":
        if filter_lengths_m is None:
            raise ValueError("wake lag: vortex-wake needs the wing's filter lengths (aero.wake)")
        return np.array([0.0, 0.0, 1.0 / filter_lengths_m[0], 1.0 / filter_lengths_m[1], 1.0])
    if kind == "jones-2d":
        return np.array([JONES_A[0], JONES_A[1], JONES_B[0], JONES_B[1], 0.0])
    if kind == "finite-span":
        ar = float(aspect_ratio)
        return np.array([0.5 * ar / (2.32 + ar), 0.0, 0.181 + 0.772 / ar, 1.0, 0.0])
    if kind == "quasi-steady":
        return np.array([0.0, 0.0, 1.0, 1.0, 0.0])
    raise ValueError(f"wake lag: one of {', '.join(LAG_KINDS)}, got {kind!r}")


def lag_transfer(lag: np.ndarray, k: float | np.ndarray) -> complex | np.ndarray:
    """alpha_circ / alpha_qs of the lag at reduced frequency k = omega c / (2V)
    (a per-strip angle lag: not the vortex wake, which couples the strips)."""
    if lag[LAG_WAKE] != 0.0:
        raise ValueError("lag_transfer: the vortex wake is not a per-strip angle lag (aero.wake)")
    ik = 1j * np.asarray(k, dtype=float)
    return 1.0 - lag[LAG_A1] * ik / (lag[LAG_B1] + ik) - lag[LAG_A2] * ik / (lag[LAG_B2] + ik)
