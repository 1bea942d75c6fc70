"""Universal File Format: dataset 58/58b time histories and FRFs, with 151/164 headers.

Reading
-------
The file is memory-mapped and split into datasets by a scanner that trusts the byte
count of each 58b header (pyuff's ``UFF`` class reads the whole file into memory and
finds block ends by searching for ``    -1`` inside the binary data).  Each block's
header is then parsed by pyuff's own dataset extractors, header only; 58b samples are
read with one ``numpy.frombuffer`` per channel straight from the mapped bytes, and
ASCII 58 data by pyuff.

Conventions of the time-history datasets this module writes and expects:

- function type 1 (time response), abscissa even, in seconds (fs = 1 / increment);
- channel name in ID line 1 (else ``<node><X|Y|Z>`` from the response node and
  direction, e.g. "1Z"), ``is_reference`` marked by ID line 4 = "reference";
- unit in the ordinate units label ("g", "m/s2", "m/s^2"); without a label, SI
  acceleration (ordinate type 12 with a 164 dataset in metres) is read as m/s2.

Writing
-------
:func:`write_recording_uff` writes 58b (float32, little-endian) in one vectorised
``tobytes`` per channel; :func:`write_frf_uff` writes FRFs as 58 (ASCII, complex
double) or 58b with function type 5 (transmissibility) or 4 (FRF).  Both follow the
header layout of pyuff's writer, so pyuff reads them back.
"""

import mmap
import re
from contextlib import contextmanager
from datetime import datetime

import numpy as np
import xarray as xr

# pyuff's per-dataset extractors parse one block's bytes; its UFF class would load the
# whole file first (see the module docstring), so the blocks are located here.
from pyuff.datasets.dataset_58 import _extract58
from pyuff.datasets.dataset_151 import _extract151
from pyuff.datasets.dataset_164 import _extract164

from data.atomic import atomic_path
from data.errors import InputError
from ema import recording as _rec

_DELIM = re.compile(rb"(?m)^ {4}-1[ \t]*\r?$")
_DIRECTIONS = {1: "X", 2: "Y", 3: "Z", 4: "RX", 5: "RY", 6: "RZ"}
_DATA_TYPES = {2: np.dtype("f4"), 4: np.dtype("f8"), 5: np.dtype("c8"), 6: np.dtype("c16")}

#: Function types of dataset 58 this module writes.
FUNC_TIME, FUNC_FRF, FUNC_TRANSMISSIBILITY = 1, 4, 5


@contextmanager
def _mapped(path):
    with open(path, "rb") as fh:
        try:
            mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:  # empty file
            raise InputError(f"{path}: empty file, not a Universal File") from None
        try:
            yield mm
        finally:
            mm.close()


def _next_line(mm, pos):
    """Return (line without EOL, position after it)."""
    end = mm.find(b"\n", pos)
    if end < 0:
        return mm[pos:], len(mm)
    return mm[pos:end].rstrip(b"\r"), end + 1


