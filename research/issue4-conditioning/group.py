"""Chain group product with forward-mode derivatives, and exponential-type factors.

(x*y)_1 = x1 + y1, (x*y)_k = y_k + sum_{j=0}^{k-2} x_{k-j} y1^j / j!   (k >= 2)
Values (P, n), derivatives (P, n, k).
"""
from math import factorial
import numpy as np


def mul(x, dx, y, dy):
    n = x.shape[1]
    z = np.empty_like(x)
    dz = np.empty_like(dx)
    z[:, 0] = x[:, 0] + y[:, 0]
    dz[:, 0] = dx[:, 0] + dy[:, 0]
    y1, dy1 = y[:, 0], dy[:, 0]
    pw = [np.ones_like(y1)]
    for j in range(1, n):
        pw.append(pw[-1] * y1 / j)          # y1^j / j!
    for k in range(1, n):                    # 0-based component k (1-based k+1)
        zk = y[:, k].copy()
        dzk = dy[:, k].copy()
        for j in range(0, k):                # 1-based: x_{k+1-j}, needs k+1-j >= 2
            src = k - j
            if src < 1:
                break
            zk += x[:, src] * pw[j]
            dzk += dx[:, src] * pw[j][:, None]
            if j >= 1:
                dzk += (x[:, src] * pw[j - 1])[:, None] * dy1
        z[:, k] = zk
        dz[:, k] = dzk
    return z, dz


def exp_alg(a, da, b, db):
    """exp(a X1 + sum_i b_i e_i) from the identity, with derivatives.
    a (P,), da (P,k); b (P,n) (b[:,0] ignored), db (P,n,k).
    x1 = a, x_k = sum_{i=2}^{k} b_i a^{k-i} / (k-i+1)!  (1-based)."""
    P, n = b.shape
    x = np.zeros((P, n))
    dx = np.zeros((P, n, da.shape[1]))
    x[:, 0] = a
    dx[:, 0] = da
    apow = [np.ones_like(a)]
    for j in range(1, n):
        apow.append(apow[-1] * a)
    for k in range(1, n):
        for i in range(1, k + 1):
            p = k - i
            c = 1.0 / factorial(p + 1)
            x[:, k] += c * b[:, i] * apow[p]
            dx[:, k] += c * db[:, i] * apow[p][:, None]
            if p >= 1:
                dx[:, k] += (c * b[:, i] * p * apow[p - 1])[:, None] * da
    return x, dx


def product(factors):
    """factors: list of (x, dx); returns x_1 * x_2 * ... (left to right)."""
    z, dz = factors[0]
    for x, dx in factors[1:]:
        z, dz = mul(z, dz, x, dx)
    return z, dz


def circle_factor(alpha, i, n, A, Bv, l_dir, exact=True, trunc=None):
    """exp(A sin(alpha_i) X1 + Bv cos(alpha_i) e_{l_dir})   (l_dir 1-based, >= 2).
    If exact=False: the package's truncated h (only x1, x_{l_dir}, x_{l_dir+1})."""
    P, k = alpha.shape
    s, c = np.sin(alpha[:, i]), np.cos(alpha[:, i])
    a = A * s
    da = np.zeros((P, k)); da[:, i] = A * c
    b = np.zeros((P, n)); db = np.zeros((P, n, k))
    b[:, l_dir - 1] = Bv * c
    db[:, l_dir - 1, i] = -Bv * s
    x, dx = exp_alg(a, da, b, db)
    if not exact:
        keep = np.zeros(n, bool); keep[[0, l_dir - 1]] = True
        if l_dir < n:
            keep[l_dir] = True
        x[:, ~keep] = 0; dx[:, ~keep] = 0
    return x, dx
