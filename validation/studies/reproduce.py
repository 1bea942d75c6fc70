"""Our numbers beside the paper's: Table 4 (plate frequencies) and Table 5 (damping vs fill fraction).

* :func:`table4`: the built-in MITC4 plate's clamped modes, paired with the ANSYS list by
  shape label (never by index, docs/theory.md), and with the test frequencies where the paper
  has them.
* :func:`table5`: the damping ratios of the four excited modes for each fill fraction of
  Table 5, from the L1 model of the paper's scene (centre patch) at that fill - where the
  describing-function map for that fill exists; otherwise NaN and a note (build it with
  ``hcdamp surrogate build``).  Fill 0 is the bare plate, whose damping is the scene's
  input (Table 3).
"""

import time
import warnings

import numpy as np
import xarray as xr

from hcdamp.data import load_ansys_modes, load_damping_table
from hcdamp.data.errors import InputError


def table4(mesh="56x52", count=12):
    """Built-in plate frequencies beside ANSYS Table 4 and the test, paired by (m,n) label.

    Returns
    -------
    xarray.Dataset
        Over ``mode`` (Table 4's rows): ``ansys`` and ``test`` (Hz, from the paper),
        ``ours`` (Hz, NaN when our first `count` modes have no such label),
        ``error_vs_ansys_percent`` and ``error_vs_test_percent``; attrs ``mesh``,
        ``cpu_s``, ``unpaired`` (our labels with no ANSYS counterpart).
    """
    from hcdamp.dem.plate import build_plate, solve_modes

    t = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # label purity of high modes is reported by `hcdamp plate modes`
        ours = solve_modes(build_plate(mesh=mesh), count=count)
    ref = load_ansys_modes()
    labels = list(ours["label"].values)
    f = np.array([ours["frequency"].values[labels.index(lab)] if lab in labels else np.nan
                  for lab in ref["label"].values])
    ansys, test = ref["frequency"].values, ref["test_frequency"].values
    return xr.Dataset(
        {"ansys": ("mode", ansys, {"units": "Hz"}), "test": ("mode", test, {"units": "Hz"}),
         "ours": ("mode", f, {"units": "Hz"}),
         "error_vs_ansys_percent": ("mode", 100 * (f - ansys) / ansys, {"units": "%"}),
         "error_vs_test_percent": ("mode", 100 * (f - test) / test, {"units": "%"})},
        coords={"mode": ref["mode"].values, "label": ("mode", ref["label"].values)},
        attrs={"mesh": mesh, "cpu_s": time.process_time() - t,
               "unpaired": [lab for lab in labels if lab not in set(ref["label"].values)],
               "source": "built-in MITC4 plate, clamped edges (dem.plate)"},
    )


def table5(fidelity="L1", fills=None):
    """Damping ratios of the four excited modes per fill fraction, beside the paper's Table 5.

    Parameters
    ----------
    fidelity : {"L1"}
        Model level (L0 adds no damping, so only L1 is meaningful here).
    fills : sequence of float, optional
        Fill fractions (default Table 5's).

    Returns
    -------
    xarray.Dataset
        Over (fill_fraction, mode): ``exp``, ``comp`` (the paper), ``ours``, ``frequency``
        (Hz, ours), ``error_vs_exp_percent``, ``error_vs_comp_percent``; over
        fill_fraction: ``note`` ("" or why a row is missing) and ``cpu_s``.
    """
    from hcdamp.dem.coupling.scene import load_scene
    from hcdamp.validation.pipeline import model_from_scene

    if fidelity != "L1":
        raise InputError("Table 5 needs particle damping: use fidelity L1 (L0 adds mass only)")
    t5 = load_damping_table()
    fills = t5["fill_fraction"].values if fills is None else np.asarray(fills, dtype=float)
    if np.any((fills < 0) | (fills > 1)):
        raise InputError("fill fractions are fractions in [0, 1] (0.75, not 75)")
    labels = list(t5["label"].values)
    base = load_scene()
    ours = np.full((fills.size, len(labels)), np.nan)
    freq = np.full_like(ours, np.nan)
    notes, cpu = [], []
    for i, fill in enumerate(fills):
        t = time.process_time()
        note = ""
        if fill == 0:
            for k, lab in enumerate(labels):
                ours[i, k] = base.excited_damping.get(lab, base.other_damping)
            note = "bare plate: the scene's input damping (Table 3)"
        else:
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    model = model_from_scene(base.with_fill(float(fill)), "L1")
                got = list(model.modes["label"].values)
                for k, lab in enumerate(labels):
                    if lab in got:
                        j = got.index(lab)
                        ours[i, k] = model.modes["damping_ratio"].values[j]
                        freq[i, k] = model.modes["frequency"].values[j]
                note = "; ".join(str(w.message) for w in caught)
            except InputError as exc:
                note = str(exc)
        notes.append(note)
        cpu.append(time.process_time() - t)
    ref = t5.reindex(fill_fraction=fills, method="nearest", tolerance=1e-6)
    return xr.Dataset(
        {"exp": (("fill_fraction", "mode"), ref["exp"].values), "comp": (("fill_fraction", "mode"), ref["comp"].values),
         "ours": (("fill_fraction", "mode"), ours), "frequency": (("fill_fraction", "mode"), freq, {"units": "Hz"}),
         "error_vs_exp_percent": (("fill_fraction", "mode"), 100 * (ours - ref["exp"].values) / ref["exp"].values),
         "error_vs_comp_percent": (("fill_fraction", "mode"), 100 * (ours - ref["comp"].values) / ref["comp"].values),
         "note": ("fill_fraction", notes), "cpu_s": ("fill_fraction", cpu, {"units": "s"})},
        coords={"fill_fraction": fills, "mode": t5["mode"].values, "label": ("mode", labels)},
        attrs={"source": f"{fidelity} model of the paper's scene (data/scenes/paper_centre.toml) at each fill",
               "paper": t5.attrs["source"]},
    )
