"""L1 against L2 on all four excited modes, centre patch 75% (issue 7's cross-validation).

For each excited mode, L1 (harmonic balance, shipped maps) locates the hump of the mode's modal-filtered
transmissibility (:func:`modal_filter`) and its half-power band; six lines across the band are then run by L2 (the
coupled transient, stepped sine, N_rep representative cells, one run per mode and N_rep, cached
as JSON in OUT_DIR, the recording beside it) and by L1 at the same lines.  Both are reduced, at 1Z and at a
modal filter of the 13 sensors that rejects the other excited modes (:func:`modal_filter`), by the same
one-mode fit
(``validation.studies.simulator_tradeoff.sdof_fit``: one mode + a complex constant, least squares
on the six complex points); the table gives ζ of each and their ratio.  L2's CPU time is the run's
own process CPU; L1's is the harmonic balance at the six lines with the modal plate prebuilt.  Each case's
scene retains the plate's modes up to twice its top line (the scene rule), L1 and L2 alike.

Run by hand (one process per mode group to use both cores):

    python tests/bench/bench_l1_l2_modes.py OUT_DIR N_REP [N_REP ...] [--modes "(1,1)" "(3,1)" ...]
    python tests/bench/bench_l1_l2_modes.py OUT_DIR --table N_REP [N_REP ...]

``--layout "0,0;0.2,0"`` copies the centre patch to these centres (m; the humps file is per OUT_DIR, so
give each layout its own).  ``--harmonics 2`` runs L1 with the cells' second harmonic (:mod:`hcdamp.dem.coupling.two_harmonic`; the
same L2 recordings).  ``--damping "(3,3)=0.2"`` overrides an excited mode's modal damping in both (a diagnostic: which
neighbouring mode the cells' second harmonic drives); each case also records the 1Z acceleration's
second-harmonic ratio per line (``L2_second_harmonic_1Z``).
"""

import argparse
from dataclasses import replace
import json
import os
from pathlib import Path
import tempfile
import time
import warnings

import numpy as np
import xarray as xr
from scipy.signal import find_peaks

from hcdamp.data import atomic
from hcdamp.data.atomic import atomic_path
from hcdamp.dem.coupling import harmonic
from hcdamp.dem.coupling.modal import modal_plate, sensor_rows
from hcdamp.dem.coupling.scene import validate_scene
from hcdamp.dem.coupling.transient import simulate_l2
from hcdamp.validation.studies.simulator_tradeoff import (LEAD_IN_DWELLS, first_harmonic, mode1_scene, sdof_fit,
                                                   stepped_transmissibility)

MODES = ("(1,1)", "(3,1)", "(1,3)", "(3,3)")
LINES = 6
DWELL_S = 0.1


def modal_filter(scene, plate_and_modes, label):
    """Sensor weights that pass mode `label` and reject the other three excited modes of :data:`MODES`:
    the min-norm w with ``w . phi_k = 1`` for the target and 0 for the others, from the bare plate's
    shapes at the sensors.

    The same weights combine L1's and L2's 13 transmissibilities, so neighbouring humps ((3,1) under
    (1,3) at 1Z) leave the one-mode fit; the rigid base motion stays as a constant (``sum w``).  Modes
    above the band ((5,1), (1,5), (5,3) when the top line nears 1 kHz) are not rejected: they are
    nearly collinear with these at the 13 sensors (the min-norm weights reached 1e11), and their
    quasi-static part is the fit's complex constant.
    """
    plate, modes = plate_and_modes
    labels = [str(v) for v in modes.label.values]
    gamma = np.abs(modes.participation.values)
    present = [m for m in MODES if m in labels]  # those retained (all up to 2x the top line)
    keep = [max((i for i, v in enumerate(labels) if v == m), key=lambda i: gamma[i]) for m in present]
    rows = sensor_rows(plate, modes.isel(mode=keep), scene.sensor_table())  # (sensor, excited mode)
    cond = np.linalg.cond(rows)
    if cond > 1e3:
        raise RuntimeError(f"modal filter: the modes' shapes at the sensors are ill-conditioned ({cond:.3g})")
    target = np.zeros(len(present))
    target[present.index(label)] = 1.0
    return np.linalg.pinv(rows.T) @ target / np.sign(rows[0, present.index(label)])


