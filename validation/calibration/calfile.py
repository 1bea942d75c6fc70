"""Files of the calibration: measured damping (``--test``) in, CAL.json out and back in.

Measured-damping file (TOML or JSON, by suffix; the layout of ``data/paper/table5_damping.toml``,
docs/formats.md "Measured damping for calibration")::

    modes = ["(1,1)", "(3,1)", "(1,3)", "(3,3)"]   # labels of the scene's excited modes
    scene = "my_rig.toml"                          # optional: scene TOML, relative to this file
    amplitude_g = 0.5                              # optional: base drive, g peak (else the scene's)
    [[row]]                                        # one configuration each
    fill_fraction = 0.5
    exp = [0.0301, 0.0230, 0.0183, 0.0149]         # measured damping ratios (nan: not measured)
    patch_centres_m = [[0.0, 0.0]]                 # optional: patch centres, m (else the scene's)
    [[row]]
    fill_fraction = 0.75
    frf = "fill75.uff"                             # or the measured FRFs (.nc/.h5/.uff/.unv), relative
                                                   # to this file: identified like the model

Rows without ``exp`` or ``frf`` and rows at fill 0 (no particles: no particle parameter acts)
are skipped and listed.  CAL.json is validated on read (:func:`read_calibration`): a bad file
is one :class:`hcdamp.data.errors.InputError` line naming it.
"""

import json
import math
from pathlib import Path

from hcdamp.data.errors import InputError

SCHEMA = "hcdamp-calibration"
SCHEMA_VERSION = 1
#: The default measurements: Table 5's experiment as shipped.
DEFAULT_TEST = "data/paper/table5_damping.toml"


def _default_text():
    from importlib import resources

    return resources.files("hcdamp.data").joinpath("paper", "table5_damping.toml").read_text()


def read_test(path=None):
    """Read measured damping per configuration.

    Parameters
    ----------
    path : str or os.PathLike, optional
        TOML (``.toml``) or JSON (``.json``) file; default Table 5's experiment.

    Returns
    -------
    dict
        ``source``; ``scene`` (path or None: the default scene); ``amplitude_g`` (or None);
        ``modes`` (labels); ``configurations``: list of ``{"fill": float, "patches": list of
        [x, y] or None, "measured": {label: zeta}}`` (a row with ``frf`` has ``"frf": path``
        and ``measured`` None until :func:`hcdamp.validation.calibration.measured.identify_rows`);
        ``skipped``: list of str.
    """
    import tomllib

    if path is None:
        source, text, suffix = DEFAULT_TEST, _default_text(), ".toml"
    else:
        source, suffix = str(path), Path(path).suffix.lower()
        if suffix not in (".toml", ".json"):
            raise InputError(f"{source}: unknown measured-damping format {suffix!r}; expected .toml or .json")
        try:
            text = Path(path).read_text()
        except FileNotFoundError:
            raise InputError(f"{source}: no such file") from None
        except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
            raise InputError(f"{source}: cannot read ({exc.__class__.__name__})") from None
    try:
        d = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{source}: not valid {suffix[1:].upper()}: {exc}") from None
    if not isinstance(d, dict):
        raise InputError(f"{source}: expected a table with 'modes' and 'row'")
    modes, rows = d.get("modes"), d.get("row")
    if not (isinstance(modes, list) and modes and all(isinstance(m, str) for m in modes)):
        raise InputError(f"{source}: 'modes' must be a non-empty list of mode labels")
    if not (isinstance(rows, list) and all(isinstance(r, dict) for r in rows)):
        raise InputError(f"{source}: 'row' must be a list of tables")
    scene = d.get("scene")
    if scene is not None:
        if not isinstance(scene, str):
            raise InputError(f"{source}: 'scene' must be a path")
        scene = str((Path(source).parent / scene)) if path is not None else scene
    amp = d.get("amplitude_g")
    if amp is not None and not (_number(amp) and amp > 0):
        raise InputError(f"{source}: amplitude_g must be a positive number (g)")
    configs, skipped = [], []
    for i, r in enumerate(rows):
        fill = r.get("fill_fraction")
        if not (_number(fill) and 0 <= fill <= 1):
            raise InputError(f"{source}: row {i + 1}: fill_fraction must be a number in [0, 1]")
        patches = r.get("patch_centres_m")
        if patches is not None and not (isinstance(patches, list) and patches and all(
                isinstance(p, list) and len(p) == 2 and all(_number(c) for c in p) for p in patches)):
            raise InputError(f"{source}: row {i + 1}: patch_centres_m must be a list of [x, y] in m")
        if "frf" in r:
            if "exp" in r:
                raise InputError(f"{source}: row {i + 1}: give exp or frf, not both")
            if fill == 0:
                skipped.append("fill 0: no particles, no particle parameter acts")
                continue
            configs.append({"fill": float(fill), "patches": patches, "measured": None,
                            "frf": _frf_path(source, path, r["frf"], i)})
            continue
        if "exp" not in r:
            skipped.append(f"fill {fill:g}: no measured values")
            continue
        exp = r["exp"]
        if not (isinstance(exp, list) and len(exp) == len(modes) and all(_entry(v) for v in exp)):
            raise InputError(f"{source}: row {i + 1}: exp must list {len(modes)} numbers (nan or null: not measured)")
        if any(v is not None and not math.isnan(v) and not (0 < v < 1) for v in exp):
            raise InputError(f"{source}: row {i + 1}: damping ratios must lie in (0, 1)")
        if fill == 0:
            skipped.append("fill 0: no particles, no particle parameter acts")
            continue
        measured = {m: float(v) for m, v in zip(modes, exp) if v is not None and not math.isnan(v)}
        if measured:
            configs.append({"fill": float(fill), "patches": patches, "measured": measured})
    if not configs:
        raise InputError(f"{source}: no measured damping at a fill above 0")
    return {"source": source, "scene": scene, "amplitude_g": amp, "modes": list(modes), "configurations": configs,
            "skipped": skipped}


