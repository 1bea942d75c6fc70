"""Strict JSON for every document hcdamp writes or prints: non-finite numbers become ``null``.

``json.dumps`` writes NaN and infinities as the bare words ``NaN``/``Infinity``, which are
not JSON (RFC 8259) and which strict parsers (JavaScript's ``JSON.parse``, ``jq``, most
languages' standard readers) reject.  hcdamp's rule is that a failed estimate is no number:
in JSON that is ``null``.  :func:`dumps` is the one serialiser of the CLI's documents and
files; it also turns numpy scalars and arrays into plain numbers and lists.
"""

import json
import math

# numpy is not imported here: the CLI's command modules import this one, and ``hcdamp --help``
# must not pay for numpy.  numpy values are recognised by their module and converted by tolist().

__all__ = ["dumps", "finite"]


def finite(obj):
    """`obj` with every non-finite float replaced by None, numpy values as Python values.

    Parameters
    ----------
    obj : dict, list, tuple, numpy array or scalar, or any JSON value
        Dict keys are kept as they are; tuples become lists.

    Returns
    -------
    object
        A structure ``json.dumps(..., allow_nan=False)`` accepts (for JSON-able input).
    """
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    if type(obj).__module__ == "numpy" and hasattr(obj, "tolist"):  # ndarray or numpy scalar
        value = obj.tolist()
        return finite(value) if isinstance(value, list) else _number(value)
    return _number(obj)


def _number(obj):
    """None for a non-finite float, else `obj`."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj, **kwargs):
    """``json.dumps`` of :func:`finite` (`obj`), refusing any NaN left (``allow_nan=False``).

    Parameters
    ----------
    obj : object
        The document.
    **kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ``default``, ...).
    """
    return json.dumps(finite(obj), allow_nan=False, **kwargs)
