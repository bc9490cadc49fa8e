"""aero.loads.mirror_matvec: the register-blocked product through the mirror
blocks equals the full product, and bit for bit the plain sum in its order."""
import numpy as np
import pytest
from numba import njit

from aero.lifting_line import mirror_halves
from aero.loads import mirror_matvec


@njit
def _plain(halves, x, out):
    """Each row's sums over j ascending, a multiply then an add: the order
    mirror_matvec documents, in scalars."""
    n2 = x.shape[0]
    n = n2 // 2
    for k in range(n):
        s = a = 0.0
        for j in range(n):
            s += halves[0, j, k] * (x[j] + x[n2 - 1 - j])
            a += halves[1, j, k] * (x[j] - x[n2 - 1 - j])
        out[k], out[n2 - 1 - k] = s + a, s - a


@pytest.mark.parametrize("n", [1, 3, 4, 5, 13, 16, 17, 33, 50, 64])
def test_equals_the_full_product_and_the_plain_sum(n):
    rng = np.random.default_rng(n)
    M = rng.standard_normal((2 * n, 2 * n))
    M = 0.5 * (M + M[::-1, ::-1])           # mirror-symmetric, as two identical wings make G
    halves = mirror_halves(M)
    x = rng.standard_normal(2 * n)
    out, plain = np.empty(2 * n), np.empty(2 * n)
    mirror_matvec(halves, x, out)
    _plain(halves, x, plain)
    assert np.array_equal(out, plain)
    np.testing.assert_allclose(out, M @ x, rtol=0, atol=1e-13 * np.abs(M).sum(axis=1).max() * np.abs(x).max())