#: FRF file suffixes a measured-damping row may name (the readers of ``hcdamp modal``).
FRF_SUFFIXES = (".nc", ".nc4", ".h5", ".hdf5", ".uff", ".unv")


def _frf_path(source, path, value, i):
    """The FRF file of row `i`, relative to the test file; it must exist and have an FRF suffix."""
    if not isinstance(value, str) or not value:
        raise InputError(f"{source}: row {i + 1}: frf must be a path")
    f = Path(value) if path is None else Path(source).parent / value
    if f.suffix.lower() not in FRF_SUFFIXES:
        raise InputError(f"{source}: row {i + 1}: {f}: unknown FRF format {f.suffix!r}; expected one of "
                         f"{', '.join(FRF_SUFFIXES)}")
    if not f.is_file():
        raise InputError(f"{source}: row {i + 1}: {f}: no such file")
    return str(f)


def _number(v):
    """A finite int or float (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _entry(v):
    """A measured value: a number, nan or None (the last two: not measured)."""
    return v is None or (isinstance(v, float) and math.isnan(v)) or _number(v)


def write_calibration(cal, path):
    """Write CAL.json atomically (nothing half-written)."""
    from hcdamp.data.atomic import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(cal, indent=1) + "\n")


def _fail(path, why):
    raise InputError(f"{path}: not a valid calibration file: {why}")


def read_calibration(path):
    """Read and validate CAL.json.

    Returns
    -------
    dict
        The calibration (:func:`hcdamp.validation.calibration.run.calibrate`).

    Raises
    ------
    InputError
        One line naming `path` and what is wrong.
    """
    import numpy as np

    from hcdamp.validation.calibration.forward import ESTIMATORS
    from hcdamp.validation.calibration.parameters import PARAMETERS

    try:
        cal = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc.__class__.__name__})") from None
    except json.JSONDecodeError as exc:
        _fail(path, f"not JSON ({exc})")
    if not isinstance(cal, dict) or cal.get("schema") != SCHEMA:
        _fail(path, f"schema is not {SCHEMA!r}")
    if cal.get("schema_version") != SCHEMA_VERSION:
        _fail(path, f"schema_version {cal.get('schema_version')!r} is not {SCHEMA_VERSION}")
    try:
        names = cal["chosen"]["parameters"]
        pred = cal["prediction"]
        rng = cal["calibrated_on"]
        est = cal["forward_model"]["estimator"]
        res = float(cal["forward_model"]["resolution_hz"])
        sigma = np.asarray(pred["sigma"], float)
        pts = pred["points"]
        fills = [float(f) for f in rng["fills"]]
        amps = [float(a) for a in rng["amplitudes_g"]]
        fr = [float(f) for f in rng["frequency_hz"]]
        labels = [str(m) for m in rng["modes"]]
    except (KeyError, TypeError, ValueError) as exc:
        _fail(path, f"missing or malformed entry {exc}")
    if not (isinstance(names, list) and 1 <= len(names) <= 2 and all(n in PARAMETERS for n in names)):
        _fail(path, f"chosen parameters {names!r} are not 1-2 of {', '.join(PARAMETERS)}")
    if est not in ESTIMATORS:
        _fail(path, f"unknown estimator {est!r}")
    if not (res > 0 and fills and amps and len(fr) == 2 and labels):
        _fail(path, "calibrated_on needs fills, amplitudes_g, frequency_hz [lo, hi] and modes")
    if sigma.ndim != 1 or sigma.size == 0 or not np.all(sigma > 0):
        _fail(path, "prediction.sigma must be positive numbers")
    if not (isinstance(pts, list) and pts):
        _fail(path, "prediction.points is empty")
    total = 0.0
    for p in pts:
        try:
            vals, w, sw = p["values"], float(p["weight"]), np.asarray(p["sigma_weights"], float)
        except (KeyError, TypeError, ValueError) as exc:
            _fail(path, f"prediction point malformed ({exc})")
        if set(vals) != set(names) or sw.shape != sigma.shape or not (w > 0) or np.any(sw < 0):
            _fail(path, "a prediction point does not match the chosen parameters or the sigma grid")
        for n, v in vals.items():
            if not (isinstance(v, (int, float)) and PARAMETERS[n].lo * (1 - 1e-9) <= v <= PARAMETERS[n].hi * (1 + 1e-9)):
                _fail(path, f"{n} = {v!r} lies outside its bounds")
        total += w
    if abs(total - 1) > 1e-6:
        _fail(path, f"prediction point weights sum to {total:g}, not 1")
    return cal
