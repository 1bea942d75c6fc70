"""UFF 58b time histories: hcdamp's vectorised writer/reader vs pyuff's, side by side.

14 channels x ``--duration`` s at 12.8 kHz.  pyuff writes 58b doubles one
``struct.pack`` per value; ours writes float32 with one ``tobytes`` per channel.  Each
file is read back by the other library (round trip), and pyuff's writer is tried in
mode='overwrite' to show how it damages files.  Medians of ``--runs`` runs.

Run:  python tests/bench/bench_frf_uff.py [--duration 10] [--runs 3]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pyuff

from hcdamp import ema

FS, N_CH = 12800.0, 14


def median(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def pyuff_sets(rec):
    sets = []
    for i, name in enumerate(rec["channel"].values):
        sets.append(pyuff.prepare_58(
            binary=1, func_type=1, rsp_node=i + 1, rsp_dir=3, ref_node=0, ref_dir=0, id1=str(name),
            data=rec["accel"].values[i].astype(np.float64), x=rec["time"].values, abscissa_spacing=1,
            abscissa_min=0.0, abscissa_inc=1 / FS, ordinate_axis_units_lab="g", ordinate_spec_data_type=12,
            abscissa_spec_data_type=17, orddenom_spec_data_type=0, z_axis_spec_data_type=0))
    return sets


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    data = rng.standard_normal((N_CH, int(args.duration * FS))).astype(np.float32)
    rec = ema.make_recording(data, [f"{i + 1}Z" for i in range(N_CH - 1)] + ["base"], FS)
    tmp = Path(tempfile.mkdtemp())
    ours_path, peer_path = tmp / "ours.uff", tmp / "peer.uff"

    def write_ours():
        ema.write_recording_uff(rec, ours_path)

    def write_peer():
        if peer_path.exists():
            peer_path.unlink()
        pyuff.UFF(str(peer_path)).write_sets(pyuff_sets(rec), mode="add")

    t_w_ours, t_w_peer = median(write_ours, args.runs), median(write_peer, args.runs)
    t_r_ours = median(lambda: ema.read_recording(ours_path), args.runs)
    t_r_peer = median(lambda: pyuff.UFF(str(ours_path)).read_sets(), args.runs)
    # round trips: ours -> pyuff and pyuff -> ours
    peer_read = pyuff.UFF(str(ours_path)).read_sets()
    ok_peer = all(np.array_equal(s["data"], row) for s, row in zip(peer_read, data))
    ok_ours = np.array_equal(ema.read_recording(peer_path)["accel"].values, data)
    over = tmp / "over.uff"
    pyuff.UFF(str(over)).write_sets(pyuff_sets(rec)[:2], mode="overwrite")
    try:
        damaged = len(pyuff.UFF(str(over)).read_sets()) != 2
    except Exception:
        damaged = True
    print(f"| 58b, {N_CH} ch x {args.duration:g} s | hcdamp (s) | pyuff (s) | pyuff / hcdamp |")
    print("|---|---|---|---|")
    print(f"| write | {t_w_ours:.3f} | {t_w_peer:.3f} | {t_w_peer / t_w_ours:.0f}x |")
    print(f"| read | {t_r_ours:.3f} | {t_r_peer:.3f} | {t_r_peer / t_r_ours:.1f}x |")
    print(f"\nours -> pyuff reader exact: {ok_peer}; pyuff -> our reader exact: {ok_ours}; "
          f"pyuff mode='overwrite' file damaged: {damaged}; file sizes ours {ours_path.stat().st_size / 2**20:.1f} MB "
          f"(float32), pyuff {peer_path.stat().st_size / 2**20:.1f} MB (float64)")


if __name__ == "__main__":
    main()
