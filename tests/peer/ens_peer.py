#!/usr/bin/python3
"""numpy/scipy peer of ens-stats: recomputes every column independently
and prints TAP-like `ok - ...` / `not ok - ...` lines (tests/run.sh counts
them).

  ens_peer.py bands BANDS.csv LEVEL Q[,Q...] ENVELOPE(0|1) RUN.csv...
  ens_peer.py metrics PERRUN.csv SUMMARY.csv LEVEL M NEQ ISO RUN.csv...
      ISO: comma list of channel=wk|wd ('-' for none); the other
      channels are rainflow-counted with slope M, N_eq = NEQ.
  ens_peer.py paired-bands ... / paired-metrics ...: the same checks of
      ens-stats --paired, the RUN.csv being A_0.. then B_0..: the
      ensemble is of the differences A_k - B_k (numpy's).

Tolerance: 1e-12 relative to the magnitude of the data compared (at a
time step: the largest |value| across the runs), as the issue asks; the
counts, extremes and coverage fractions exactly; the ISO-weighted metrics
1e-10 (an IIR filter run by scipy in another operation order).

References: numpy mean/std(ddof=1)/quantile (linear), scipy.stats.t (the
quantile polished by Newton on scipy's t.sf, because scipy's t.ppf itself
is off by ~1e-12), scipy.signal.bilinear + sosfilt with sosfilt_zi for the
ISO 2631-1 filters, a four-point rainflow written here.
"""
import math
import sys

import numpy as np
from scipy import signal, stats

RTOL = 1e-12
ISO_RTOL = 1e-10
failed = False
PAIRED = False      # the runs are A_0.., B_0..: the ensemble of A_k - B_k


def ok(cond, what):
    global failed
    print(("ok - " if cond else "not ok - ") + "peer: " + what)
    if not cond:
        failed = True


def read_csv(path):
    """metadata dict, header list, data array (rows)"""
    meta, header, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("#"):
                if "=" in line:
                    k, v = line[1:].split("=", 1)
                    meta[k.strip()] = v.strip()
                continue
            if header is None:
                header = line.split(",")
                continue
            rows.append(line.split(","))
    return meta, header, rows


def numeric(rows, skip=0):
    return np.array([[float(v) for v in r[skip:]] for r in rows])


def t_quantile(p, df):
    t = stats.t.ppf(p, df)
    for _ in range(4):
        t += (stats.t.sf(t, df) - (1 - p)) / stats.t.pdf(t, df)
    return t


def load_runs(paths):
    header = None
    arr = []
    for p in paths:
        _, h, rows = read_csv(p)
        if header is None:
            header = h
        d = numeric(rows)
        idx = [h.index(c) for c in header]
        arr.append(d[:, idx])
    x = np.stack(arr)                   # runs x steps x (1 + channels)
    if PAIRED:
        n = len(paths) // 2
        ok(len(paths) == 2 * n and np.array_equal(x[:n, :, 0], x[n:, :, 0]),
           "paired: %d runs of A and of B on one time grid" % n)
        x = np.concatenate([x[:n, :, :1], x[:n, :, 1:] - x[n:, :, 1:]], axis=2)
    return header[1:], x[0, :, 0], x[:, :, 1:]


def run_names(runs):
    """the run names ens-stats writes: the files, or "A - B" when paired"""
    if not PAIRED:
        return list(runs)
    n = len(runs) // 2
    return ["%s - %s" % (a, b) for a, b in zip(runs[:n], runs[n:])]


