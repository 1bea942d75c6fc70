"""Small synthetic report inputs with known answers.

The "test" is the exact transmissibility of ema.synth's default modal model (the
paper's four excited modes, Table 3, plus six weak ones) with noise; the "model" is
the built-in plate on a coarse mesh.  Identified modes are the synth's true modes,
slightly perturbed per method, so the mode table's pairing has a known answer: the
four rows pair with the plate's (1,1), (3,1), (1,3), (3,3) modes.
"""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data import load_bare_modes, load_damping_table, load_plate, load_sensors
from hcdamp.dem.plate.interp import point_operator
from hcdamp.dem.plate.model import build_plate
from hcdamp.dem.plate.modes import solve_modes
from hcdamp.ema.synth import default_modes, transmissibility
from hcdamp.validation.report import ReportInputs

CHANNELS = ("1Z", "2Z", "5Z", "10Z")


def _frf_dataset(h, coherence, label):
    ds = xr.Dataset({"frf": h, "coherence": coherence})
    ds.attrs.update(schema="frf", units="g/g", estimator="H1", window="hann", label=label)
    return ds


def _modes(freq, zeta, rel_ci, method):
    n = len(freq)
    return xr.Dataset(
        {
            "frequency": ("mode", freq, {"units": "Hz"}),
            "damping_ratio": ("mode", zeta, {"units": "1"}),
            "frequency_ci": (("mode", "bound"), np.stack([freq * (1 - 1e-3), freq * (1 + 1e-3)], 1)),
            "damping_ratio_ci": (("mode", "bound"), np.stack([zeta * (1 - rel_ci), zeta * (1 + rel_ci)], 1)),
            "warning": ("mode", [""] * (n - 1) + ["isolated -3 dB points not found"]),
        },
        coords={"mode": np.arange(1, n + 1), "bound": ["lo", "hi"]},
        attrs={"schema": "modes", "method": method},
    )


def _mac(a, b):
    a, b = np.asarray(a), np.asarray(b)
    num = np.abs(a.conj() @ b.T) ** 2
    return num / np.outer(np.sum(np.abs(a) ** 2, 1), np.sum(np.abs(b) ** 2, 1))


@pytest.fixture(scope="session")
def plate_modes():
    plate = build_plate(mesh="14x13")
    return plate, solve_modes(plate, count=10)


@pytest.fixture(scope="session")
def report_inputs(plate_modes, rng_seed):
    plate, fe = plate_modes
    sensors = load_sensors()
    truth = default_modes(sensors)
    bare = load_bare_modes()
    excited = truth.where(truth["label"].isin(list(bare["label"].values)), drop=True)
    f_true = excited["frequency"].values
    z_true = excited["damping_ratio"].values
    rng = np.random.default_rng(rng_seed(1))
    freq = np.arange(10.0, 1000.0, 0.5)
    h = transmissibility(truth, freq)
    noise = 0.01 * np.abs(h) * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    coh = xr.full_like(np.abs(h), 0.99).rename("coherence")
    test = _frf_dataset(h + noise, coh, "test")
    model_truth = truth.copy()
    model_truth["frequency"] = truth["frequency"] * 1.02
    model = _frf_dataset(transmissibility(model_truth, freq), coh, "L0 model")

    modes = {
        "lscf": _modes(f_true * 1.0005, z_true * 1.01, 0.05, "lscf"),
        "half-power": _modes(f_true * 0.999, z_true * 1.04, 0.1, "half-power"),
        "circle": _modes(f_true[:3] * 1.001, z_true[:3] * 0.98, 0.08, "circle"),
    }
    # Expanded "test" shapes: the model modes paired by label, so the MAC is known.
    labels = list(fe["label"].values)
    idx = [labels.index(lab) for lab in excited["label"].values]
    uz = fe["component"].values == "UZ"
    expanded = fe.isel(mode=idx, dof=np.flatnonzero(uz))[["shape"]].assign_coords(mode=np.arange(1, 5))
    expanded["frequency"] = ("mode", f_true)
    expanded["method_used"] = ("mode", ["ems", "ems", "serep", "ems"])
    expanded["warning"] = ("mode", ["", "gap to pinned mode 1.8%", "", ""])
    op = point_operator(plate, sensors["x"].values, sensors["y"].values)
    model_at_sensors = (op.w @ fe["shape"].values.T).T
    test_at_sensors = excited["modal_constant"].values
    correlation = xr.Dataset({"mac": (("mode", "model_mode"), _mac(test_at_sensors, model_at_sensors))})

    t5 = load_damping_table()
    ours = xr.DataArray(
        np.stack([bare["damping_ratio"].values, z_true * 1.8]),
        dims=("fill_fraction", "mode"),
        coords={"fill_fraction": [0.0, 0.75], "mode": t5["mode"].values},
        attrs={"label": "this run (synthetic)"},
    )
    timings = xr.Dataset(
        {"cpu_s": ("method", [0.8, 0.02, 0.05]), "damping_error": ("method", [0.01, 0.04, np.nan])},
        coords={"method": ["lscf", "half-power", "circle"]},
    )
    stab_rows = []
    for order in range(4, 41, 2):
        for f in f_true:
            stab_rows.append((order, f * (1 + 0.002 * rng.standard_normal()), True, order > 6, order > 10))
        stab_rows.append((order, rng.uniform(10, 1000), False, False, False))
    cols = list(zip(*stab_rows))
    stab = xr.Dataset(
        {
            "order": ("pole", np.asarray(cols[0])),
            "frequency": ("pole", np.asarray(cols[1]), {"units": "Hz"}),
            "stable_frequency": ("pole", np.asarray(cols[2])),
            "stable_damping": ("pole", np.asarray(cols[3])),
            "stable": ("pole", np.asarray(cols[4])),
        }
    )
    props = load_plate()
    return ReportInputs(
        test_frf=test,
        modes=modes,
        model_frf=model,
        model_modes=fe[["frequency"]].assign(damping_ratio=("mode", np.full(10, 0.015))),
        stabilization=stab,
        expanded=expanded,
        correlation=correlation,
        damping_by_fill=ours,
        timings=timings,
        sensors=sensors,
        plate_size=(props.length_m, props.width_m),
        settings={"resolution_hz": 0.5, "window": "hann", "overlap": 0.667},
        commands=["hcdamp frf rec.nc -o frf.nc", "hcdamp modal frf.nc --method lscf -o lscf.nc"],
        warnings=["virtual test simulated with ema.synth (exact modal sweep), not L1"],
    )
