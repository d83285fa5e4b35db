#!/usr/bin/python3
"""bench/peer_sklearn_fit.py — the peer of grf-fit: scikit-learn's
GaussianProcessRegressor on the same data and model (zero mean,
anisotropic squared exponential or Matern 3/2 times a constant, plus white
noise), its L-BFGS-B optimiser with n_restarts_optimizer restarts.

usage: peer_sklearn_fit.py FILE.csv [se|matern32] [RESTARTS] [SEED]
prints: seconds (wall), cpu_seconds (this process, all threads),
log-likelihood, sigma2, ell..., nugget (one line each as
key value).  The CSV has columns x,y,z (or x,z) after # comment lines."""
import sys, time
import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, Matern, WhiteKernel, ConstantKernel

path = sys.argv[1]
kind = sys.argv[2] if len(sys.argv) > 2 else "se"
restarts = int(sys.argv[3]) if len(sys.argv) > 3 else 5
seed = int(sys.argv[4]) if len(sys.argv) > 4 else 0
lines = [l for l in open(path) if not l.startswith("#")]
head = lines[0].strip().split(",")
data = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
cols = [head.index(c) for c in ("x", "y") if c in head]
X = data[:, cols]
y = data[:, head.index("z")]
d = X.shape[1]
# bounds as wide as grf-fit's (scikit-learn's defaults stop the noise at
# 1e-5, which would cap its likelihood on smooth data)
lb = (1e-4, 1e5)
base = RBF(length_scale=np.ones(d), length_scale_bounds=lb) if kind == "se" \
    else Matern(length_scale=np.ones(d), length_scale_bounds=lb, nu=1.5)
kernel = ConstantKernel(1.0, constant_value_bounds=(1e-10, 1e5)) * base + \
    WhiteKernel(1e-2, noise_level_bounds=(1e-14, 1e2))
gp = GaussianProcessRegressor(kernel=kernel, n_restarts_optimizer=restarts,
                              random_state=seed, normalize_y=False)
t0 = time.time()
c0 = time.process_time()
gp.fit(X, y)
t = time.time() - t0
c = time.process_time() - c0
k = gp.kernel_
print("seconds", t)
print("cpu_seconds", c)
print("loglik", repr(gp.log_marginal_likelihood_value_))
print("sigma2", repr(k.k1.k1.constant_value))
for i, l in enumerate(np.atleast_1d(k.k1.k2.length_scale)):
    print("ell%d" % i, repr(l))
print("nugget", repr(k.k2.noise_level))