def close(a, b, scale, tol=RTOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_nan = np.isnan(a) & np.isnan(b)
    err = np.where(both_nan, 0.0, np.abs(a - b))
    bad = err > tol * np.maximum(scale, 1e-300)
    return not bad.any(), float(np.nanmax(err / np.maximum(scale, 1e-300)))


def qname(q):
    s = "p%.10g" % (100 * q)
    return s.replace(".", "_")


def band_stats(v, qs, level):
    """v: runs x ... ; the band statistics along axis 0"""
    n = v.shape[0]
    mean = v.mean(axis=0)
    std = v.std(axis=0, ddof=1)
    tq = t_quantile((1 + level) / 2, n - 1)
    ci = tq * std / math.sqrt(n)
    pi = tq * std * math.sqrt(1 + 1 / n)
    out = {"n": np.full_like(mean, n), "mean": mean, "std": std,
           "min": v.min(axis=0), "max": v.max(axis=0),
           "ci_mean_lo": mean - ci, "ci_mean_hi": mean + ci,
           "pi_lo": mean - pi, "pi_hi": mean + pi}
    for q in qs:
        out[qname(q)] = np.quantile(v, q, axis=0)
    return out


def check_bands(path, level, qs, envelope, runs):
    chans, t, v = load_runs(runs)
    n = v.shape[0]
    meta, header, rows = read_csv(path)
    got = numeric(rows)
    col = {h: i for i, h in enumerate(header)}
    ok(got.shape[0] == len(t), "%d rows, one per time step" % len(t))
    ok(np.array_equal(got[:, col["t"]], t), "t = the first run's times")
    ref = band_stats(v, qs, level)
    scale = np.abs(v).max(axis=0)       # steps x channels
    worst = {}
    for s in ref:
        good = True
        for c, ch in enumerate(chans):
            g = got[:, col["%s_%s" % (ch, s)]]
            exact = s in ("n", "min", "max")
            good_c, w = close(g, ref[s][:, c], scale[:, c], 0 if exact else RTOL)
            good &= good_c
            worst[s] = max(worst.get(s, 0), w)
        ok(good, "%s of %d channels x %d steps%s (worst %.1e)" % (
            s, len(chans), len(t), " exactly" if s in ("n", "min", "max")
            else " within 1e-12", worst[s]))
    tq = t_quantile((1 + level) / 2, n - 1)
    ok(abs(float(meta["t_quantile"]) - tq) <= 1e-14 * tq,
       "t_quantile %s = scipy's %.17g" % (meta["t_quantile"], tq))
    lo, hi = qname(min(qs)), qname(max(qs))
    for c, ch in enumerate(chans):
        inq = ((v[:, :, c] >= ref[lo][:, c]) & (v[:, :, c] <= ref[hi][:, c])).all(axis=1)
        inp = ((v[:, :, c] >= ref["pi_lo"][:, c]) & (v[:, :, c] <= ref["pi_hi"][:, c])).all(axis=1)
        ok(float(meta[ch + ".inside_q"]) == inq.mean() and
           float(meta[ch + ".inside_pi"]) == inp.mean(),
           "%s: whole-run coverage of the quantile band %g and of the PI %g" %
           (ch, inq.mean(), inp.mean()))
        if envelope:
            s = ref["std"][:, c]
            pos = s > 0
            dev = (np.abs(v[:, pos, c] - ref["mean"][pos, c]) / s[pos]).max(axis=1)
            r = math.ceil(level * (n + 1) - 1e-9)
            k = np.sort(dev)[r - 1]
            ok(abs(float(meta[ch + ".env_k"]) - k) <= RTOL * k,
               "%s: envelope factor k = %.6g (rank %d of %d max deviations)" %
               (ch, k, r, n))
            ok(float(meta[ch + ".inside_env"]) == (dev <= k).mean(),
               "%s: %g of the runs inside the envelope" % (ch, (dev <= k).mean()))
            for side, sign in (("env_lo", -1), ("env_hi", 1)):
                g = got[:, col["%s_%s" % (ch, side)]]
                e = np.where(pos, ref["mean"][:, c] + sign * k * s, ref["mean"][:, c])
                good, w = close(g, e, scale[:, c])
                ok(good, "%s: %s within 1e-12 (worst %.1e)" % (ch, side, w))


# --- per-run metrics -----------------------------------------------------

def reversals(x):
    d = np.diff(x)
    keep = np.zeros(len(x), bool)
    keep[0] = keep[-1] = True
    keep[1:-1] = d[:-1] * d[1:] < 0
    # plateaus: collapse runs of equal values first
    return x[keep]


def rainflow(x, m):
    """four-point rainflow, residue as half cycles: (cycles, damage)"""
    x = x[np.concatenate(([True], np.diff(x) != 0))]
    s = []
    cyc = dmg = 0.0
    for p in reversals(x) if len(x) > 1 else x:
        s.append(p)
        while len(s) >= 4:
            a, b, c, d = s[-4:]
            inner = abs(b - c)
            if inner <= abs(a - b) and inner <= abs(c - d):
                cyc += 1
                dmg += inner ** m
                del s[-3:-1]
            else:
                break
    for a, b in zip(s, s[1:]):
        cyc += 0.5
        dmg += 0.5 * abs(b - a) ** m
    return cyc, dmg


def iso_sos(kind, fs):
    """ISO 2631-1 Annex A sections, prewarped, by scipy's bilinear"""
    warp = lambda f: 2 * fs * math.tan(math.pi * f / fs)
    w1, w2 = warp(0.4), warp(100.0)
    q = 1 / math.sqrt(2)
    secs = [([1, 0, 0], [1, w1 / q, w1 * w1])]
    if fs > 200:
        secs.append(([0, 0, w2 * w2], [1, w2 / q, w2 * w2]))
    f3, f4, q4 = (12.5, 12.5, 0.63) if kind == "wk" else (2.0, 2.0, 0.63)
    w3, w4 = warp(f3), warp(f4)
    secs.append(([0, 1 / w3, 1], [1 / w4 ** 2, 1 / (q4 * w4), 1]))
    if kind == "wk":
        w5, w6 = warp(2.37), warp(3.35)
        g = (w5 / w6) ** 2
        secs.append(([g / w5 ** 2, g / (0.91 * w5), g], [1 / w6 ** 2, 1 / (0.91 * w6), 1]))
    sos = []
    for b, a in secs:
        bz, az = signal.bilinear(b, a, fs)
        bz = np.concatenate((np.zeros(3 - len(bz)), bz))
        az = np.concatenate((np.zeros(3 - len(az)), az))
        sos.append(np.concatenate((bz / az[0], az / az[0])))
    return np.array(sos)


def check_metrics(per_run, summary, level, m, neq, iso, runs, qs=(0.025, 0.5, 0.975)):
    chans, t, v = load_runs(runs)
    n, steps = v.shape[0], v.shape[1]
    dt = t[1] - t[0]
    _, h, rows = read_csv(per_run)
    got = numeric(rows, 2)
    col = {name: i for i, name in enumerate(h[2:])}
    ok(got.shape[0] == n and [r[1] for r in rows] == run_names(runs),
       "per-run table: one row per run, file names in order")
    isoc = dict(s.split("=") for s in iso.split(",")) if iso != "-" else {}
    ref = {}
    for c, ch in enumerate(chans):
        if ch + "_peak" not in col:
            continue                    # not selected (-c)
        x = v[:, :, c]
        ref[ch + "_peak"] = x.max(axis=1)
        ref[ch + "_min"] = x.min(axis=1)
        ref[ch + "_rms"] = np.sqrt((x * x).mean(axis=1))
        if ch in isoc:
            sos = iso_sos(isoc[ch], 1 / dt)
            zi = signal.sosfilt_zi(sos)
            y = np.stack([signal.sosfilt(sos, x[k], zi=zi * x[k, 0])[0] for k in range(n)])
            wrms = np.sqrt((y * y).mean(axis=1))
            ref[ch + "_wrms"] = wrms
            ref[ch + "_vdv"] = ((y ** 4).sum(axis=1) * dt) ** 0.25
            ref[ch + "_crest"] = np.abs(y).max(axis=1) / wrms
        else:
            cd = [rainflow(x[k], m) for k in range(n)]
            ref[ch + "_cycles"] = np.array([a for a, _ in cd])
            ref[ch + "_damage"] = np.array([b for _, b in cd])
            ref[ch + "_del"] = (ref[ch + "_damage"] / neq) ** (1 / m)
    ok(sorted(ref) == sorted(col), "metric columns: %s" % " ".join(sorted(col)))
    for name in sorted(ref):
        exact = name.endswith(("_peak", "_min", "_cycles"))
        tol = 0 if exact else ISO_RTOL if name.endswith(("_wrms", "_vdv", "_crest")) else RTOL
        good, w = close(got[:, col[name]], ref[name], np.abs(ref[name]), tol)
        ok(good, "%s of %d runs %s (worst %.1e)" % (
            name, n, "exactly" if exact else "within %g" % tol, w))
    # the distribution across runs, and the exceedance
    smeta, sh, srows = read_csv(summary)
    scol = {name: i for i, name in enumerate(sh)}
    tq = t_quantile((1 + level) / 2, n - 1)
    good = True
    for r in srows:
        name = r[0]
        x = ref[name]
        st = band_stats(x[:, None], qs, level)
        vals = np.array([float(s) for s in r[1:]])
        scale = np.abs(x).max()
        tol = ISO_RTOL if name.endswith(("_wrms", "_vdv", "_crest")) else RTOL
        for s, e in st.items():
            g = vals[scol[s] - 1]
            if abs(g - e[0]) > tol * scale:
                print("# %s %s: %.17g vs %.17g" % (name, s, g, e[0]))
                good = False
        if "threshold" in scol and not math.isnan(vals[scol["threshold"] - 1]):
            th = vals[scol["threshold"] - 1]
            k = (x > th).sum()
            z = stats.norm.isf((1 - level) / 2)
            ph = k / n
            den = 1 + z * z / n
            cen = (ph + z * z / (2 * n)) / den
            hw = z * math.sqrt(ph * (1 - ph) / n + z * z / (4 * n * n)) / den
            ok(vals[scol["p_exceed"] - 1] == ph and
               abs(vals[scol["p_exceed_lo"] - 1] - max(0, cen - hw)) < 1e-14 and
               abs(vals[scol["p_exceed_hi"] - 1] - min(1, cen + hw)) < 1e-14,
               "%s: P(> %g) = %d/%d and its Wilson interval" % (name, th, k, n))
    ok(good and len(srows) == len(ref),
       "summary: mean, std, quantiles, CI and PI of %d metrics" % len(srows))
    del tq


def main():
    global PAIRED
    if sys.argv[1].startswith("paired-"):
        PAIRED = True
        sys.argv[1] = sys.argv[1][len("paired-"):]
    if sys.argv[1] == "bands":
        path, level, qs, env = sys.argv[2], float(sys.argv[3]), \
            [float(q) for q in sys.argv[4].split(",")], sys.argv[5] == "1"
        check_bands(path, level, qs, env, sys.argv[6:])
    else:
        check_metrics(sys.argv[2], sys.argv[3], float(sys.argv[4]),
                      float(sys.argv[5]), float(sys.argv[6]), sys.argv[7],
                      sys.argv[8:])
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
