"""The simulation-result contract: one Dataset shape for every fidelity (L0, L1, L2).

Built by :func:`make_simulation` (:func:`hcdamp.dem.coupling.simulate.simulate` is its producer),
checked by :func:`check_simulation`.  Schema ``"simulation"``, version :data:`SCHEMA_VERSION`:

Variables
    ``frf(frequency, response)`` complex128, g/g: transmissibility from the base to each sensor
    (absolute acceleration / base acceleration) over the band.  L0, L1: the model's; L2: estimated
    from the recording when the caller identified it, else NaN (attr ``frf_source`` says which).
    ``mode_frequency(mode)`` Hz and ``mode_damping_ratio(mode)`` (1) of the excited modes, NaN
    where the estimate failed; ``mode_reason(mode)`` str, why (empty where it did not).
    L2 only: ``accel(channel, time)`` float32, g: the virtual recording (channel coords of the
    recording schema; its attrs in ``recording_attrs``, JSON; :func:`recording_of` rebuilds it).
Coordinates
    ``frequency`` (Hz, ascending), ``response`` (sensor names) with ``response_x``, ``response_y``
    (m); ``mode`` (0-based) with ``label`` ("(m,n)" shape labels).
Attributes
    ``schema``, ``schema_version``, ``fidelity`` ("L0" | "L1" | "L2"), ``requested_fidelity``
    ("auto" or a level), ``plan_reason`` (why this fidelity), ``plan`` (JSON of
    :meth:`hcdamp.dem.coupling.plan.Plan.to_dict`), ``harmonics`` (int), ``particle_mass_kg``
    (float, acting on the plate), ``frf_source`` (str).
"""

import json

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError

SCHEMA = "simulation"
SCHEMA_VERSION = 1
FIDELITIES = ("L0", "L1", "L2")
_RECORDING_COORDS = ("x", "y", "direction", "unit", "is_reference", "node", "sensitivity")


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def make_simulation(frequency, frf, response, response_x, response_y, modes, *, fidelity, plan,
                    particle_mass_kg, frf_source, recording=None, attrs=None):
    """Build a simulation result (module docstring) and check it.

    Parameters
    ----------
    frequency : array_like
        ``(F,)`` Hz, ascending.
    frf : array_like
        ``(F, S)`` complex transmissibility, g/g (NaN where not estimated).
    response, response_x, response_y : array_like
        ``(S,)`` sensor names and positions, m.
    modes : sequence of dict
        Excited modes: ``label``, ``frequency_hz``, ``damping_ratio`` (None or NaN: failed) and
        optionally ``reason``.
    fidelity : {"L0", "L1", "L2"}
    plan : dict
        :meth:`hcdamp.dem.coupling.plan.Plan.to_dict` (``requested``, ``reason``, ``harmonics``...).
    particle_mass_kg : float
    frf_source : str
        Where ``frf`` comes from (e.g. "model", "estimated from the recording", or why it is NaN).
    recording : xarray.Dataset, optional
        L2: the virtual recording (recording schema).
    attrs : dict, optional
        Extra attributes (numbers or strings).

    Returns
    -------
    xarray.Dataset
    """
    frequency = np.asarray(frequency, float)
    names = np.asarray([str(r) for r in response], dtype=object)
    nan = float("nan")
    z = [nan if m.get("damping_ratio") is None else float(m["damping_ratio"]) for m in modes]
    ds = xr.Dataset(
        {
            "frf": (("frequency", "response"), np.asarray(frf, np.complex128),
                    {"units": "g/g", "long_name": "transmissibility, base to sensor"}),
            "mode_frequency": ("mode", np.asarray([float(m["frequency_hz"]) if m.get("frequency_hz") is not None
                                                   else nan for m in modes], float), {"units": "Hz"}),
            "mode_damping_ratio": ("mode", np.asarray(z, float), {"units": "1"}),
            "mode_reason": ("mode", np.asarray([str(m.get("reason", "")) for m in modes], dtype=object)),
        },
        coords={
            "frequency": ("frequency", frequency, {"units": "Hz"}),
            "response": ("response", names),
            "response_x": ("response", np.asarray(response_x, float), {"units": "m"}),
            "response_y": ("response", np.asarray(response_y, float), {"units": "m"}),
            "mode": ("mode", np.arange(len(modes))),
            "label": ("mode", np.asarray([str(m.get("label", "")) for m in modes], dtype=object)),
        },
        attrs={
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "fidelity": str(fidelity),
            "requested_fidelity": str(plan.get("requested", fidelity)),
            "plan_reason": str(plan.get("reason", "")),
            "plan": json.dumps(plan),
            "harmonics": int(plan.get("harmonics", 1)),
            "particle_mass_kg": float(particle_mass_kg),
            "frf_source": str(frf_source),
        },
    )
    if recording is not None:
        ds = ds.assign(accel=recording["accel"]).assign_coords(
            {k: recording[k] for k in ("channel", "time") + _RECORDING_COORDS if k in recording.coords})
        ds.attrs["recording_attrs"] = json.dumps({k: _jsonable(v) for k, v in recording.attrs.items()})
    ds.attrs.update(attrs or {})
    return check_simulation(ds, "simulation")


