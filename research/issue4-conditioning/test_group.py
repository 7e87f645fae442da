import numpy as np
from common import *
from group import *
# check: truncated product h_n * ... * h_3 == package baseline
for n in (4, 5, 6):
    mu = stored_coefficients()[n]["mu"]
    a = np.random.default_rng(0).uniform(0, 6.3, (50, n - 2))
    facs = [circle_factor(a, l - 3, n, mu[l - 3], mu[l - 3] ** (l - 2), l - 1, exact=False) for l in range(n, 2, -1)]
    z, dz = product(facs)
    v, j = baseline_vj(n)(a)
    print(n, abs(z - v).max(), abs(dz - j).max())
# derivative check of exact exp product
n = 5; mu = stored_coefficients()[n]["mu"]
def vj(a):
    return product([circle_factor(a, l - 3, n, mu[l - 3], mu[l - 3] ** (l - 2), l - 1) for l in range(n, 2, -1)])
a = np.random.default_rng(1).uniform(0, 6.3, (3, 3)); e = 1e-6
z, dz = vj(a)
num = np.stack([(vj(a + e * np.eye(3)[i])[0] - vj(a - e * np.eye(3)[i])[0]) / 2 / e for i in range(3)], -1)
print("exact-exp jac err", abs(num - dz).max())
