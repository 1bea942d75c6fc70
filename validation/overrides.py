"""Command-line overrides of a scene dict (``--fill``, ``--patch``, ``--n-rep``, ``--excitation``,
``--duration``), shared by ``hcdamp simulate`` and the calibration's forward model.

The scene dict has the TOML layout of :mod:`hcdamp.dem.coupling.scene`; every function here is
pure (it returns a new dict) and raises :class:`hcdamp.data.errors.InputError` with one line.
"""

from hcdamp.data.errors import InputError

#: Excitation keys that fix the timing of a sweep or random run: one replaces the others.
_TIMING_KEYS = ("rate_hz_per_s", "rate_oct_per_min", "duration_s")


def _value(text):
    if "/" in text:
        return [_value(t) for t in text.split("/") if t]
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def _parse_excitation(spec):
    out = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--excitation expects KEY=VALUE pairs separated by commas, got {item!r}")
        out[key.strip()] = _value(value.strip())
    return out


def _centre(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--patch expects X,Y in metres (e.g. --patch=0.47,0), got {text!r}") from None
    return [x, y]


def apply_overrides(d, fill=None, patches=None, n_rep=None, excitation=None, duration=None):
    """Apply command-line overrides to a scene dict (TOML layout of :mod:`hcdamp.dem.coupling.scene`)."""
    d = dict(d)
    plist = [dict(p) for p in d.get("patch", [])]
    if patches is not None:
        template = dict(plist[0]) if plist else {}
        plist = [dict(template, centre_m=_centre(c)) for c in patches]
    if fill is not None:
        if not plist:
            plist = [{"centre_m": [0.0, 0.0]}]
        for p in plist:
            p["fill"] = fill
    if n_rep is not None:
        value = n_rep if n_rep == "auto" else _value(n_rep)
        if not (value == "auto" or isinstance(value, int)):
            raise InputError(f"--n-rep must be an integer or 'auto', got {n_rep!r}")
        for p in plist:
            p["n_rep"] = value
    d["patch"] = plist
    exc = dict(d.get("excitation", {}))
    if excitation is not None:
        new = _parse_excitation(excitation)
        if "kind" in new and new["kind"] != exc.get("kind"):
            exc = {k: v for k, v in exc.items() if k in ("amplitude_g",)}
        if any(k in new for k in _TIMING_KEYS):
            exc = {k: v for k, v in exc.items() if k not in _TIMING_KEYS}
        exc.update(new)
    if duration is not None:
        if exc.get("kind") == "stepped-sine":
            n = len(exc.get("frequencies_hz", [])) or 1
            exc["dwell_s"] = duration / n
        else:
            exc = {k: v for k, v in exc.items() if k not in _TIMING_KEYS}
            exc["duration_s"] = duration
    d["excitation"] = exc
    if "modes" in d and excitation is not None:
        d["modes"] = {k: v for k, v in d["modes"].items() if k != "max_frequency_hz"}
    return d