def scan_blocks(mm, source="UFF"):
    """Locate the datasets of a Universal File.

    Parameters
    ----------
    mm : bytes-like
        The file's content (e.g. an ``mmap``).
    source : str
        Name for messages.

    Returns
    -------
    list of dict
        Per dataset: ``type`` (int), ``binary`` (bool), ``start`` and ``end`` (byte
        offsets of the block without its closing delimiter line) and, for 58b,
        ``data_start`` and ``n_bytes``.

    Raises
    ------
    InputError
        No dataset, a block without its closing ``-1``, or a 58b block whose bytes run
        past the end of the file (a truncated file).
    """
    blocks = []
    pos = 0
    size = len(mm)
    while True:
        m = _DELIM.search(mm, pos)
        if m is None:
            break
        start = m.start()
        id_line, after_id = _next_line(mm, m.end() + 1)
        try:
            kind = int(id_line[:6])
        except ValueError:
            raise InputError(f"{source}: dataset at byte {start} has no valid type line ({id_line[:20]!r})") from None
        binary = id_line[6:7].lower() == b"b"
        block = {"type": kind, "binary": binary, "start": start}
        if binary:
            try:
                n_lines, n_bytes = int(id_line[19:31]), int(id_line[31:43])
            except ValueError:
                raise InputError(f"{source}: dataset {kind}b at byte {start} has a corrupt binary header") from None
            data_start = after_id
            for _ in range(n_lines):
                _, data_start = _next_line(mm, data_start)
            if data_start + n_bytes > size:
                raise InputError(
                    f"{source}: truncated file: dataset {kind}b at byte {start} declares {n_bytes} data bytes "
                    f"but only {max(size - data_start, 0)} remain"
                )
            # the closing -1 follows the data bytes directly (no line break before it)
            tail = data_start + n_bytes
            while mm[tail:tail + 1] in (b"\r", b"\n"):
                tail += 1
            if mm[tail:tail + 6] != b"    -1":
                raise InputError(f"{source}: corrupt file: dataset {kind}b at byte {start} is not closed by -1 "
                                 f"after its {n_bytes} data bytes")
            block.update(data_start=data_start, n_bytes=n_bytes, end=data_start + n_bytes)
            pos = _next_line(mm, tail)[1]
            blocks.append(block)
            continue
        else:
            close = _DELIM.search(mm, after_id)
            if close is None:
                raise InputError(f"{source}: truncated file: dataset {kind} at byte {start} is not closed by -1")
            block["end"] = close.start()
        blocks.append(block)
        pos = close.end()
    if not blocks:
        raise InputError(f"{source}: no Universal File datasets found (no '    -1' delimiter lines)")
    return blocks


def _parse(block, mm, source, header_only=True):
    """Parse one block with pyuff's extractor (58: header only unless asked)."""
    try:
        if block["type"] == 58:
            if header_only or block["binary"]:
                stop = block.get("data_start", block["end"])
                return _extract58(bytes(mm[block["start"]:stop]), header_only=True)
            return _extract58(bytes(mm[block["start"]:block["end"]]), header_only=False)
        text = bytes(mm[block["start"]:block["end"]]).decode("utf-8", errors="replace")
        if block["type"] == 151:
            return _extract151(text)
        if block["type"] == 164:
            return _extract164(text)
    except Exception as exc:  # pyuff raises bare Exception for corrupt records
        raise InputError(f"{source}: corrupt dataset {block['type']} at byte {block['start']} ({exc})") from None
    return {"type": block["type"]}


def _binary_values(block, header, mm, source):
    """Read a 58b block's samples with numpy: returns (abscissa, values)."""
    code = int(header["ord_data_type"])
    if code not in _DATA_TYPES:
        raise InputError(f"{source}: dataset 58b at byte {block['start']} has unknown data type {code}")
    dtype = _DATA_TYPES[code].newbyteorder("<" if int(header.get("byte_ordering", 1)) == 1 else ">")
    per_point = 1 if int(header["abscissa_spacing"]) == 1 else 2
    n_pts = int(header["num_pts"])
    if np.issubdtype(dtype, np.complexfloating) and per_point == 2:
        raise InputError(f"{source}: uneven complex 58b data is not supported")
    count = n_pts * per_point
    if count * dtype.itemsize > block["n_bytes"]:
        raise InputError(
            f"{source}: corrupt dataset 58b at byte {block['start']}: {n_pts} points need "
            f"{count * dtype.itemsize} bytes, the block holds {block['n_bytes']}"
        )
    # one copy out of the mapped file, in native byte order (the map can then be closed)
    values = np.frombuffer(mm, dtype=dtype, count=count, offset=block["data_start"]).astype(dtype.newbyteorder("="))
    if per_point == 1:
        x = header["abscissa_min"] + np.arange(n_pts) * header["abscissa_inc"]
        return x, values
    return values[0::2].astype(float), values[1::2]


