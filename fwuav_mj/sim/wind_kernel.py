"""The wind at a point, for the numba kernels: a steady wind (world, m/s)
plus a frozen field along world x (turbulence, gusts: aero.turbulence),
interpolated linearly and held at its ends. The vehicle flies through the
frozen field, so each strip, the tail, the fin and the fuselage see it at
their own positions."""
from __future__ import annotations

import numpy as np
from numba import njit

from fwuav_mj.sim import layout as L


@njit(cache=True, inline="always")
def wind_at(prm: np.ndarray, field: np.ndarray, x_m: float) -> tuple[float, float, float]:
    """The wind (x, y, z) at world x = x_m, m/s (scalars: no array per call)."""
    w0, w1, w2 = prm[L.P_WIND_X], prm[L.P_WIND_Y], prm[L.P_WIND_Z]
    n = field.shape[0]
    if n == 0:
        return w0, w1, w2
    s = (x_m - prm[L.P_FIELD_X0]) / prm[L.P_FIELD_STEP]
    if s <= 0.0:
        i, t = 0, 0.0
    elif s >= n - 1:
        i, t = n - 2, 1.0
    else:
        i = int(s)
        t = s - i
    return (w0 + ((1.0 - t) * field[i, 0] + t * field[i + 1, 0]), w1 + ((1.0 - t) * field[i, 1] + t * field[i + 1, 1]),
            w2 + ((1.0 - t) * field[i, 2] + t * field[i + 1, 2]))
