"""Package tracker, unicycle + 2 trailers, straight line (0.5 m/s), precision 0.5: effort."""
import sys, time
sys.path.insert(0, "/work/main/src")
import numpy as np
import transverse as tv
from transverse.report import default_initial
t = time.time()
veh = tv.make_vehicle("unicycle-trailers", hitches=[0.6, 0.6])
tr = tv.Tracker.for_vehicle(veh, 0.5)
print("eps, eta", tr.eps, tr.eta, "mu", tr.f.mu, "derive", round(time.time() - t, 1), "s", flush=True)
for off in ((0.0, 0.0, 0.0), (0.1, -0.1, 0.1)):
    q0 = default_initial(veh, np.zeros(3), offset=off)
    res = tv.simulate(tr, "line", q0, 30.0)
    c = np.asarray(res.controls); a = np.asarray(res.alpha); tt = np.asarray(res.t)
    late = tt > 15
    print("offset", off, "max |v0|, |w0| all:", np.abs(c).max(0).round(2), " after 15 s:", np.abs(c[late]).max(0).round(3),
          " alpha end", (a[-1] % (2*np.pi)).round(3), flush=True)
    m = res.metrics(transient=10.0); print("  metrics", {k: m[k] for k in list(m)[:8]})
print(time.time() - t)
