"""The modes schema, and modes to/from NetCDF, UFF 55 and CSV.

A modes Dataset holds, over ``mode``: ``frequency`` (Hz, undamped natural frequency),
``damping_ratio``, ``frequency_ci(mode, bound)`` and ``damping_ratio_ci(mode, bound)``
(bound = "lo", "hi"; 95 %), ``warning`` (str, "" when none), ``reason`` (str: why the damping
ratio could not be estimated, then NaN with NaN intervals; "" when it was) and ``shape(mode, dof)``
complex with dof coords ``channel``, ``x``, ``y`` (m), ``direction``; attrs ``schema``,
``schema_version``, ``method`` and the settings used.
"""

import csv
import io

import numpy as np
import pyuff
import xarray as xr

from data.atomic import atomic_path, write_netcdf
from data.errors import InputError

SCHEMA = "modes"
SCHEMA_VERSION = 1


def make_modes(frequency, damping_ratio, frequency_ci, damping_ratio_ci, shape, dofs, warning, method, reason=None,
               **settings):
    """Build a modes Dataset.

    Parameters
    ----------
    frequency, damping_ratio : array_like, shape (n_modes,)
    frequency_ci, damping_ratio_ci : array_like, shape (n_modes, 2)
        95 % intervals (lo, hi).
    shape : array_like, shape (n_modes, n_dof), complex
    dofs : dict
        ``channel`` (names) and optionally ``x``, ``y`` (m), ``direction`` per DOF.
    warning : sequence of str
        Per mode, "" when none.
    method : str
        Identification method.
    reason : sequence of str, optional
        Per mode, why its damping ratio could not be estimated ("" when it was; then the
        damping ratio and both intervals are NaN).  Default: "" for every mode.
    **settings
        Stored as attrs (numbers, strings or lists of them).
    """
    names = [str(c) for c in dofs["channel"]]
    n = len(names)
    coords = {
        "mode": np.arange(1, len(frequency) + 1),
        "bound": ["lo", "hi"],
        "channel": ("dof", names),
        "x": ("dof", np.asarray(dofs.get("x", np.full(n, np.nan)), dtype=float), {"units": "m"}),
        "y": ("dof", np.asarray(dofs.get("y", np.full(n, np.nan)), dtype=float), {"units": "m"}),
        "direction": ("dof", [str(d) for d in dofs.get("direction", ["+Z"] * n)]),
    }
    ds = xr.Dataset(
        {
            "frequency": ("mode", np.asarray(frequency, dtype=float), {"units": "Hz"}),
            "damping_ratio": ("mode", np.asarray(damping_ratio, dtype=float), {"units": "1"}),
            "frequency_ci": (("mode", "bound"), np.asarray(frequency_ci, dtype=float).reshape(-1, 2),
                             {"units": "Hz", "level": 0.95}),
            "damping_ratio_ci": (("mode", "bound"), np.asarray(damping_ratio_ci, dtype=float).reshape(-1, 2),
                                 {"units": "1", "level": 0.95}),
            "warning": ("mode", np.asarray([str(w) for w in warning], dtype=object)),
            "reason": ("mode", np.asarray([str(w) for w in (reason if reason is not None else [""] * len(frequency))],
                                          dtype=object)),
            "shape": (("mode", "dof"), np.asarray(shape, dtype=complex).reshape(len(frequency), n)),
        },
        coords=coords,
        attrs={"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "method": method,
               **{k: v for k, v in settings.items() if v is not None}},
    )
    return ds


def _number(value):
    """A float, or None for NaN (JSON has no NaN)."""
    value = float(value)
    return value if np.isfinite(value) else None


def _interval(values):
    """[lo, hi], or None when either bound is unknown."""
    lo, hi = (_number(v) for v in values)
    return None if lo is None or hi is None else [lo, hi]


def to_json(modes):
    """The CLI's JSON document of a modes Dataset (keys of DESIGN.md's contract).

    A mode whose damping ratio could not be estimated has ``damping_ratio``,
    ``damping_ratio_ci`` and ``frequency_ci`` null and says why in ``reason`` (null otherwise).
    The document carries the band used (``band_hz``) and what was left out of it (``band_note``).
    """
    out = []
    reason = modes["reason"].values if "reason" in modes else [""] * modes.sizes["mode"]
    for i in range(modes.sizes["mode"]):
        w = str(modes["warning"].values[i])
        out.append({
            "frequency_hz": float(modes["frequency"].values[i]),
            "damping_ratio": _number(modes["damping_ratio"].values[i]),
            "damping_ratio_ci": _interval(modes["damping_ratio_ci"].values[i]),
            "frequency_ci": _interval(modes["frequency_ci"].values[i]),
            "warning": w or None,
            "reason": str(reason[i]) or None,
        })
    doc = {"method": modes.attrs["method"], "modes": out}
    if "band" in modes.attrs:
        doc["band_hz"] = [float(v) for v in np.atleast_1d(modes.attrs["band"])]
        doc["band_note"] = str(modes.attrs.get("band_note", "")) or None
    return doc


