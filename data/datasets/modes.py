"""The modes contract: identified (or read) modes as an ``xarray.Dataset``.

One module owns the modes dataset of every producer — modal identification
(:mod:`hcdamp.ema.modal`), UFF 55 and CSV readers (:mod:`hcdamp.ema.modes`): its schema
version, its constructor (:func:`make_modes`) and its validator (:func:`check_modes`).

Schema (version 1)
------------------
Data variables, over ``mode`` (1, 2, ...)

``frequency(mode)``
    Undamped natural frequency, Hz (attr ``units = "Hz"``), finite and positive — also for
    a mode whose damping ratio could not be estimated.
``damping_ratio(mode)``
    Viscous damping ratio, 1; NaN only where ``reason`` says why (a failed estimate is no
    number).
``frequency_ci(mode, bound)``, ``damping_ratio_ci(mode, bound)``
    95 % intervals (bound = "lo", "hi"; attr ``level = 0.95``), Hz and 1; NaN = unknown.
``warning(mode)``
    Text, "" when none.
``reason(mode)``
    Text: why the damping ratio is not known ("" when it is).
``shape(mode, dof)``
    Complex mode shape at the DOFs (rows are modes).  The correlation functions of
    :mod:`hcdamp.data.correlation` take shapes as (dof, mode): pass ``shape.values.T``.

Coordinates over ``dof``: ``channel`` (unique names), ``x``, ``y`` (m, NaN = unknown),
``direction`` (text, "+Z").

Attributes: ``schema = "modes"``, ``schema_version`` (int), ``method`` (text: "lscf",
"circle-fit", "half-power", "uff55", "csv", ...), and the settings of the producer
(numbers, text, lists of them: ``band``, ``band_note``, ``source``, ...).

Version 0 (files without ``schema_version``): same layout.  Files of older hcdamp versions
have no ``reason``; readers complete them with :func:`upgrade_modes`.
"""

import numpy as np
import xarray as xr

from hcdamp.data.datasets import _checks

SCHEMA = "modes"
SCHEMA_VERSION = 1

#: Attrs :func:`make_modes` sets itself.
RESERVED_ATTRS = ("schema", "schema_version", "method")