def l1_humps(scene, plate_and_modes):
    """Per excited mode: the peak of L1's modal-filtered response nearest its eigenfrequency and six lines
    across its half-power band (bounded by the neighbouring minima), Hz, from a 1 Hz L1 sweep."""
    f = np.arange(100.0, 1000.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol, eq = harmonic.solve_scene(scene, frequency_hz=f, plate_and_modes=plate_and_modes)
    names = [str(v) for v in scene.sensor_table().channel.values]
    t_all = sol.frf.sel(response=names).values[:, :, 0].T
    labels = [str(v) for v in eq.label.values]
    out = {}
    for label in MODES:
        mag = np.abs(modal_filter(scene, plate_and_modes, label) @ t_all)
        f_eq = float(eq.frequency.values[labels.index(label)])
        peaks = find_peaks(mag)[0]
        k = peaks[np.argmin(np.abs(f[peaks] - f_eq))]  # the local maximum nearest L1's eigenfrequency
        lo = k
        while lo > 0 and mag[lo - 1] < mag[lo] and mag[lo] > mag[k] / np.sqrt(2):
            lo -= 1
        hi = k
        while hi < f.size - 1 and mag[hi + 1] < mag[hi] and mag[hi] > mag[k] / np.sqrt(2):
            hi += 1
        out[label] = {"peak_hz": float(f[k]), "l1_eigen_hz": f_eq,
                      "l1_eigen_zeta": float(eq.damping_ratio.values[labels.index(label)]),
                      "lines_hz": [float(round(v, 1)) for v in np.linspace(f[lo], f[hi], LINES)]}
    return out


def _scene(n_rep, lines, damping=None, layout=None):
    """The centre-patch stepped-sine scene at `lines` (:func:`mode1_scene`), with excited-mode damping
    overridden by `damping` and the patch copied to the centres `layout` (m)."""
    scene = mode1_scene(n_rep, 1.0, DWELL_S, lines)
    if damping:
        scene = validate_scene(replace(scene, excited_damping={**scene.excited_damping, **damping}))
    return scene.with_patches(layout) if layout else scene


def _case_path(out_dir, label, n_rep, damping=None, harmonics=1, layout=None):
    """The case's JSON; its L2 recording is the same name with ``.nc`` and without the ``_h2`` tag."""
    tag = "".join(f"_d{k.strip('()').replace(',', '')}-{v:g}" for k, v in sorted((damping or {}).items()))
    tag += "".join(f"_p{x:+.3f}{y:+.3f}" for x, y in (layout or ()))
    return Path(out_dir) / f"{label.strip('()').replace(',', '')}_n{n_rep}{tag}{'_h2' if harmonics == 2 else ''}.json"


def second_harmonic_ratio(rec, lines, channel="1Z"):
    """``|a_2| / |a_1|`` of `channel`'s absolute acceleration over the second half of each dwell."""
    per = rec.sizes["time"] // (len(lines) + LEAD_IN_DWELLS)
    out = []
    for k, f in enumerate(lines):
        seg = rec.isel(time=slice((k + LEAD_IN_DWELLS) * per + per // 2, (k + LEAD_IN_DWELLS + 1) * per))
        t, x = seg.time.values, seg.accel.sel(channel=channel).values.astype(float)
        out.append(float(abs(first_harmonic(x, t, 2 * f)) / abs(first_harmonic(x, t, f))))
    return out


def run_case(out_dir, label, lines, n_rep, guess_hz, damping=None, harmonics=1, layout=None):
    """L2 and L1 (`harmonics` 1 or 2) at the lines of one mode (excited-mode damping overridden by
    `damping`, patches at `layout`); cached in OUT_DIR, the L2 recording shared by both L1s."""
    path = _case_path(out_dir, label, n_rep, damping, harmonics, layout)
    rec_path = _case_path(out_dir, label, n_rep, damping, layout=layout).with_suffix(".nc")
    if path.exists():
        return json.loads(path.read_text())
    scene = _scene(n_rep, lines, damping, layout)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="no retained mode has label")
        warnings.filterwarnings("ignore", message="2 retained modes have label")
        if rec_path.exists():  # the other L1's case, or one whose analysis failed after its L2 run
            rec = xr.load_dataset(rec_path, engine="h5netcdf")
        else:
            rec = simulate_l2(scene, progress=False)
            atomic.write_netcdf(rec, rec_path)
        l2_cpu = float(rec.attrs["cpu_s"])
        n_lead = LEAD_IN_DWELLS * rec.sizes["time"] // (len(lines) + LEAD_IN_DWELLS)
        steady = rec.isel(time=slice(n_lead, None))
        names = [str(v) for v in scene.sensor_table().channel.values]
        per_sensor = [stepped_transmissibility(steady, lines, response=c) for c in names]
        t2_all = np.array([t for t, _ in per_sensor])  # (sensor, line)
        unsteady = np.max(np.abs(per_sensor[0][1]))  # the steady-state check at 1Z
        pm = modal_plate(scene)  # the case's own retained modes (up to 2x its top line), as L2 uses
        c0 = time.process_time()
        sol, _ = harmonic.solve_scene(scene, frequency_hz=np.asarray(lines), plate_and_modes=pm, harmonics=harmonics)
        l1_cpu = time.process_time() - c0
    l1_second = ({"L1_second_harmonic_1Z": (np.abs(sol.frf_2h.sel(response="1Z").values[:, 0])
                                            / np.abs(sol.frf.sel(response="1Z").values[:, 0])).tolist()}
                 if harmonics == 2 else {})
    t1_all = sol.frf.sel(response=names).values[:, :, 0].T
    w = modal_filter(scene, pm, label)
    fits = {f"{lvl}{kind}": dict(zip(("fn_hz", "zeta", "zeta_sigma", "rms"), sdof_fit(lines, T, guess_hz)))
            for lvl, T_all in (("L2", t2_all), ("L1", t1_all))
            for kind, T in (("", T_all[0]), ("_filtered", w @ T_all))}
    out = {"mode": label, "n_rep": n_rep, "dwell_s": DWELL_S, "lines_hz": list(lines),
           "L2_abs_T": np.abs(t2_all[0]).tolist(), "L1_abs_T": np.abs(t1_all[0]).tolist(),
           "L2_abs_T_filtered": np.abs(w @ t2_all).tolist(), "L1_abs_T_filtered": np.abs(w @ t1_all).tolist(),
           "filter_weights": dict(zip(names, w.tolist())),
           "L2_unsteady": float(unsteady), "L2_second_harmonic_1Z": second_harmonic_ratio(rec, lines), **l1_second,
           "harmonics": harmonics,
           "excited_damping": scene.excited_damping, "l2_cpu_s": l2_cpu, "l1_cpu_s": l1_cpu, "fit": fits,
           "cells_per_representative": float(scene.patches[0].cells / n_rep),
           "layout": [list(p.centre) for p in scene.patches]}
    with atomic_path(path, suffix=".json") as tmp:
        Path(tmp).write_text(json.dumps(out, indent=1))
    return out


def table(out_dir, n_reps, damping=None, harmonics=1, layout=None):
    """Markdown table of every cached case: 1Z and the modal-filtered response."""
    print("| mode | lines Hz | N_rep | response | L2 ζ ± 1σ | L1 ζ ± 1σ | L1/L2 − 1 | L2 fn / L1 fn Hz | L2 CPU s "
          "| L1 CPU s | L2 unsteady |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label in MODES:
        for n in n_reps:
            path = _case_path(out_dir, label, n, damping, harmonics, layout)
            if not path.exists():
                continue
            c = json.loads(path.read_text())
            for kind, name in (("", "1Z"), ("_filtered", "modal filter")):
                if "L2" + kind not in c["fit"]:  # a case from before the modal filter
                    continue
                a, b = c["fit"]["L2" + kind], c["fit"]["L1" + kind]
                print(f"| {label} | {c['lines_hz'][0]:g}–{c['lines_hz'][-1]:g} | {n} | {name} "
                      f"| {a['zeta']:.4f} ± {a['zeta_sigma']:.4f} | {b['zeta']:.4f} ± {b['zeta_sigma']:.4f} "
                      f"| {100 * (b['zeta'] / a['zeta'] - 1):+.1f}% | {a['fn_hz']:.1f} / {b['fn_hz']:.1f} "
                      f"| {c['l2_cpu_s']:.0f} | {c['l1_cpu_s']:.2f} | {100 * c['L2_unsteady']:.1f}% |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("n_rep", type=int, nargs="+")
    ap.add_argument("--modes", nargs="+", default=list(MODES))
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--damping", nargs="+", default=[], metavar="LABEL=ZETA",
                    help='override an excited mode\'s damping in L1 and L2, e.g. "(3,3)=0.2"')
    ap.add_argument("--harmonics", type=int, choices=(1, 2), default=1,
                    help="L1 with the cells' second harmonic (2: the two-harmonic maps)")
    ap.add_argument("--layout", default=None, metavar="X,Y;X,Y",
                    help="patch centres in m (default: the centre patch alone)")
    args = ap.parse_args()
    layout = ([tuple(float(v) for v in c.split(",")) for c in args.layout.split(";")] if args.layout else None)
    os.makedirs(args.out_dir, exist_ok=True)
    damping = {k: float(v) for k, v in (d.split("=") for d in args.damping)}
    if args.table:
        table(args.out_dir, args.n_rep, damping, args.harmonics, layout)
        return
    base = _scene(args.n_rep[0], (150.0, 1000.0), layout=layout)  # modes retained to 2000 Hz
    pm = modal_plate(base)
    humps_path = Path(args.out_dir) / "humps.json"
    if not humps_path.exists():
        with atomic_path(humps_path, suffix=".json") as tmp:
            Path(tmp).write_text(json.dumps(l1_humps(base, pm), indent=1))
    humps = json.loads(humps_path.read_text())
    for label in args.modes:
        for n in args.n_rep:
            c = run_case(args.out_dir, label, humps[label]["lines_hz"], n, humps[label]["peak_hz"], damping,
                         args.harmonics, layout)
            print(label, n, json.dumps(c["fit"]), flush=True)


if __name__ == "__main__":
    os.environ.setdefault("HCDAMP_CACHE", tempfile.mkdtemp())
    main()
