"""Checking helpers shared by the dataset contracts of :mod:`hcdamp.data.datasets`.

Each helper raises :class:`hcdamp.data.errors.InputError` with one line
``"<source>: <cause>"``; none reads a data variable's values (lazily opened files stay
lazy), only attrs and coordinates, unless its name says so.
"""

import numbers

import numpy as np

from hcdamp.data.errors import InputError


def _show(v):
    """A value for a message: strings quoted, numpy scalars as plain numbers."""
    if isinstance(v, np.generic):
        v = v.item()
    return repr(v)


def fail(source, cause):
    """Raise the contract's one-line error ``"<source>: <cause>"``."""
    raise InputError(f"{source}: {cause}")


def schema(ds, name, version, source, kind):
    """Check ``attrs["schema"] == name`` and return the dataset's schema version.

    Parameters
    ----------
    ds : xarray.Dataset
    name : str
        Expected schema name ("recording", "frf", "modes").
    version : int
        Newest version this code reads.
    source : str
        File or origin, for the message.
    kind : str
        What the dataset should be ("a recording", "an FRF dataset"), for the message.

    Returns
    -------
    int
        ``attrs["schema_version"]``, or 0 when the attr is missing (files written before
        the attr existed).

    Raises
    ------
    InputError
        Wrong schema name; a version that is not a non-negative integer or newer than
        `version`.
    """
    if ds.attrs.get("schema") != name:
        fail(source, f"not {kind} (attribute schema = {ds.attrs.get('schema')!r}, expected {name!r})")
    if "schema_version" not in ds.attrs:
        return 0
    v = ds.attrs["schema_version"]
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Integral, np.integer)) or int(v) < 0:
        fail(source, f"attribute schema_version must be a non-negative integer, got {_show(v)}")
    if int(v) > version:
        fail(source, f"{name} schema version {int(v)} is newer than this hcdamp reads ({version}); "
                     f"upgrade hcdamp")
    return int(v)


def variable(ds, name, dims, source, kind="float"):
    """Check that `ds` has the variable `name` over `dims` of a `kind` dtype.

    Parameters
    ----------
    dims : tuple of str, or tuple of tuples
        The dims, or several admissible dims tuples.
    kind : {"float", "complex", "number", "bool", "int", "str"}
        "float": real floating; "complex": complex floating; "number": real or complex
        floating; "int": integer; "bool"; "str": str or object of str (not checked per value).
    """
    options = dims if dims and isinstance(dims[0], tuple) else (dims,)
    text = " or ".join(f"{name}({', '.join(d)})" for d in options)
    if name not in ds.variables:
        fail(source, f"missing variable {text}")
    var = ds.variables[name]
    if tuple(var.dims) not in options:
        fail(source, f"variable {name} has dims ({', '.join(var.dims)}), expected {text}")
    dtype(var.dtype, name, kind, source)


_KINDS = {
    "float": (lambda t: np.issubdtype(t, np.floating), "real floating-point"),
    "complex": (lambda t: np.issubdtype(t, np.complexfloating), "complex"),
    "number": (lambda t: np.issubdtype(t, np.floating) or np.issubdtype(t, np.complexfloating),
               "floating-point"),
    "int": (lambda t: np.issubdtype(t, np.integer), "integer"),
    "bool": (lambda t: np.issubdtype(t, np.bool_), "boolean"),
    "str": (lambda t: t.kind in "USO", "text"),
}


def dtype(t, name, kind, source):
    """Check that dtype `t` of `name` is of `kind` (see :func:`variable`)."""
    test, words = _KINDS[kind]
    if not test(np.dtype(t)):
        fail(source, f"{name} must be {words}, got dtype {np.dtype(t)}")


def coord(ds, name, dim, source, kind, required=True):
    """Check a coordinate over `dim` of `kind` (see :func:`variable`); returns False if absent and optional."""
    if name not in ds.coords:
        if required:
            fail(source, f"missing coordinate {name}({dim})")
        return False
    var = ds.coords[name].variable
    if tuple(var.dims) != (dim,):
        fail(source, f"coordinate {name} has dims ({', '.join(var.dims)}), expected ({dim})")
    dtype(var.dtype, f"coordinate {name}", kind, source)
    return True


