"""Modal identification: speed and accuracy of hcdamp's three methods against sdypy-ema, side by side.

Run by hand:  python tests/bench/bench_modal.py [--runs 5]
Writes a Markdown table to stdout (copied into BENCHMARKS.md (modal)).

Data: the exact base-excited sweep of :mod:`hcdamp.ema.synth` (paper's four modes + six weak ones,
13 channels + base, 100 s, 1% noise), processed by :func:`hcdamp.ema.frf.estimate_frf` (Hann, 0.5 Hz,
2/3 overlap) to 13 FRFs x 1761 lines (120-1000 Hz); and 130 analytic FRFs (13 x 10 grid,
1% complex noise) for the large LSCF case.  Peer: sdypy-ema 0.31 LSCF (its `pol_order_high=N`
computes denominator orders 2, 4, ..., 2N; ours is run on the same orders), poles picked by
hand at the true frequencies (`select_closest_poles`), and its LSFD.
"""

import os

# Both codes run with single-threaded BLAS: on a shared, loaded machine threaded BLAS on these small
# matrices is 10-100x slower for either code (hcdamp limits itself with threadpoolctl anyway).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics
import time
import warnings

import numpy as np

from hcdamp.data import read_sensors_csv
from hcdamp.ema import lscf, modal, synth
from hcdamp.ema.frf import estimate_frf
from sdypy import EMA

TRUE_F = np.array([162.7, 541.4, 601.3, 884.5])
TRUE_Z = np.array([0.0227, 0.0142, 0.0158, 0.0098])


def median_time(fn, runs):
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def paired_cpu(ours, peer, runs):
    """Interleaved runs (ours, peer, ours, ...) after one warm-up each.

    Returns median process CPU s of each, the median of the per-run CPU ratios peer/ours (BLAS is
    single-threaded, so CPU = work) and the median per-run wall ratio (hcdamp solves the orders on
    all cores, the peer on one)."""
    ours(), peer()
    cpu, wall = ([], []), ([], [])
    for _ in range(runs):
        for k, fn in enumerate((ours, peer)):
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            cpu[k].append(time.process_time() - c0)
            wall[k].append(time.perf_counter() - t0)
    return (statistics.median(cpu[0]), statistics.median(cpu[1]),
            statistics.median(y / x for x, y in zip(*cpu)), statistics.median(y / x for x, y in zip(*wall)))


def errors(f, z):
    k = [int(np.argmin(np.abs(np.asarray(f) - t))) for t in TRUE_F]
    f, z = np.asarray(f)[k], np.asarray(z)[k]
    return np.max(np.abs(f / TRUE_F - 1)) * 100, np.abs(z / TRUE_Z - 1) * 100


def sdypy_poles(h, f, order):
    m = EMA.Model(frf=h.T, freq=f, lower=f[0], upper=f[-1], pol_order_high=order, frf_form="accelerance")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.get_poles(show_progress=False)
    return m


def naive_half_power(h, f):
    """Classic −3 dB on the raw |H| of the strongest channel: (f2 − f1)/(2 f_peak), linear interpolation."""
    fn, zeta = [], []
    for t in TRUE_F:
        k = np.argmin(np.abs(f - t))
        c = np.argmax(np.abs(h[k]))
        mag = np.abs(h[:, c])
        win = np.flatnonzero(np.abs(f - t) < 20)
        p = win[np.argmax(mag[win])]
        lvl = mag[p] / np.sqrt(2)
        lo = p
        while mag[lo] > lvl:
            lo -= 1
        hi = p
        while mag[hi] > lvl:
            hi += 1
        f1 = np.interp(lvl, [mag[lo], mag[lo + 1]], [f[lo], f[lo + 1]])
        f2 = np.interp(lvl, [mag[hi], mag[hi - 1]], [f[hi], f[hi - 1]])
        fn.append(f[p])
        zeta.append((f2 - f1) / (2 * f[p]))
    return np.array(fn), np.array(zeta)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    rec = synth.simulate_sweep(duration=100.0, noise=0.01, seed=1)
    frf = estimate_frf(rec, band=(120.0, 1000.0))
    f = frf["frequency"].values
    h = frf["frf"].values  # (1761, 13, 1)
    rows = []

    # --- LSCF poles only, 13 FRFs, sdypy order 60 (denominator orders 2..120 step 2)
    rows.append(("LSCF poles, 13 FRFs x 1761 lines, orders 2..120 step 2",
                 *paired_cpu(lambda: lscf.poles_all_orders(h, f, 120, step=2),
                             lambda: sdypy_poles(h[:, :, 0], f, 60), args.runs)))
    t_ours60, _ = median_time(lambda: lscf.poles_all_orders(h, f, 60), args.runs)

    # --- LSCF poles, 130 FRFs, sdypy order 120 (orders 2..240 step 2)
    xs, ys = np.meshgrid(np.linspace(-0.6, 0.6, 13), np.linspace(-0.55, 0.55, 10))
    text = "name,x,y\n" + "\n".join(f"P{i},{x},{y}" for i, (x, y) in enumerate(zip(xs.ravel(), ys.ravel())))
    big_modes = synth.default_modes(read_sensors_csv(text))
    rng = np.random.default_rng(0)
    hb = synth.transmissibility(big_modes, f).values
    hb = hb + 0.01 * np.abs(hb).mean() * (rng.standard_normal(hb.shape) + 1j * rng.standard_normal(hb.shape))
    rows.append(("LSCF poles, 130 FRFs x 1761 lines, orders 2..240 step 2",
                 *paired_cpu(lambda: lscf.poles_all_orders(hb, f, 240, step=2),
                             lambda: sdypy_poles(hb[:, :, 0], f, 120), args.runs)))

    # --- accuracy, 13 FRFs
    acc = []
    for method in ("lscf", "circle", "half-power"):
        t, md = median_time(lambda: modal.identify(frf, method), args.runs)
        fe, ze = errors(md["frequency"].values, md["damping_ratio"].values)
        acc.append((f"hcdamp {method} (automatic, with 95% CI)", t, fe, ze))

    def peer_full():
        m = sdypy_poles(h[:, :, 0], f, 60)
        m.select_closest_poles(TRUE_F, f_window=10)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m.get_constants(whose_poles="own", FRF_ind="all")
        return m

    t, m = median_time(peer_full, args.runs)
    fe, ze = errors(m.nat_freq, m.nat_xi)
    acc.append(("sdypy-ema LSCF order 60 + LSFD, poles picked by hand at the true f", t, fe, ze))
    t, (fn, zn) = median_time(lambda: naive_half_power(h[:, :, 0], f), args.runs)
    fe, ze = errors(fn, zn)
    acc.append(("naive half-power (raw |H|, no compensation/correction)", t, fe, ze))

    print("| case | hcdamp CPU (s) | sdypy-ema CPU (s) | speed-up CPU | speed-up wall |")
    print("|---|---|---|---|---|")
    for name, a, b, ratio, ratio_wall in rows:
        print(f"| {name} | {a:.3f} | {b:.3f} | {ratio:.1f}x | {ratio_wall:.1f}x |")
    print(f"| LSCF poles, 13 FRFs, orders 1..60 (every order, our default), wall | {t_ours60:.3f} | - | - | - |")
    print()
    print("| method | time (s) | max freq. error (%) | damping error per mode 162.7/541.4/601.3/884.5 Hz (%) |")
    print("|---|---|---|---|")
    for name, t, fe, ze in acc:
        print(f"| {name} | {t:.3f} | {fe:.4f} | {' / '.join(f'{v:+.2f}' for v in ze)} |")


if __name__ == "__main__":
    main()
