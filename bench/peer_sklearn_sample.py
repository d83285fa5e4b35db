#!/usr/bin/python3
"""scikit-learn's sample_y on a road grid, the peer of bench/grf-sample.sh.

    peer_sklearn_sample.py NX NY DX DY SIGMA2 ELLX ELLY [DATA.csv NUGGET [predict]]

Draws one realization of the SE field (ConstantKernel * RBF, the
hyper-parameters fixed) on the NX x NY grid: the prior (an unfitted
GaussianProcessRegressor) or, with DATA.csv (x,y,z rows) and NUGGET, the
posterior (fit with optimizer=None, then sample_y).  Prints
`seconds WALL CPU` or `failed REASON` (sample_y forms the dense N x N
covariance and factors it: 8 N^2 bytes).  With `predict`, the posterior
mean and standard deviation instead (predict(return_std=True): O(N n)
memory, the data anywhere).  PEER_KERNEL=matern12|matern32|matern52 in
the environment takes sklearn's Matern (nu 0.5, 1.5, 2.5; R&W eq. 4.14,
as roaduq's) instead of the RBF."""
import os
import sys
import time

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern

nx, ny = int(sys.argv[1]), int(sys.argv[2])
dx, dy = float(sys.argv[3]), float(sys.argv[4])
s2, lx, ly = float(sys.argv[5]), float(sys.argv[6]), float(sys.argv[7])
xs, ys = dx * np.arange(nx), dy * np.arange(ny)
G = np.array(np.meshgrid(xs, ys, indexing='ij')).reshape(2, -1).T
NU = {'matern12': 0.5, 'matern32': 1.5, 'matern52': 2.5}
kern = os.environ.get('PEER_KERNEL', 'se')
if kern in NU:
    k = ConstantKernel(s2, 'fixed') * Matern([lx, ly], 'fixed', nu=NU[kern])
else:
    k = ConstantKernel(s2, 'fixed') * RBF([lx, ly], 'fixed')
t0, c0 = time.time(), time.process_time()
try:
    if len(sys.argv) > 8:
        D = np.loadtxt(sys.argv[8], delimiter=',', skiprows=1, ndmin=2)
        gp = GaussianProcessRegressor(k, alpha=float(sys.argv[9]),
                                      optimizer=None)
        gp.fit(D[:, :2], D[:, 2])
    else:
        gp = GaussianProcessRegressor(k, optimizer=None)
    if len(sys.argv) > 10 and sys.argv[10] == 'predict':
        mu, sd = gp.predict(G, return_std=True)
    else:
        z = gp.sample_y(G, 1, random_state=1)
    print('seconds %.3f %.3f' % (time.time() - t0, time.process_time() - c0))
except (MemoryError, ValueError, np.linalg.LinAlgError) as err:
    print('failed %s: %s' % (type(err).__name__, str(err)[:120]))
