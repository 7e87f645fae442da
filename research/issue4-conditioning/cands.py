"""The n = 5 candidates found, as unit functions (max |f| = 1), for phys.py / report."""
import os
import numpy as np
from common import baseline_vj, normalise
from fourier import Fourier


def CANDIDATES5():
    n = 5
    yield "baseline (package)", baseline_vj(n)
    from struct_cands import unit, SPECS
    for kind in ("smin", "effu"):
        fn = f"struct_exact5_{kind}.npy"
        if os.path.exists(fn):
            f, _ = unit(SPECS["exact5"][1], np.load(fn), n, True, 24)
            yield f"exact-exp mu ({kind})", f
    import struct2
    for kind in ("smin", "effu"):
        fn = f"struct2_n5_{kind}.npy"
        if os.path.exists(fn):
            yield f"exact-exp A,B ({kind})", struct2.unit_scaled(n, np.load(fn), 24)
    F = Fourier(n, 2)
    for fn, name in (("fourier5_K2.npy", "Fourier K2 (smin)"), ("fourier5_effu.npy", "Fourier K2 (effu)"),
                     ("fourier5box_lineu.npy", "Fourier K2 box (lineu)")):
        if os.path.exists(fn):
            yield name, F.vj_from(np.load(fn))
    for fn, name in (("fourier5_s2_effu.npy", "Fourier K2 from A,B (effu)"),):
        if os.path.exists(fn):
            yield name, Fourier(n, 2).vj_from(np.load(fn))


def EXTRA5():
    n = 5
    for fn, K, name in (("fourier5_K3mix.npy", 3, "Fourier K3 (effu+smin)"),):
        if os.path.exists(fn):
            yield name, Fourier(n, K).vj_from(np.load(fn))
