"""Which FRF a recording gives: transmissibility, accelerance, mobility or receptance.

The reference channel's quantity decides what can be estimated:

- an acceleration reference (the shaker table, base excitation) gives the
  **transmissibility** of each accelerometer, in g/g (every channel converted to g,
  as hcdamp always did);
- a force reference (impact hammer, shaker force gauge or impedance head) gives the
  **accelerance** a/F in (m/s²)/N (default), the **mobility** v/F = accelerance/(iω)
  in (m/s)/N or the **receptance** x/F = −accelerance/ω² in m/N; every channel is
  converted to SI (m/s², N) before the spectra are formed.

Response channels are accelerometers.  :func:`plan` checks the combination before
anything is computed and returns the per-channel unit factors and the dataset
attributes that record them; :func:`type_factor` converts an accelerance to the other
force-referenced types line by line.
"""

import numpy as np

from hcdamp.data import units as _units
from hcdamp.data.datasets.frf import SCHEMA, SCHEMA_VERSION  # noqa: F401  (the FRF contract's)
from hcdamp.data.errors import InputError

#: FRF type -> (reference quantity, numerator unit, denominator unit).
TYPES = {
    "transmissibility": ("acceleration", "g", "g"),
    "accelerance": ("force", "m/s2", "N"),
    "mobility": ("force", "m/s", "N"),
    "receptance": ("force", "m", "N"),
}

#: Default FRF type by reference quantity.
DEFAULT = {"acceleration": "transmissibility", "force": "accelerance"}

#: Unit each channel is converted to before the spectra, by FRF type.
SPECTRA_UNITS = {"transmissibility": {"acceleration": "g"},
                 "accelerance": {"acceleration": "m/s2", "force": "N"}}


def check_type(frf_type):
    """Canonical FRF type name, or InputError listing the known ones."""
    key = str(frf_type).strip().lower()
    if key not in TYPES:
        raise InputError(f"unknown FRF type {frf_type!r}; expected one of {', '.join(TYPES)}")
    return key


def frf_units(frf_type):
    """Units string of an FRF type: "g/g", "(m/s2)/N", "(m/s)/N", "m/N"."""
    _, num, den = TYPES[check_type(frf_type)]
    return f"{num}/{den}" if "/" not in num else f"({num})/{den}"


def plan(rec, refs, responses, frf_type=None):
    """Check a reference/response/FRF-type combination and plan the unit conversions.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording (coords ``channel`` and ``unit``).
    refs, responses : sequence of str
        Reference and response channel names.
    frf_type : str, optional
        One of :data:`TYPES`; default by the references' quantity (:data:`DEFAULT`).

    Returns
    -------
    dict
        ``frf_type``; ``scale`` (ndarray over every channel of `rec`: factor from the
        channel's unit to the spectra unit); ``spectra_unit`` (list over channels);
        ``attrs`` for the FRF dataset: ``function``, ``units``, ``numerator_units``,
        ``denominator_units``, ``response_units_original``,
        ``reference_units_original`` (comma-separated, in response/reference order)
        and ``unit_conversion`` (one readable line).

    Raises
    ------
    InputError
        References of mixed quantities, a response that is not an accelerometer, or
        an FRF type the reference cannot give (transmissibility with a force
        reference, mobility with an acceleration reference, ...).
    """
    names = [str(c) for c in rec["channel"].values]
    unit_of = {c: _units.canonical_unit(u, f"channel {c!r}") for c, u in zip(names, rec["unit"].values)}
    ref_q = {_units.quantity(unit_of[r]) for r in refs}
    if len(ref_q) != 1:
        detail = ", ".join(f"{r} [{unit_of[r]}]" for r in refs)
        raise InputError(f"reference channels measure different quantities ({detail}); use one kind")
    ref_q = ref_q.pop()
    if ref_q not in DEFAULT:
        raise InputError(f"reference {refs[0]!r} measures {ref_q} [{unit_of[refs[0]]}]; "
                         f"an FRF reference must be an acceleration or a force")
    frf_type = DEFAULT[ref_q] if frf_type is None else check_type(frf_type)
    wanted = TYPES[frf_type][0]
    if wanted != ref_q:
        options = ", ".join(t for t, (q, _, _) in TYPES.items() if q == ref_q)
        raise InputError(
            f"a {frf_type} needs a{'n' if wanted[0] in 'aeiou' else ''} {wanted} reference but "
            f"{', '.join(refs)} measure{'s' if len(refs) == 1 else ''} {ref_q} [{unit_of[refs[0]]}]; "
            f"with this reference use --frf-type {options}"
        )
    bad = [c for c in responses if _units.quantity(unit_of[c]) != "acceleration"]
    if bad:
        detail = ", ".join(f"{c} [{unit_of[c]}]" for c in bad)
        raise InputError(f"response channel(s) {detail} are not accelerometers; make them references "
                         f"(--reference) or drop them")
    targets = SPECTRA_UNITS["transmissibility" if frf_type == "transmissibility" else "accelerance"]
    spectra_unit = [targets[_units.quantity(unit_of[c])] if c in refs or c in responses else unit_of[c]
                    for c in names]
    scale = np.array([_units.unit_factor(unit_of[c], u) for c, u in zip(names, spectra_unit)])
    conversions = [f"{c}: {unit_of[c]} -> {u} x {f:.10g}" for c, u, f in zip(names, spectra_unit, scale)
                   if c in refs or c in responses]
    _, num, den = TYPES[frf_type]
    attrs = {
        "function": frf_type,
        "units": frf_units(frf_type),
        "numerator_units": num,
        "denominator_units": den,
        "response_units_original": ",".join(unit_of[c] for c in responses),
        "reference_units_original": ",".join(unit_of[r] for r in refs),
        "unit_conversion": "; ".join(conversions),
    }
    return {"frf_type": frf_type, "scale": scale, "spectra_unit": spectra_unit, "attrs": attrs,
            "original_unit": [unit_of[c] for c in names]}


def unit_coords(units):
    """Per-channel coords ``unit`` (of the spectra), ``unit_original`` and ``unit_factor`` of a :func:`plan`."""
    return {"unit": ("channel", np.asarray(units["spectra_unit"], dtype=object)),
            "unit_original": ("channel", np.asarray(units["original_unit"], dtype=object)),
            "unit_factor": ("channel", np.asarray(units["scale"], dtype=float))}


def type_factor(frequency, frf_type):
    """Factor from an accelerance (or a transmissibility) to `frf_type`, per line.

    Parameters
    ----------
    frequency : array_like
        Lines (Hz).
    frf_type : str

    Returns
    -------
    ndarray, complex
        1 for transmissibility and accelerance; 1/(iω) for mobility; −1/ω² for
        receptance, NaN at 0 Hz (a static displacement is not in an acceleration).
    """
    frf_type = check_type(frf_type)
    f = np.asarray(frequency, dtype=float)
    omega = 2 * np.pi * f
    if frf_type in ("transmissibility", "accelerance"):
        return np.ones(f.shape, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1.0 / (1j * omega) if frf_type == "mobility" else -1.0 / omega**2 + 0j
    return np.where(omega > 0, out, np.nan + 0j)