def _direction(code):
    code = int(code)
    if abs(code) not in _DIRECTIONS:
        return "" if code == 0 else str(code)
    return ("-" if code < 0 else "+") + _DIRECTIONS[abs(code)]


def _direction_code(direction):
    text = str(direction).strip().upper()
    sign = -1 if text.startswith("-") else 1
    axis = text.lstrip("+-")
    for code, name in _DIRECTIONS.items():
        if axis == name:
            return sign * code
    return 0


def _name(header, node_key, dir_key):
    label = str(header.get("id1", "")).strip()
    if node_key == "rsp_node" and label and label.upper() != "NONE":
        return label
    direction = _direction(header[dir_key]).lstrip("+")
    return f"{int(header[node_key])}{direction}"


def _unit(header, si_length, source, name):
    label = str(header.get("ordinate_axis_units_lab", "")).strip()
    if label and label.upper() != "NONE":
        return _rec.canonical_unit(label, name)
    if int(header.get("ordinate_spec_data_type", 0)) == 12 and si_length is not None and np.isclose(si_length, 1.0):
        return "m/s2"
    raise InputError(f"{source}: channel {name!r} has no ordinate unit label and no SI units dataset 164")


def _fs(increments, source):
    inc = np.asarray(increments, dtype=float)
    if np.any(inc <= 0) or np.ptp(inc) > 1e-6 * inc[0]:
        raise InputError(f"{source}: channels have different or invalid sampling steps ({', '.join(map(str, inc))} s)")
    fs = 1.0 / inc[0]
    # headers print the step with 6 digits: snap to an integer rate when within that precision
    return float(round(fs)) if abs(fs - round(fs)) < 1e-5 * fs else fs


def _timestamp(text):
    text = str(text).strip()
    try:
        datetime.fromisoformat(text)
    except ValueError:
        return ""
    return text


def read_uff_headers(path):
    """Header-only pass: every dataset's parsed header (58 without data).

    Returns
    -------
    list of dict
        pyuff header dictionaries, with the scanner's byte offsets under ``"_block"``.
    """
    source = str(path)
    with _mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        out = []
        for b in blocks:
            header = _parse(b, mm, source)
            header["_block"] = b
            out.append(header)
    return out


def read_recording_uff(path):
    """Read time histories (dataset 58/58b, function type 1) into a recording.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.uff`` / ``.unv`` file.

    Returns
    -------
    xarray.Dataset
        The recording schema (:func:`ema.recording.make_recording`).

    Raises
    ------
    InputError
        Truncated or corrupt file, no time-history dataset, unknown units, channels of
        different lengths or rates, NaN samples.
    """
    source = str(path)
    with _mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        headers = [_parse(b, mm, source) for b in blocks]
        si_length = next((h["length"] for h in headers if h["type"] == 164 and h.get("units_code") == 1), None)
        description = next((h.get("description", "") for h in headers if h["type"] == 151), "")
        sets = [(b, h) for b, h in zip(blocks, headers) if h["type"] == 58 and int(h["func_type"]) == FUNC_TIME]
        if not sets:
            raise InputError(f"{source}: no time-history dataset (58 with function type 1)")
        names, units, nodes, dirs, refs, incs, rows = [], [], [], [], [], [], []
        for b, h in sets:
            name = _name(h, "rsp_node", "rsp_dir")
            names.append(name)
            units.append(_unit(h, si_length, source, name))
            nodes.append(int(h["rsp_node"]))
            dirs.append(_direction(h["rsp_dir"]))
            refs.append(str(h.get("id4", "")).strip().lower() == "reference")
            if b["binary"]:
                x, values = _binary_values(b, h, mm, source)
            else:
                full = _parse(b, mm, source, header_only=False)
                x, values = np.asarray(full["x"], float), np.asarray(full["data"])
            if np.iscomplexobj(values):
                raise InputError(f"{source}: time-history channel {name!r} holds complex data")
            if int(h["abscissa_spacing"]) == 1:
                incs.append(float(h["abscissa_inc"]))
            else:
                dt = np.diff(x)
                if dt.size == 0 or np.ptp(dt) > _rec.TIME_TOLERANCE * np.median(dt):
                    raise InputError(f"{source}: non-uniform time base in channel {name!r}")
                incs.append(float(np.median(dt)))
            rows.append(values.astype(np.float32, copy=False))
        timestamp = _timestamp(sets[0][1].get("id3", ""))
    fs = _fs(incs, source)
    return _rec.make_recording(rows, names, fs, unit=units, node=nodes, direction=dirs, is_reference=refs,
                               excitation=str(description).strip(), start_timestamp=timestamp, source=source)


