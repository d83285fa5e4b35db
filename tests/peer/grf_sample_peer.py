#!/usr/bin/python3
"""Posterior mean of a grf-model on a grid by scikit-learn, the peer of
grf-sample --mean (tests/unit/t_grf_sample.c).

    grf_sample_peer.py MODEL X0 NX DX [Y0 NY DY] [MODEL ...]

Reads the model's kernel (se, matern12/32/52), sigma2, ell, nugget, mean
(zero, const, linear with beta) and data, fits nothing
(optimizer=None: the model's hyper-parameters as they are) and prints
the kriging predictor (GaussianProcessRegressor.predict, R&W eq. 2.23)
at the grid nodes in x-major order, one %.17g per line, model after
model (Y0 NY DY for a 2-D model only).  Exit 3 when
scikit-learn is missing.
"""
import sys

try:
    import numpy as np
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern
except ImportError:
    sys.exit(3)


def read_model(path):
    meta, rows = {}, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith('#'):
                if '=' in line:
                    k, v = line[1:].split('=', 1)
                    meta[k.strip()] = v.strip()
            elif line and not line[0].isalpha():
                rows.append([float(t) for t in line.split(',')])
    return meta, np.array(rows)


def main():
    args = sys.argv[1:]
    while args:
        args = one(args)


def one(args):
    meta, data = read_model(args[0])
    dim = int(meta['dims'])
    x0, nx, dx = float(args[1]), int(args[2]), float(args[3])
    xs = x0 + dx * np.arange(nx)
    if dim == 2:
        y0, ny, dy = float(args[4]), int(args[5]), float(args[6])
        ys = y0 + dy * np.arange(ny)
        G = np.array([[x, y] for x in xs for y in ys])
    else:
        G = xs.reshape(-1, 1)
    X, y = data[:, :dim], data[:, dim]
    ell = [float(t) for t in meta['ell'].split(',')]
    amp = ConstantKernel(float(meta['sigma2']), 'fixed')
    kind = meta['kernel']
    if kind == 'se':
        k = amp * RBF(ell, 'fixed')
    else:
        nu = {'matern12': 0.5, 'exp': 0.5, 'matern32': 1.5,
              'matern52': 2.5}[kind]
        k = amp * Matern(ell, 'fixed', nu=nu)
    beta = [float(t) for t in meta.get('beta', '').split(',') if t]

    def m(P):
        if not beta:
            return np.zeros(len(P))
        v = np.full(len(P), beta[0])
        for d in range(1, len(beta)):
            v += beta[d] * P[:, d - 1]
        return v
    gp = GaussianProcessRegressor(k, alpha=float(meta['nugget']),
                                  optimizer=None, normalize_y=False)
    gp.fit(X, y - m(X))
    mu = gp.predict(G) + m(G)
    sys.stdout.write(''.join('%.17g\n' % v for v in mu))
    return args[7:] if dim == 2 else args[4:]


main()
