"""atan2 and sincos for the per-step strip loops: within 2 ulp, and vectorisable.

The kernels take one inflow angle atan2(u_z, -u_x) per strip per step (100
a step with 50 strips a wing), and the unsteady model the sine and cosine
of each section's effective angle in every lifting-line iteration. glibc's
atan2, sin and cos are scalar calls of about 10 ns each that stop LLVM from
vectorising a strip loop; these are straight-line arithmetic (selects, no
branches, no calls), so the loops that use them run four strips at a time.

Method: Cephes' atan (S. L. Moshier, Cephes Math Library 2.8, atan.c) on the
octant-reduced ratio a = min(|x|, |y|) / max(|x|, |y|) in [0, 1], with its
reduction (a - 1) / (a + 1) above 0.66 (formed as (min - max) / (min + max),
one division) and its rational P(z)/Q(z), z = t^2,
then the octant restored with pi/2 and pi carried to extra precision
(MOREBITS). tests/aero/test_trig.py measures at most 2 ulp from math.atan2
over pairs spanning 10 decades and over a flight's inflows (where fewer than
1 in 10^4 differ by 2 ulp, a quarter by 1).

A NaN in x or y gives NaN, and signed zeros give math.atan2's angles.
Differences from math.atan2 only where a strip loop never is: two
infinities give NaN (not an odd multiple of pi/4), and |x| + |y| must not
overflow (beyond about 9e307). Angles in rad.

sincos: Cephes' sin and cos (sin.c) on one shared reduction: the octant
j = floor(|x| / (pi/4)), made even, and z = |x| - j pi/4 in [-pi/4, pi/4]
with pi/4 in three parts (DP1-DP3, exact products for |x| below about 1e8),
then both polynomials on z and the quadrant's signs. Kept in floats
(floor, selects), so it vectorises. tests/aero/test_trig.py measures at
most 2 ulp from math.sin and math.cos for |x| <= 100 (the kernels' angles
are within a few rad). Beyond |x| ~ 1e8 it loses accuracy (Cephes returns
0 there with an error; this does not check); NaN and infinities give NaN.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# Cephes atan.c, 0 <= t <= 0.66: atan(t) = t + t z P(z) / Q(z), z = t^2 (Q monic)
_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
      -1.228866684490136173410e2, -6.485021904942025371773e1)
_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
      4.853903996359136964868e2, 1.945506571482613964425e2)
_MOREBITS = 6.123233995736765886130e-17        # pi/2 - float(pi/2)
_PI_4 = 0.78539816339744830962
_PI_2 = 1.57079632679489661923
_PI = 3.14159265358979323846
_REDUCE_ABOVE = 0.66


@njit(cache=True, inline="always", error_model="numpy")
def atan2(y: float, x: float) -> float:
    """The angle of (x, y) from the +x axis, in (-pi, pi], rad (module docstring)."""
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    hi = ay if swap else ax
    lo = ax if swap else ay
    # t = a = lo / hi in [0, 1], or above 0.66 Cephes' (a - 1) / (a + 1), taken as
    # (lo - hi) / (lo + hi): one division (the numerator is exact there, Sterbenz)
    big = lo > _REDUCE_ABOVE * hi
    hi = 1.0 if hi == 0.0 else hi            # 0 at the origin; NaN stays NaN
    t = (lo - hi if big else lo) / (lo + hi if big else hi)
    z = t * t
    p = (((_P[0] * z + _P[1]) * z + _P[2]) * z + _P[3]) * z + _P[4]
    q = ((((z + _Q[0]) * z + _Q[1]) * z + _Q[2]) * z + _Q[3]) * z + _Q[4]
    r = t * (z * p / q) + t
    r = _PI_4 + (r + 0.5 * _MOREBITS) if big else r
    r = (_PI_2 - r) + _MOREBITS if swap else r
    r = (_PI - r) + 2.0 * _MOREBITS if math.copysign(1.0, x) < 0.0 else r   # -0 counts as negative
    return math.copysign(r, y)


# Cephes sin.c: sin(z) = z + z^3 S(z^2), cos(z) = 1 - z^2 / 2 + z^4 C(z^2), |z| <= pi/4
_S = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
      -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_C = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
      2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_DP1, _DP2, _DP3 = 7.85398125648498535156e-1, 3.77489470793079817668e-8, 2.69515142907905952645e-15
_FOUR_OVER_PI = 1.27323954473516268615


@njit(cache=True, inline="always", error_model="numpy")
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x), x in rad (module docstring)."""
    ax = abs(x)
    j = np.floor(ax * _FOUR_OVER_PI)
    j = j + (j - 2.0 * np.floor(0.5 * j))           # odd octants move up: j even
    z = ((ax - j * _DP1) - j * _DP2) - j * _DP3     # in [-pi/4, pi/4]
    zz = z * z
    sp = z + z * (zz * (((((_S[0] * zz + _S[1]) * zz + _S[2]) * zz + _S[3]) * zz + _S[4]) * zz + _S[5]))
    cp = 1.0 - 0.5 * zz + zz * zz * (((((_C[0] * zz + _C[1]) * zz + _C[2]) * zz + _C[3]) * zz + _C[4]) * zz + _C[5])
    q = 0.5 * j - 4.0 * np.floor(0.125 * j)          # quadrant 0..3
    swap = (q == 1.0) | (q == 3.0)
    s = cp if swap else sp
    c = sp if swap else cp
    s = -s if q >= 2.0 else s
    c = -c if (q == 1.0) | (q == 2.0) else c
    return math.copysign(1.0, x) * s, c