def read_frf_uff(path):
    """Read FRFs / transmissibilities (dataset 58, function types 4 and 5) into the FRF schema.

    Returns
    -------
    xarray.Dataset
        ``frf(frequency, response, reference)`` with attrs ``units`` and ``function``;
        estimator and averaging attrs are not in dataset 58 and are set to "unknown"/0.

    Raises
    ------
    InputError
        No FRF dataset, or FRFs on different frequency lines.
    """
    source = str(path)
    with _mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        entries = []
        for b in blocks:
            h = _parse(b, mm, source)
            if h["type"] != 58 or int(h["func_type"]) not in (FUNC_FRF, FUNC_TRANSMISSIBILITY):
                continue
            if b["binary"]:
                x, values = _binary_values(b, h, mm, source)
            else:
                full = _parse(b, mm, source, header_only=False)
                x, values = np.asarray(full["x"], float), np.asarray(full["data"])
            entries.append((h, np.asarray(x, float), np.asarray(values, complex)))
    if not entries:
        raise InputError(f"{source}: no FRF dataset (58 with function type 4 or 5)")
    freqs = entries[0][1]
    resp, ref = [], []
    for h, x, _ in entries:
        if x.shape != freqs.shape or not np.allclose(x, freqs, rtol=1e-6, atol=1e-9):
            raise InputError(f"{source}: FRF datasets are on different frequency lines")
        label, _, ref_label = str(h.get("id1", "")).strip().partition("/")
        r = label.strip() if label.strip() and label.strip().upper() != "NONE" else _name(h, "rsp_node", "rsp_dir")
        resp.append(r)
        ref.append(ref_label.strip() or _name(h, "ref_node", "ref_dir"))
    responses, references = list(dict.fromkeys(resp)), list(dict.fromkeys(ref))
    frf = np.full((freqs.size, len(responses), len(references)), np.nan + 0j)
    for (h, _, v), r, q in zip(entries, resp, ref):
        frf[:, responses.index(r), references.index(q)] = v
    first = entries[0][0]
    function = "transmissibility" if int(first["func_type"]) == FUNC_TRANSMISSIBILITY else "frf"
    num = str(first.get("ordinate_axis_units_lab", "")).strip()
    den = str(first.get("orddenom_axis_units_lab", "")).strip()
    units = f"{num}/{den}" if num and den and "NONE" not in (num.upper(), den.upper()) else ""
    ds = xr.Dataset(
        {"frf": (("frequency", "response", "reference"), frf)},
        coords={"frequency": ("frequency", freqs, {"units": "Hz"}),
                "response": ("response", np.asarray(responses, dtype=object)),
                "reference": ("reference", np.asarray(references, dtype=object))},
        attrs={"schema": "frf", "schema_version": 1, "estimator": "unknown", "window": "unknown",
               "nperseg": 0, "overlap": 0.0, "n_averages": 0,
               "fs": 0.0, "units": units, "function": function,
               "resolution": float(np.median(np.diff(freqs))) if freqs.size > 1 else 0.0},
    )
    return ds


# --- writing ----------------------------------------------------------------------------------