def check_simulation(ds, source="simulation"):
    """Check a simulation result completely; return it.

    Raises
    ------
    InputError
        One line naming `source` and the first problem.
    """
    def fail(cause):
        raise InputError(f"{source}: {cause}")

    if ds.attrs.get("schema") != SCHEMA:
        fail(f"not a simulation result (schema {ds.attrs.get('schema')!r})")
    if int(ds.attrs.get("schema_version", -1)) != SCHEMA_VERSION:
        fail(f"simulation schema version {ds.attrs.get('schema_version')!r} is not {SCHEMA_VERSION}")
    for name, dims in (("frf", ("frequency", "response")), ("mode_frequency", ("mode",)),
                       ("mode_damping_ratio", ("mode",)), ("mode_reason", ("mode",))):
        if name not in ds:
            fail(f"lacks the variable {name}")
        if ds[name].dims != dims:
            fail(f"{name} has dims {ds[name].dims}, expected {dims}")
    if not np.iscomplexobj(ds["frf"].values):
        fail("frf must be complex")
    for name in ("response_x", "response_y", "label"):
        if name not in ds.coords:
            fail(f"lacks the coordinate {name}")
    f = ds["frequency"].values
    if f.size and (not np.all(np.isfinite(f)) or np.any(np.diff(f) <= 0)):
        fail("frequency must be finite and strictly increasing")
    fid = ds.attrs.get("fidelity")
    if fid not in FIDELITIES:
        fail(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fid!r}")
    for key in ("requested_fidelity", "plan_reason", "plan", "frf_source"):
        if not isinstance(ds.attrs.get(key), str):
            fail(f"attr {key} must be a string")
    try:
        json.loads(ds.attrs["plan"])
    except ValueError:
        fail("attr plan is not JSON")
    if not isinstance(ds.attrs.get("harmonics"), (int, np.integer)) or ds.attrs["harmonics"] not in (1, 2):
        fail(f"attr harmonics must be 1 or 2, got {ds.attrs.get('harmonics')!r}")
    m = ds.attrs.get("particle_mass_kg")
    if not isinstance(m, (float, int, np.floating)) or not m >= 0:
        fail(f"attr particle_mass_kg must be a non-negative number, got {m!r}")
    bad = np.isnan(ds["mode_damping_ratio"].values) & (ds["mode_reason"].values == "")
    if bad.any():
        fail(f"mode(s) {list(ds['label'].values[bad])} have no damping ratio and no reason")
    if fid == "L2":
        if "accel" not in ds or ds["accel"].dims != ("channel", "time"):
            fail("an L2 result carries its recording accel(channel, time)")
        if "recording_attrs" not in ds.attrs:
            fail("an L2 result carries its recording's attrs (recording_attrs)")
    return ds


def recording_of(ds):
    """The virtual recording (recording schema) an L2 result carries.

    Raises
    ------
    InputError
        If `ds` holds no recording.
    """
    if "accel" not in ds:
        raise InputError(f"this {ds.attrs.get('fidelity')} simulation result holds no recording (L2 only)")
    rec = ds[["accel"]]
    rec = rec.drop_vars([c for c in rec.coords if c not in ("channel", "time") + _RECORDING_COORDS])
    attrs = json.loads(ds.attrs["recording_attrs"])
    rec.attrs = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in attrs.items()}
    return rec


__all__ = ["SCHEMA", "SCHEMA_VERSION", "make_simulation", "check_simulation", "recording_of"]
