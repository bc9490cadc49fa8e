"""Wake lag of a thin section: Wagner's indicial response as two states.

The circulatory lift of a section does not follow its angle of attack at
once: after a step in angle it grows as Wagner's function phi(s) of the
distance travelled in semi-chords, s = 2 V t / c. Jones' (1938) two-term
exponential form,

    phi(s) = 1 - A1 exp(-b1 s) - A2 exp(-b2 s),
    A1 = 0.165, b1 = 0.0455, A2 = 0.335, b2 = 0.3,

is a linear system with two lag states per strip (docs/model.md, unsteady
circulation):

    dx_i/dt = -b_i (2V/c) x_i + A_i b_i (2V/c) alpha_qs,
    alpha_circ = (1 - A1 - A2) alpha_qs + x1 + x2,

driven by the quasi-steady angle alpha_qs (from the 3/4-chord normal
velocity). Its frequency response for alpha_qs = exp(i omega t), reduced
frequency k = omega c / (2V), approximates Theodorsen's function
C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the second kind);
tests/aero compare the two. Pure numpy/numba; SI units, angles in rad.
"""
from __future__ import annotations

import numpy as np
from numba import njit

import aero.lag
from aero.lag import JONES_A, JONES_B
from aero.numba_cache import drop_stale_cache

# the modules whose kernels or constants these kernels compile in (aero.numba_cache)
drop_stale_cache(__file__, (aero.lag,))

N_STATES = 2


def wagner_jones(s: float | np.ndarray) -> float | np.ndarray:
    """Jones' Wagner function phi(s) (dimensionless), s >= 0 in semi-chords."""
    s = np.asarray(s, dtype=float)
    return 1.0 - JONES_A[0] * np.exp(-JONES_B[0] * s) - JONES_A[1] * np.exp(-JONES_B[1] * s)


@njit(cache=True)
def lag_derivatives(x: np.ndarray, alpha_qs_rad: float, speed_mps: float, chord_m: float,
                    out: np.ndarray) -> None:
    """dx/dt (2,) of the two lag states x (2,) for alpha_qs (rad) at airspeed
    speed_mps and chord chord_m (the states are angles, rad; rates rad/s)."""
    rate = 2.0 * speed_mps / chord_m
    out[0] = JONES_B[0] * rate * (JONES_A[0] * alpha_qs_rad - x[0])
    out[1] = JONES_B[1] * rate * (JONES_A[1] * alpha_qs_rad - x[1])


@njit(cache=True)
def circulatory_angle(x: np.ndarray, alpha_qs_rad: float) -> float:
    """The angle the circulation sees (rad): (1 - A1 - A2) alpha_qs + x1 + x2."""
    return (1.0 - JONES_A[0] - JONES_A[1]) * alpha_qs_rad + x[0] + x[1]


@njit(cache=True)
def lag_step(x: np.ndarray, alpha_qs_rad: float, speed_mps: float, chord_m: float, dt_s: float) -> None:
    """Advance the lag states x (2,) in place by dt_s, exactly for an
    alpha_qs and speed held over the step (zero-order hold)."""
    rate = 2.0 * speed_mps / chord_m
    for i in range(N_STATES):
        decay = np.exp(-JONES_B[i] * rate * dt_s)
        x[i] = decay * x[i] + (1.0 - decay) * JONES_A[i] * alpha_qs_rad


def jones_transfer(k: float | np.ndarray) -> complex | np.ndarray:
    """Frequency response alpha_circ / alpha_qs of the two-state lag at
    reduced frequency k = omega c / (2V): 1 - sum_i A_i i k / (b_i + i k)."""
    ik = 1j * np.asarray(k, dtype=float)
    return 1.0 - sum(a * ik / (b + ik) for a, b in zip(JONES_A, JONES_B))


def theodorsen(k: float | np.ndarray) -> complex | np.ndarray:
    """Theodorsen's function C(k) = H1(k) / (H1(k) + i H0(k)), k > 0, with
    Hankel functions of the second kind (scipy)."""
    from scipy.special import hankel2
    k = np.asarray(k, dtype=float)
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)