def _header58(*, ids, func_type, rsp_node, rsp_dir, ref_node, ref_dir, ord_data_type, num_pts, x_min, dx,
              abscissa, ordinate, denominator, binary_bytes=None):
    """The ASCII header of dataset 58 (13 lines, pyuff's layout), as bytes.

    Axes are ``(spec data type, length exponent, label, unit)`` or
    ``(spec data type, length exponent, force exponent, label, unit)``.
    """
    if binary_bytes is None:
        first = "%6i\n%6i%74s\n" % (-1, 58, " ")
    else:
        first = "%6i\n%6ib%6i%6i%12i%12i%6i%6i%12i%12i\n" % (-1, 58, 1, 2, 11, binary_bytes, 0, 0, 0, 0)
    lines = [first]
    lines += ["%-80.80s\n" % str(t) for t in ids]
    lines.append("%5i%10i%5i%10i %10s%10i%4i %10s%10i%4i\n" % (
        func_type, 0, 0, 0, "NONE", rsp_node, rsp_dir, "NONE", ref_node, ref_dir))
    lines.append("%10i%10i%10i%13.5e%13.5e%13.5e\n" % (ord_data_type, num_pts, 1, x_min, dx, 0.0))
    for axis in (abscissa, ordinate, denominator, (0, 0, "NONE", "NONE")):
        spec, len_exp, force_exp, label, unit = axis if len(axis) == 5 else (axis[0], axis[1], 0) + tuple(axis[2:])
        lines.append("%10i%5i%5i%5i %-20.20s %-20.20s\n" % (spec, len_exp, force_exp, 0, label, unit))
    return "".join(lines).encode("ascii", errors="replace")


def _ascii_values(values):
    """Format real values as dataset 58 double precision ASCII (4E20.11 per line)."""
    values = np.asarray(values, dtype=float)
    n_full = values.size // 4
    text = ("%20.11e%20.11e%20.11e%20.11e\n" * n_full) % tuple(values[:4 * n_full])
    rest = values[4 * n_full:]
    if rest.size:
        text += ("%20.11e" * rest.size + "\n") % tuple(rest)
    return text.encode("ascii")


def write_recording_uff(rec, path):
    """Write a recording as UFF dataset 58b time histories (float32), atomically.

    Parameters
    ----------
    rec : xarray.Dataset
        A recording (may be lazily opened: one channel is read at a time).
    path : str or os.PathLike
        Destination ``.uff`` / ``.unv``.
    """
    _rec.check_recording(rec)
    fs = float(rec.attrs["fs"])
    n = rec.sizes["time"]
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        for i, name in enumerate(rec["channel"].values):
            data = np.ascontiguousarray(rec["accel"].isel(channel=i).values, dtype="<f4")
            node = int(rec["node"].values[i]) if "node" in rec.coords else -1
            ids = (name, rec.attrs.get("excitation", "") or "NONE", rec.attrs.get("start_timestamp", "") or "NONE",
                   "reference" if bool(rec["is_reference"].values[i]) else "NONE", "hcdamp recording")
            fh.write(_header58(
                ids=ids, func_type=FUNC_TIME, rsp_node=node if node >= 0 else i + 1,
                rsp_dir=_direction_code(rec["direction"].values[i]), ref_node=0, ref_dir=0,
                ord_data_type=2, num_pts=n, x_min=0.0, dx=1.0 / fs,
                abscissa=(17, 0, "Time", "s"), ordinate=_channel_axis(rec["unit"].values[i]),
                denominator=(0, 0, "NONE", "NONE"), binary_bytes=data.nbytes))
            fh.write(data.tobytes())
            fh.write(b"    -1\n")


#: Dataset 58 axis (spec data type, length exponent, force exponent, label) of each FRF
#: numerator/denominator quantity (UFF record 9/10 codes: 8 displacement, 11 velocity,
#: 12 acceleration, 13 excitation force).
_AXES58 = {"acceleration": (12, 1, 0, "Acceleration"), "velocity": (11, 1, 0, "Velocity"),
           "displacement": (8, 1, 0, "Displacement"), "force": (13, 0, 1, "Force")}