def names(ds, name, source, dim=None):
    """Check that coordinate `name` (over `dim`, default itself) holds unique, non-empty names; return them."""
    coord(ds, name, dim or name, source, "str")
    values = [str(v) for v in ds[name].values]
    if any(not v.strip() for v in values):
        fail(source, f"coordinate {name} has an empty name")
    if len(set(values)) != len(values):
        dup = sorted({v for v in values if values.count(v) > 1})
        fail(source, f"duplicate {name} names {', '.join(dup)}")
    return values


def units_attr(ds, name, expected, source, required=True):
    """Check the ``units`` attr of variable/coord `name` equals `expected` (a str or a tuple of them)."""
    allowed = (expected,) if isinstance(expected, str) else tuple(expected)
    if "units" not in ds[name].attrs:
        if required:
            fail(source, f"{name} has no units attribute (expected {allowed[0]!r})")
        return
    got = ds[name].attrs["units"]
    if got not in allowed:
        fail(source, f"{name} has units {got!r}, expected {' or '.join(repr(a) for a in allowed)}")


def increasing(values, name, source, strict=True):
    """Check that a 1-D coordinate is finite and (strictly) increasing."""
    v = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(v)):
        fail(source, f"{name} has NaN or infinite values")
    d = np.diff(v)
    if np.any(d <= 0) if strict else np.any(d < 0):
        i = int(np.argmax(d <= 0 if strict else d < 0))
        fail(source, f"{name} is not {'strictly ' if strict else ''}increasing "
                     f"(value {i + 2} = {v[i + 1]:.6g} after {v[i]:.6g})")


def attr_str(attrs, key, source, required=True, allowed=None, nonempty=False):
    """Check that attr `key` is a str (optionally one of `allowed`, optionally non-empty)."""
    if key not in attrs:
        if required:
            fail(source, f"missing attribute {key}")
        return None
    v = attrs[key]
    if not isinstance(v, str):
        fail(source, f"attribute {key} must be text, got {type(v).__name__} {_show(v)}")
    if nonempty and not v.strip():
        fail(source, f"attribute {key} is empty")
    if allowed is not None and v not in allowed:
        fail(source, f"attribute {key} = {v!r} is not one of {', '.join(allowed)}")
    return v


def attr_number(attrs, key, source, required=True, integer=False, positive=False, minimum=None,
                below=None):
    """Check that attr `key` is a finite real number (optionally an integer, positive, >= minimum, < below)."""
    if key not in attrs:
        if required:
            fail(source, f"missing attribute {key}")
        return None
    v = attrs[key]
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v.item()
    ok_type = (isinstance(v, (numbers.Integral, np.integer)) if integer
               else isinstance(v, (numbers.Real, np.floating, np.integer)))
    if isinstance(v, (bool, np.bool_)) or not ok_type:
        fail(source, f"attribute {key} must be {'an integer' if integer else 'a number'}, got {_show(v)}")
    v = int(v) if integer else float(v)
    if not np.isfinite(v):
        fail(source, f"attribute {key} must be finite, got {v!r}")
    if positive and not v > 0:
        fail(source, f"attribute {key} must be positive, got {v!r}")
    if minimum is not None and v < minimum:
        fail(source, f"attribute {key} must be >= {minimum:g}, got {v!r}")
    if below is not None and not v < below:
        fail(source, f"attribute {key} must be < {below:g}, got {v!r}")
    return v


def per_item(value, n, default, name, dtype=None, source="dataset", items="items"):
    """Broadcast an optional per-item value (scalar, or one per item) to a length-`n` array."""
    if value is None:
        value = [default] * n
    elif np.isscalar(value) or isinstance(value, str):
        value = [value] * n
    arr = np.asarray(list(value), dtype=dtype)
    if arr.shape != (n,):
        fail(source, f"{name} has {arr.size} entries for {n} {items}")
    return arr


def extra_attrs(attrs, reserved, source):
    """The user's extra attrs as a dict, refusing keys the constructor sets itself."""
    attrs = dict(attrs or {})
    clash = sorted(set(attrs) & set(reserved))
    if clash:
        fail(source, f"extra attrs may not set {', '.join(clash)} (arguments of the constructor)")
    return attrs