def make_modes(frequency, damping_ratio, frequency_ci=None, damping_ratio_ci=None, shape=None, dofs=None,
               warning=None, method="unknown", reason=None, source="modes", **settings):
    """Build and validate a modes Dataset (schema in the module docstring).

    Parameters
    ----------
    frequency, damping_ratio : array_like, shape (n_modes,)
        Hz and 1.  A NaN damping ratio needs its `reason`.
    frequency_ci, damping_ratio_ci : array_like, shape (n_modes, 2), optional
        95 % intervals (lo, hi); default NaN (unknown).
    shape : array_like, shape (n_modes, n_dof), complex
        Mode shapes (rows are modes).
    dofs : dict
        ``channel`` (names) and optionally ``x``, ``y`` (m; default NaN), ``direction``
        (default "+Z") per DOF.
    warning : sequence of str, optional
        Per mode, "" when none (default).
    method : str
        Identification method or source format.
    reason : sequence of str, optional
        Per mode, why its damping ratio could not be estimated ("" when it was; then the
        damping ratio and both intervals are NaN).  Default: "" for every mode.
    source : str
        Origin, named in error messages (also stored as attr ``source`` when not the
        default).
    **settings
        Stored as attrs (numbers, strings or lists of them); None values are left out.

    Returns
    -------
    xarray.Dataset
        Checked by :func:`check_modes`.
    """
    frequency = np.atleast_1d(np.asarray(frequency, dtype=float))
    n_modes = frequency.size
    if shape is None or dofs is None:
        _checks.fail(source, "modes need their shapes and DOFs")
    names = [str(c) for c in dofs["channel"]]
    n = len(names)
    nan2 = np.full((n_modes, 2), np.nan)

    def per_mode(values, default):
        return np.asarray([str(v) for v in (values if values is not None else [default] * n_modes)], dtype=object)

    coords = {
        "mode": np.arange(1, n_modes + 1),
        "bound": ["lo", "hi"],
        "channel": ("dof", names),
        "x": ("dof", np.asarray(dofs.get("x", np.full(n, np.nan)), dtype=float), {"units": "m"}),
        "y": ("dof", np.asarray(dofs.get("y", np.full(n, np.nan)), dtype=float), {"units": "m"}),
        "direction": ("dof", [str(d) for d in dofs.get("direction", ["+Z"] * n)]),
    }
    attrs = {"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "method": str(method)}
    if source != "modes":
        attrs["source"] = str(source)
    attrs.update(_checks.extra_attrs({k: v for k, v in settings.items() if v is not None}, RESERVED_ATTRS, source))
    try:
        ds = xr.Dataset(
            {
                "frequency": ("mode", frequency, {"units": "Hz"}),
                "damping_ratio": ("mode", np.atleast_1d(np.asarray(damping_ratio, dtype=float)), {"units": "1"}),
                "frequency_ci": (("mode", "bound"),
                                 np.asarray(nan2 if frequency_ci is None else frequency_ci, dtype=float).reshape(-1, 2),
                                 {"units": "Hz", "level": 0.95}),
                "damping_ratio_ci": (("mode", "bound"),
                                     np.asarray(nan2 if damping_ratio_ci is None else damping_ratio_ci,
                                                dtype=float).reshape(-1, 2),
                                     {"units": "1", "level": 0.95}),
                "warning": ("mode", per_mode(warning, "")),
                "reason": ("mode", per_mode(reason, "")),
                "shape": (("mode", "dof"), np.asarray(shape, dtype=complex).reshape(n_modes, n)),
            },
            coords=coords,
            attrs=attrs,
        )
    except ValueError as exc:
        _checks.fail(source, f"modes do not fit together ({str(exc).splitlines()[0]})")
    check_modes(ds, source)
    return ds


def check_modes(ds, source="modes"):
    """Check that a Dataset follows the modes schema (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
    source : str
        File name or origin, named in the message.

    Returns
    -------
    int
        The schema version (0 for files without ``schema_version``).

    Raises
    ------
    InputError
        One line naming `source` and the first defect: schema name or version, a missing
        or misshapen variable, a non-complex shape, a frequency that is not finite and
        positive, a NaN damping ratio without a reason, duplicate channel names, a missing
        ``method``.
    """
    version = _checks.schema(ds, SCHEMA, SCHEMA_VERSION, source, "a modes dataset")
    for name in ("frequency", "damping_ratio"):
        _checks.variable(ds, name, ("mode",), source, "float")
    for name in ("frequency_ci", "damping_ratio_ci"):
        _checks.variable(ds, name, ("mode", "bound"), source, "float")
    _checks.variable(ds, "warning", ("mode",), source, "str")
    _checks.variable(ds, "reason", ("mode",), source, "str")
    _checks.variable(ds, "shape", ("mode", "dof"), source, "complex")
    _checks.units_attr(ds, "frequency", "Hz", source, required=version >= 1)
    if ds.sizes.get("bound", 2) != 2:
        _checks.fail(source, f"dimension bound must have 2 entries (lo, hi), has {ds.sizes['bound']}")
    _checks.names(ds, "channel", source, dim="dof")
    for name in ("x", "y"):
        if _checks.coord(ds, name, "dof", source, "float", required=version >= 1):
            _checks.units_attr(ds, name, "m", source, required=False)
    _checks.coord(ds, "direction", "dof", source, "str", required=version >= 1)
    _checks.attr_str(ds.attrs, "method", source, required=True, nonempty=True)
    f = ds["frequency"].values
    z = ds["damping_ratio"].values
    reason = ds["reason"].values
    explained = np.array([bool(str(r).strip()) for r in reason], dtype=bool)
    bad = ~(np.isfinite(f) & (f > 0))
    if bad.any():
        k = int(np.argmax(bad))
        _checks.fail(source, f"mode {k + 1} has frequency {float(f[k])!r} Hz; a mode's frequency must be finite and "
                             f"positive (also when its damping ratio failed)")
    silent = ~np.isfinite(z) & ~explained
    if silent.any():
        k = int(np.argmax(silent))
        _checks.fail(source, f"mode {k + 1} has damping ratio {float(z[k])!r} without a reason (variable reason)")
    return version



def upgrade_modes(ds, note="damping ratio not in the file"):
    """Return `ds` with a ``reason`` variable when a file of an older hcdamp has none.

    Readers call it before :func:`check_modes`.  The reason is "" where the damping ratio is
    a number and `note` (plus the mode's warning, which older versions used) where it is
    NaN; nothing else is changed.  `ds` itself is returned when it has ``reason``.
    """
    if ds.attrs.get("schema") != SCHEMA or "reason" in ds or "damping_ratio" not in ds.variables:
        return ds
    z = np.asarray(ds["damping_ratio"].values, dtype=float)
    warning = ds["warning"].values if "warning" in ds.variables else [""] * z.size
    reason = ["" if np.isfinite(v) else f"{note}{f' ({w})' if str(w).strip() else ''}"
              for v, w in zip(z, warning)]
    return ds.assign(reason=("mode", np.asarray(reason, dtype=object)))
