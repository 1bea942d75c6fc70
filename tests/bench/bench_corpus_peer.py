"""hcdamp's LSCF next to sdypy-EMA's LSCF on the FRF files of a real-file corpus.

Usage (from a clone, with the ``peers`` extra installed)::

    python tests/bench/bench_corpus_peer.py CORPUS_FOLDER [--max-order 60] [--derive]

``--derive`` first writes ``CORPUS_FOLDER/derived/pyuff_showcase_roving_hammer_{ascii,58b}.uff``
from pyuff's measured accelerances ``CORPUS_FOLDER/pyuff/data/meas_point_{1,2,3}.txt`` the
way pyuff's documented showcase does (roving hammer, 0-1000 Hz at 1 Hz), with the
installed pyuff as the writer, and ``derived/mpstd_set001_csv_export.csv``: the m+p-type
58b recording ``MPSTD#Set001_2024_10_08_10_27_07.uff`` (4 accelerometers, 3200 Hz) as a
DAQ's CSV export writes it (times with 6 decimals, values with 7 significant digits, the
float32 samples' precision), no public CSV export with a permissive licence having been found.

For every ``.uff``/``.unv`` file of the folder that holds FRFs (dataset 58, types 4/5)
with at least 20 lines above 0 Hz, both tools fit the same band (first line above 0 Hz
to the last line) with the same highest model order: hcdamp by ``ema.modal.identify``
(LSCF, default settings otherwise), sdypy-EMA by ``EMA.Model(...).get_poles()`` and
``select_closest_poles`` at hcdamp's frequencies (its usual way of picking poles
without the interactive chart).  Prints one Markdown table row per mode: the two
frequencies and damping ratios, their relative differences, and whether they meet the
targets (frequency within 0.1%, damping within 25%).
"""

import argparse
import pathlib
import time
import warnings

import numpy as np


def frf_files(root):
    """The corpus files holding FRFs."""
    from hcdamp.data.errors import InputError
    from hcdamp.ema.uff import read_uff_headers

    for p in sorted(pathlib.Path(root).rglob("*")):
        if p.suffix.lower() not in (".uff", ".unv"):
            continue
        try:
            headers = read_uff_headers(p)
        except InputError:
            continue
        if any(h["type"] == 58 and int(h["func_type"]) in (4, 5) for h in headers):
            yield p


def compare(path, max_order):
    """Rows (file, f_hcdamp, f_peer, zeta_hcdamp, zeta_peer, df, dz) for one file."""
    from sdypy import EMA

    from hcdamp.ema.modal import identify
    from hcdamp.ema.uff import read_frf_uff

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = read_frf_uff(path)
    f = ds["frequency"].values
    band = (float(f[f > 0][0]), float(f[-1]))
    if np.count_nonzero((f >= band[0]) & (f <= band[1])) < 20:
        return [], f"{path.name}: fewer than 20 lines above 0 Hz, skipped"
    t0 = time.perf_counter()
    ours = identify(ds, "lscf", band, max_order=max_order)
    t_ours = time.perf_counter() - t0
    h = ds["frf"].values  # (frequency, response, reference)
    flat = h.reshape(h.shape[0], -1).T  # (locations, frequency)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        peer = EMA.Model(frf=flat, freq=f, lower=band[0], upper=band[1], pol_order_high=max_order)
        peer.get_poles(show_progress=False)
        peer.select_closest_poles(list(ours["frequency"].values))
    t_peer = time.perf_counter() - t0
    rows = []
    for fo, zo, fp, zp in zip(ours["frequency"].values, ours["damping_ratio"].values, peer.nat_freq, peer.nat_xi):
        rows.append((path.name, fo, fp, zo, zp, abs(fo - fp) / fp, abs(zo - zp) / zp))
    return rows, f"{path.name}: hcdamp {t_ours:.2f} s, sdypy-EMA {t_peer:.2f} s (order {max_order})"


def derive_showcase(root):
    """Write the showcase's three measured accelerances as UFF 58 (ASCII) and 58b with pyuff."""
    import pyuff

    root = pathlib.Path(root)
    meas = [np.genfromtxt(root / "pyuff" / "data" / f"meas_point_{i}.txt", dtype=complex) for i in (1, 2, 3)]
    (root / "derived").mkdir(exist_ok=True)
    for binary, name in ((0, "ascii"), (1, "58b")):
        path = root / "derived" / f"pyuff_showcase_roving_hammer_{name}.uff"
        path.unlink(missing_ok=True)
        uf = pyuff.UFF(str(path))
        for i in range(3):
            uf.write_sets(pyuff.prepare_58(
                binary=binary, func_type=4, rsp_node=1, rsp_dir=1, ref_dir=1, ref_node=i + 1, data=meas[i],
                x=np.arange(0, 1001), id1="id1", rsp_ent_name="TestCase", ref_ent_name="TestCase",
                abscissa_spacing=1, abscissa_spec_data_type=18, ordinate_spec_data_type=12,
                orddenom_spec_data_type=13), mode="add")


def derive_csv_export(root):
    """Write the m+p-type recording as a CSV export: header 'time [s],NAME [m/s2],...', 6-decimal times."""
    from hcdamp.ema.io import read_recording

    root = pathlib.Path(root)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = read_recording(root / "pyuff" / "data" / "MPSTD#Set001_2024_10_08_10_27_07.uff")
    names = [str(c) for c in rec["channel"].values]
    units = [str(u) for u in rec["unit"].values]
    t = rec["time"].values
    x = rec["accel"].values
    rec.close()
    (root / "derived").mkdir(exist_ok=True)
    with open(root / "derived" / "mpstd_set001_csv_export.csv", "w", encoding="ascii") as fh:
        fh.write("time [s]," + ",".join(f"{n} [{u}]" for n, u in zip(names, units)) + "\n")
        for k in range(t.size):
            fh.write(f"{t[k]:.6f}," + ",".join(f"{v:.7g}" for v in x[:, k]) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus")
    parser.add_argument("--max-order", type=int, default=60)
    parser.add_argument("--derive", action="store_true", help="write the derived showcase files first")
    args = parser.parse_args(argv)
    if args.derive:
        derive_showcase(args.corpus)
        derive_csv_export(args.corpus)
    print("| file | f hcdamp (Hz) | f sdypy-EMA (Hz) | zeta hcdamp | zeta sdypy-EMA | df | dzeta | targets |")
    print("|---|---|---|---|---|---|---|---|")
    notes = []
    for path in frf_files(args.corpus):
        rows, note = compare(path, args.max_order)
        notes.append(note)
        for name, fo, fp, zo, zp, df, dz in rows:
            ok = "yes" if df <= 1e-3 and dz <= 0.25 else "no"
            print(f"| {name} | {fo:.3f} | {fp:.3f} | {zo:.5f} | {zp:.5f} | {100 * df:.3f}% | {100 * dz:.1f}% | {ok} |")
    for n in notes:
        print(n)


if __name__ == "__main__":
    main()