def _frf_axes(ds):
    """Ordinate and denominator axes of an FRF dataset for its 58 header."""
    from ema import frftype, units

    function = str(ds.attrs.get("function", ""))
    if function in frftype.TYPES:
        _, num, den = frftype.TYPES[function]
        num, den = ds.attrs.get("numerator_units", num), ds.attrs.get("denominator_units", den)
    else:  # an FRF read from elsewhere: its units as written, taken for acceleration/acceleration
        num, _, den = str(ds.attrs.get("units", "")).partition("/")
    axes = []
    for unit in (num, den):
        try:
            q = units.quantity(units.canonical_unit(unit))
        except (InputError, KeyError):
            q = "acceleration"
        axes.append(_AXES58[q] + (unit or "NONE",))
    return axes


def _channel_axis(unit):
    """Dataset 58 ordinate axis of a recording channel (acceleration or force) in `unit`."""
    from ema import units

    return _AXES58[units.quantity(units.canonical_unit(unit))] + (str(unit),)


def write_frf_uff(ds, path, binary=False):
    """Write FRFs as UFF dataset 58, atomically.

    Function type 5 for a transmissibility (acceleration/acceleration), 4 for an
    accelerance, mobility or receptance (ordinate acceleration, velocity or
    displacement over excitation force, in the dataset's ``numerator_units`` /
    ``denominator_units``).

    Parameters
    ----------
    ds : xarray.Dataset
        An FRF dataset (``frf(frequency, response, reference)``).
    path : str or os.PathLike
        Destination.
    binary : bool
        58b (complex double) instead of ASCII 58.

    Raises
    ------
    InputError
        Fewer than two lines, or unevenly spaced lines (a sine-dwell FRF on an uneven
        schedule: write NetCDF instead).
    """
    frf = ds["frf"]
    freqs = ds["frequency"].values
    if freqs.size < 2:
        raise InputError("an FRF needs at least two frequency lines to be written as UFF 58")
    df = float(np.median(np.diff(freqs)))
    if np.max(np.abs(np.diff(freqs) - df)) > 1e-6 * max(df, 1e-12) * max(1.0, freqs[-1] / df):
        raise InputError("the FRF's lines are unevenly spaced (a sine-dwell schedule?); UFF 58 is written for "
                         "even lines only here: write .nc instead")
    function = FUNC_TRANSMISSIBILITY if ds.attrs.get("function") == "transmissibility" else FUNC_FRF
    ordinate, denominator = _frf_axes(ds)
    ref_nodes = ds["reference_node"].values if "reference_node" in ds.coords else [-1] * ds.sizes["reference"]
    ref_dirs = ds["reference_direction"].values if "reference_direction" in ds.coords else ["+Z"] * ds.sizes["reference"]
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        for j, ref in enumerate(ds["reference"].values):
            for i, resp in enumerate(ds["response"].values):
                values = frf.values[:, i, j]
                flat = np.empty(2 * values.size)
                flat[0::2], flat[1::2] = values.real, values.imag
                node = int(ds["node"].values[i]) if "node" in ds.coords else -1
                direction = ds["direction"].values[i] if "direction" in ds.coords else "+Z"
                ids = (f"{resp}/{ref}", f"{ds.attrs.get('estimator', '')} {ds.attrs.get('window', '')} "
                       f"n_avg={ds.attrs.get('n_averages', '')}", "NONE", "NONE", "hcdamp frf")
                payload = flat.astype("<f8").tobytes() if binary else _ascii_values(flat)
                fh.write(_header58(
                    ids=ids, func_type=function, rsp_node=node if node >= 0 else i + 1,
                    rsp_dir=_direction_code(direction), ref_node=int(ref_nodes[j]) if int(ref_nodes[j]) >= 0 else 0,
                    ref_dir=_direction_code(ref_dirs[j]), ord_data_type=6, num_pts=values.size,
                    x_min=float(freqs[0]), dx=df, abscissa=(18, 0, "Frequency", "Hz"),
                    ordinate=ordinate, denominator=denominator,
                    binary_bytes=len(payload) if binary else None))
                fh.write(payload)
                fh.write(b"    -1\n")
