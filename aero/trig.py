"""atan2 for the per-step strip loops: exact to 2 ulp, and vectorisable.

The kernels take one inflow angle atan2(u_z, -u_x) per strip per step (100
a step with 50 strips a wing). glibc's atan2 is a scalar call of about 10 ns
that stops LLVM from vectorising the strip loop; this one is straight-line
arithmetic (selects, no branches, no calls), so the loop that uses it runs
four strips at a time.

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
"""
from __future__ import annotations

import math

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
