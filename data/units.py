"""Units of measured channels: canonical spellings, physical quantities, SI factors.

One table for every reader and writer (CSV headers, UFF 58 headers and UFF 164 unit
systems, NetCDF attributes) and for the FRF estimator, which records the conversions
it applied.

Why a table and not pint: data-acquisition headers spell units in field-specific ways
that a general units library reads differently — ``"g"`` is the standard acceleration of
gravity here and a gram in pint, ``"G"`` and ``"g0"`` are common DAQ spellings of the
same, ``"lbf"`` and ``"in/s2"`` come from US-customary unit systems — and the set of
quantities a shaker test records is small (acceleration, velocity, displacement,
force).  A hand-kept table is smaller than the adapter a general library would need.
"""

import re

from hcdamp.data.constants import G, INCH, LBF  # noqa: F401  (defined once there; re-exported)
from hcdamp.data.errors import InputError

#: Canonical unit -> (quantity, size in the quantity's SI unit).
UNITS = {
    "g": ("acceleration", G),
    "m/s2": ("acceleration", 1.0),
    "mm/s2": ("acceleration", 1e-3),
    "in/s2": ("acceleration", INCH),
    "ft/s2": ("acceleration", 12 * INCH),
    "m/s": ("velocity", 1.0),
    "mm/s": ("velocity", 1e-3),
    "in/s": ("velocity", INCH),
    "m": ("displacement", 1.0),
    "mm": ("displacement", 1e-3),
    "um": ("displacement", 1e-6),
    "in": ("displacement", INCH),
    "N": ("force", 1.0),
    "kN": ("force", 1e3),
    "lbf": ("force", LBF),
}

#: Quantity -> its SI unit (canonical spelling).
SI = {"acceleration": "m/s2", "velocity": "m/s", "displacement": "m", "force": "N"}


def _spellings(canonical):
    """The accepted spellings of one canonical unit (lower case, no spaces)."""
    base = canonical.lower()
    out = {base}
    if base.endswith("/s2"):
        stem = base[:-3]
        out |= {f"{stem}/s^2", f"{stem}/s**2", f"{stem}/s²", f"{stem}s-2", f"{stem}/(s^2)",
                f"{stem}/sec2", f"{stem}/sec^2", f"{stem}/sec²", f"{stem}/s/s"}
    elif base.endswith("/s"):
        stem = base[:-2]
        out |= {f"{stem}/sec", f"{stem}s-1"}
    return out


_ALIASES = {s: c for c in UNITS for s in _spellings(c)}
_ALIASES.update({
    "gn": "g", "g0": "g", "gs": "g", "g's": "g",
    "µm": "um", "μm": "um", "micron": "um",
    "inch": "in", "ips": "in/s",
    "n": "N", "newton": "N", "kn": "kN",
    "lb": "lbf", "lbs": "lbf", "lbf.": "lbf", "pound": "lbf", "pound-force": "lbf",
})


def canonical_unit(unit, where="?", quantities=None):
    """Return the canonical spelling of a unit as a data-acquisition system writes it.

    Parameters
    ----------
    unit : str
        The unit as written ("G", "m/s^2", "mm/s²", "lbf", "N", ...).
    where : str
        What carries the unit (a channel, a file), for the error message.
    quantities : iterable of str, optional
        Accept only units of these quantities (e.g. ``{"acceleration"}``); default any.

    Returns
    -------
    str
        A key of :data:`UNITS`.

    Raises
    ------
    InputError
        If the unit is unknown or of a quantity not accepted.
    """
    key = _clean_label(unit).lower()
    canonical = _ALIASES.get(key)
    allowed = None if quantities is None else set(quantities)
    if canonical is None or (allowed is not None and UNITS[canonical][0] not in allowed):
        kinds = sorted(allowed) if allowed is not None else sorted(SI)
        known = ", ".join(repr(u) for u, (q, _) in UNITS.items() if q in kinds)
        raise InputError(f"{where} has unknown unit {unit!r}; expected one of {known}")
    return canonical


def _clean_label(label):
    """A unit label without spaces, with a mis-decoded superscript two restored.

    Writers on Windows store "m/s²" in Latin-1 (byte 0xB2); decoded as UTF-8 that byte
    becomes U+FFFD.  After "s" (seconds) the only unit exponent a vibration channel
    carries is two, so "s\ufffd" is read as "s²".
    """
    return str(label).strip().replace(" ", "").replace("s\ufffd", "s²").replace("s\xb2", "s²")


def ratio_units(label, where="?"):
    """Split a ratio unit as writers spell it into (numerator, denominator) canonical units.

    Accepted forms: ``"m/s2/N"``, ``"(m/s^2)/N"``, ``"(m/s²)/(N)"``, ``"(1/N)*(m/s²)"``,
    ``"(m/s2)*(1/N)"``, ``"g/g"``; spellings of each part as in :func:`canonical_unit`.

    Parameters
    ----------
    label : str
        The ratio unit as written.
    where : str
        What carries the unit, for the error message.

    Returns
    -------
    (str, str)
        Canonical numerator and denominator (keys of :data:`UNITS`).

    Raises
    ------
    InputError
        If the label is not a ratio of two known units.
    """
    text = _clean_label(label)
    forms = [re.fullmatch(r"\(1/(.+)\)\*\((.+)\)", text), re.fullmatch(r"\((.+)\)\*\(1/(.+)\)", text)]
    candidates = []
    if forms[0]:
        candidates.append((forms[0].group(2), forms[0].group(1)))
    if forms[1]:
        candidates.append((forms[1].group(1), forms[1].group(2)))
    for i, ch in enumerate(text):
        if ch == "/":
            candidates.append((text[:i], text[i + 1:]))
    found = set()
    for num, den in candidates:
        num, den = (_strip_parens(num), _strip_parens(den))
        n, d = _ALIASES.get(num.lower()), _ALIASES.get(den.lower())
        if n is not None and d is not None:
            found.add((n, d))
    if len(found) != 1:
        raise InputError(f"{where} has unit {label!r}, not a ratio of two known units "
                         f"(e.g. 'm/s2/N', '(m/s^2)/N', 'g/g')")
    return found.pop()


def _strip_parens(text):
    while text.startswith("(") and text.endswith(")"):
        text = text[1:-1]
    return text


def quantity(unit):
    """Return the physical quantity ("acceleration", "force", ...) of a canonical unit."""
    return UNITS[unit][0]


def unit_factor(from_unit, to_unit):
    """Return the factor that converts values in `from_unit` to `to_unit` (both canonical).

    Raises
    ------
    InputError
        If the two units measure different quantities.
    """
    (q_from, s_from), (q_to, s_to) = UNITS[from_unit], UNITS[to_unit]
    if q_from != q_to:
        raise InputError(f"cannot convert {from_unit!r} ({q_from}) to {to_unit!r} ({q_to})")
    return s_from / s_to