def write(modes, path):
    """Write modes to ``.nc``/``.h5`` (NetCDF), ``.uff``/``.unv`` (dataset 55) or ``.csv``, atomically."""
    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix in ("nc", "h5"):
        ds = modes.copy()
        ds["warning"] = ds["warning"].astype(str)
        if "reason" in ds:
            ds["reason"] = ds["reason"].astype(str)
        write_netcdf(ds, path)
    elif suffix in ("uff", "unv"):
        write_uff55(modes, path)
    elif suffix == "csv":
        with atomic_path(path) as tmp:
            tmp.write_text(to_csv(modes))
    else:
        raise InputError(f"unknown modes file type {path!r}; use .nc, .h5, .uff, .unv or .csv")


def _node_numbers(modes):
    """UFF node numbers: the leading digits of channel names ("12Z" -> 12), else 1..n."""
    nums = []
    for name in modes["channel"].values:
        digits = "".join(ch for ch in str(name) if ch.isdigit())
        nums.append(int(digits) if digits else -1)
    if -1 in nums or len(set(nums)) != len(nums):
        nums = list(range(1, len(nums) + 1))
    return np.asarray(nums)


def write_uff55(modes, path):
    """Write modes as UFF dataset 55 (complex eigenvalue, first order; Z components).

    Each mode stores its pole λ = −ζΩ + iΩ√(1−ζ²) (rad/s) and its complex shape as the
    third component of the nodes named by the channels' leading digits.
    """
    nodes = _node_numbers(modes)
    with atomic_path(path, suffix=".uff") as tmp:
        tmp.unlink()
        uff = pyuff.UFF(str(tmp))
        sets = []
        for i in range(modes.sizes["mode"]):
            om = 2 * np.pi * float(modes["frequency"].values[i])
            z = float(modes["damping_ratio"].values[i])
            shape = modes["shape"].values[i]
            zero = np.zeros(shape.size, dtype=complex)
            sets.append(pyuff.prepare_55(
                model_type=1, id1="hcdamp modes", id2=f"method {modes.attrs['method']}", id3="NONE",
                id4="NONE", id5="NONE", analysis_type=3, data_ch=2, spec_data_type=12, data_type=5,
                n_data_per_node=3, r1=zero, r2=zero, r3=shape.astype(complex), node_nums=nodes,
                load_case=1, mode_n=i + 1, eig=complex(-z * om, om * np.sqrt(1 - z * z)),
                modal_a=0j, modal_b=0j))
        uff.write_sets(sets, mode="add")


def read_uff55(path):
    """Read UFF dataset 55 modes (complex eigenvalue or normal mode) into a modes Dataset."""
    try:
        uff = pyuff.UFF(str(path))
        types = uff.get_set_types()
    except Exception as exc:  # pyuff raises bare Exceptions on corrupt files
        raise InputError(f"{path}: not a readable Universal File ({exc})") from None
    idx = [i for i, t in enumerate(types) if int(t) == 55]
    if not idx:
        raise InputError(f"{path}: no dataset 55 (modes) in the file")
    freq, zeta, shapes, nodes = [], [], [], None
    for i in idx:
        d = uff.read_sets(i)
        if "eig" in d:
            lam = complex(d["eig"])
            freq.append(abs(lam) / (2 * np.pi))
            zeta.append(-lam.real / abs(lam))
        else:
            freq.append(float(d["freq"]))
            zeta.append(float(d.get("modal_damp_vis", np.nan)))
        shapes.append(np.asarray(d["r3"], dtype=complex))
        nodes = np.asarray(d["node_nums"], dtype=int)
    n = len(freq)
    nan2 = np.full((n, 2), np.nan)
    return make_modes(freq, zeta, nan2, nan2, np.array(shapes), {"channel": [f"{k}Z" for k in nodes]},
                      [""] * n, "uff55", source=str(path))


def to_csv(modes):
    """CSV text ``mode,frequency_hz,<channel>...`` with real shapes (each rotated to its largest entry)."""
    shape = modes["shape"].values
    k = np.argmax(np.abs(shape), axis=1)
    phase = shape[np.arange(shape.shape[0]), k] / np.maximum(np.abs(shape[np.arange(shape.shape[0]), k]), 1e-300)
    real = (shape / phase[:, None]).real
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["mode", "frequency_hz"] + [str(c) for c in modes["channel"].values])
    for i in range(shape.shape[0]):
        w.writerow([i + 1, repr(float(modes["frequency"].values[i]))] + [repr(float(v)) for v in real[i]])
    return buf.getvalue()


def read_csv(text, source="modes.csv"):
    """Parse ``mode,frequency_hz,<channel>...`` CSV into a modes Dataset (damping unknown: NaN)."""
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows or rows[0][:2] != ["mode", "frequency_hz"] or len(rows[0]) < 3:
        raise InputError(f"{source}: expected a header mode,frequency_hz,<channel>...")
    names = rows[0][2:]
    try:
        data = np.array([[float(v) for v in r[1:]] for r in rows[1:]])
    except ValueError:
        raise InputError(f"{source}: every value after the header must be a number") from None
    if data.ndim != 2 or data.shape[1] != len(names) + 1:
        raise InputError(f"{source}: every row needs a frequency and {len(names)} shape values")
    n = data.shape[0]
    nan2 = np.full((n, 2), np.nan)
    return make_modes(data[:, 0], np.full(n, np.nan), nan2, nan2, data[:, 1:], {"channel": names},
                      [""] * n, "csv", source=source)
