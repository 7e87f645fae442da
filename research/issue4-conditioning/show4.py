import numpy as np, sys
from common import *
from fourier import Fourier
n = 4; F = Fourier(n, 2)
for tag in sys.argv[1:]:
    C = np.load(tag).reshape(n, F.B)
    f, lam = normalise(F.vj_from(C.ravel()), n, 2)
    C = C * (lam ** weights(n))[:, None]
    Q = len(F.M)
    names = ["1"] + [f"cos{tuple(m)}" for m in F.M[1:]] + [f"sin{tuple(m)}" for m in F.M[1:]]
    print(tag)
    for k in range(n):
        idx = np.argsort(-abs(C[k]))[:8]
        print(f" f{k+1}:", "  ".join(f"{C[k,i]:+.4f} {names[i]}" for i in idx if abs(C[k,i]) > 1e-3))
