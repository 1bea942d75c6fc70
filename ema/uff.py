"""Universal File Format: dataset 58/58b time histories and FRFs, with 151/164 headers.

FRFs of any writer are read by :func:`read_frf_uff` (function types 4/5, coherence 6,
references grouped by node and direction, units from the 58 labels or the 164 unit
system); node geometry is in :mod:`hcdamp.ema.uff_geometry`, mode shapes (55) in
:mod:`hcdamp.ema.modes`.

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

from datetime import datetime

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.errors import InputError
from hcdamp.ema import recording as _rec
from hcdamp.data import units as _units
from hcdamp.ema.uff_blocks import (  # noqa: F401  (scan_blocks, read_uff_headers: public here too)
    binary_values, direction_code, direction_name, mapped, parse_block, pyuff_half_count_warning,
    read_uff_headers, scan_blocks, unit_system,
)
from hcdamp.ema.uff_geometry import read_nodes_uff

#: Function types of dataset 58 this module writes.
FUNC_TIME, FUNC_FRF, FUNC_TRANSMISSIBILITY = 1, 4, 5


def _name(header, node_key, dir_key):
    label = str(header.get("id1", "")).strip()
    if node_key == "rsp_node" and label and label.upper() != "NONE":
        return label
    direction = direction_name(header[dir_key]).lstrip("+")
    return f"{int(header[node_key])}{direction}"


def _unit(header, system, source, name):
    """Canonical unit of a time-history channel: its label, else its data type in the 164 system."""
    label = _label(header, "ordinate_axis_units_lab")
    if label:
        return _rec.canonical_unit(label, name)
    spec = _spec_unit(header.get("ordinate_spec_data_type", 0), system)
    if spec is not None:
        si, factor = spec
        q = _units.quantity(si)
        for unit, (quantity, size) in _units.UNITS.items():
            if quantity == q and np.isclose(size, factor, rtol=1e-9):
                return _rec.canonical_unit(unit, name)
        raise InputError(f"{source}: channel {name!r} is in the 164 unit system {system[2]!r} "
                         f"({1 / factor:g} units per {si}), which has no unit of the table of hcdamp.data.units")
    raise InputError(f"{source}: channel {name!r} has no ordinate unit label and no units dataset 164")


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




def read_recording_uff(path):
    """Read time histories (dataset 58/58b, function type 1) into a recording.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.uff`` / ``.unv`` file.

    Returns
    -------
    xarray.Dataset
        The recording schema (:func:`hcdamp.ema.recording.make_recording`).

    Raises
    ------
    InputError
        Truncated or corrupt file, no time-history dataset, unknown units, channels of
        different lengths or rates, NaN samples.
    """
    source = str(path)
    with mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        headers = [parse_block(b, mm, source) for b in blocks]
        system = unit_system(headers)
        description = next((h.get("description", "") for h in headers if h["type"] == 151), "")
        sets = [(b, h) for b, h in zip(blocks, headers) if h["type"] == 58 and int(h["func_type"]) == FUNC_TIME]
        extra = _read_schedule(blocks, headers, mm, source)
        if not sets:
            raise InputError(f"{source}: no time-history dataset (58 with function type 1)")
        names, units, nodes, dirs, refs, forces, incs, rows = [], [], [], [], [], [], [], []
        for b, h in sets:
            name = _name(h, "rsp_node", "rsp_dir")
            names.append(name)
            units.append(_unit(h, system, source, name))
            nodes.append(int(h["rsp_node"]))
            dirs.append(direction_name(h["rsp_dir"]))
            refs.append(str(h.get("id4", "")).strip().lower() == "reference")
            forces.append(int(h.get("ordinate_spec_data_type", 0)) == 13 or _units.quantity(units[-1]) == "force")
            if b["binary"]:
                x, values = binary_values(b, h, mm, source)
            else:
                full = parse_block(b, mm, source, header_only=False)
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
        first = sets[0][1]
        if not str(description).strip() and str(first.get("id5", "")).strip() == "hcdamp recording":
            # write_recording_uff keeps the excitation in ID line 2 ("NONE" when there is none)
            text = str(first.get("id2", "")).strip()
            description = "" if text == "NONE" else text
        blocks_seen = blocks
    pyuff_half_count_warning(blocks_seen, source)
    if not any(refs):  # no channel marked by hcdamp's convention: the force gauges are the references
        refs = forces
    fs = _fs(incs, source)
    return _rec.make_recording(rows, names, fs, unit=units, node=nodes, direction=dirs, is_reference=refs,
                               excitation=str(description).strip(), start_timestamp=timestamp, source=source,
                               attrs=extra)


#: ID line 1 of the dataset 58 (function type 0, "general") in which hcdamp keeps a recording's
#: sine-dwell schedule: the dwell frequencies (Hz), then the starts (s), then the durations (s).
SCHEDULE_ID = "hcdamp dwell schedule"


def _read_schedule(blocks, headers, mm, source):
    """The recording attrs of hcdamp's dwell-schedule dataset (:data:`SCHEDULE_ID`), or {}."""
    found = [(b, h) for b, h in zip(blocks, headers) if h["type"] == 58 and int(h["func_type"]) == 0
             and str(h.get("id1", "")).strip() == SCHEDULE_ID]
    if not found:
        return {}
    b, h = found[0]
    if b["binary"]:
        _, values = binary_values(b, h, mm, source)
    else:
        values = np.asarray(parse_block(b, mm, source, header_only=False)["data"])
    values = np.asarray(values, dtype=float)
    if values.size == 0 or values.size % 3:
        raise InputError(f"{source}: dwell schedule dataset at byte {b['start']} holds {values.size} values, "
                         f"not three per dwell")
    return dict(zip(_rec.DWELL_ATTRS, np.split(values, 3)))


#: Function types of dataset 58 (record 6 field 1), for messages.
FUNCTION_NAMES = {0: "general", 1: "time response", 2: "auto spectrum", 3: "cross spectrum", 4: "FRF",
                  5: "transmissibility", 6: "coherence", 7: "auto correlation", 8: "cross correlation",
                  9: "power spectral density", 10: "energy spectral density", 11: "probability density",
                  12: "spectrum", 18: "mode indicator function", 26: "multiple coherence"}
FUNC_COHERENCE = 6

#: Specific data types of records 8-10 (abscissa, ordinate, denominator) -> quantity of hcdamp.data.units.
SPEC_QUANTITY = {8: "displacement", 9: "force", 11: "velocity", 12: "acceleration", 13: "force"}




def _label(header, key):
    text = str(header.get(key, "")).strip()
    return "" if text.upper() in ("", "NONE") else text


def _spec_unit(code, system):
    """(canonical unit in SI, factor file -> SI) of a spec data type under a 164 system, else None."""
    q = SPEC_QUANTITY.get(int(code))
    if q is None or system is None:
        return None
    length, force, _ = system
    return _units.SI[q], 1.0 / (force if q == "force" else length)


def _frf_units(h, system, where):
    """Units of one FRF dataset: (canonical SI ratio, factor to SI, note), or ("", 1, note) if unknown.

    The labels of records 9/10 come first ("g", "N", or a ratio such as "(1/N)*(m/s²)" in
    record 9 alone); a missing label is filled from the record's specific data type and
    the 164 unit system.
    """
    num_lab, den_lab = _label(h, "ordinate_axis_units_lab"), _label(h, "orddenom_axis_units_lab")
    num = den = None
    if num_lab and not den_lab and "/" in num_lab:
        try:
            num, den = _units.ratio_units(num_lab, where)
        except InputError:
            num = None
        if num is not None:
            note = f"58 header label {num_lab!r}"
            num, den = (num, _units.UNITS[num][1]), (den, _units.UNITS[den][1])
    if num is None:
        parts, notes = [], []
        for lab, key in ((num_lab, "ordinate_spec_data_type"), (den_lab, "orddenom_spec_data_type")):
            if lab:
                unit = _units.canonical_unit(lab, where)
                parts.append((unit, _units.UNITS[unit][1]))
                notes.append(repr(lab))
                continue
            spec = _spec_unit(h.get(key, 0), system)
            if spec is None:
                return "", 1.0, (f"unknown: the 58 header gives no unit label (records 9/10: {num_lab or 'NONE'!r} "
                                 f"/ {den_lab or 'NONE'!r}) and no 164 unit system for its data types")
            parts.append(spec)
            notes.append(f"data type {int(h.get(key, 0))} in 164 system {system[2]!r}")
        num, den = parts
        note = "58 header " + " / ".join(notes)
    qn, qd = _units.quantity(num[0]), _units.quantity(den[0])
    factor = num[1] / den[1]
    canonical = "g/g" if qn == qd == "acceleration" else f"{_units.SI[qn]}/{_units.SI[qd]}"
    return canonical, factor, note


def _hcdamp_settings(h):
    """Estimator settings hcdamp's FRF writer keeps in ID line 2 (empty dict for other writers)."""
    if str(h.get("id5", "")).strip() != "hcdamp frf":
        return {}
    words = str(h.get("id2", "")).split()
    out = {}
    if len(words) >= 2:
        out["estimator"], out["window"] = words[0], words[1]
    for w in words[2:]:
        key, _, value = w.partition("=")
        try:
            if key in ("n_avg", "nperseg"):
                out["n_averages" if key == "n_avg" else key] = int(value)
            elif key in ("fs", "overlap"):
                out[key] = float(value)
                if key == "fs" and not (np.isfinite(out[key]) and out[key] > 0):
                    del out[key]  # older writers printed fs=nan for FRFs of no sampled signal
        except ValueError:
            pass
    return out


def _pair_names(h, hcdamp):
    """(response, reference) names of a 58 dataset: hcdamp's "resp/ref" in ID line 1, else node+direction."""
    if hcdamp:
        label, _, ref_label = str(h.get("id1", "")).strip().partition("/")
        return (label.strip() or _name(h, "rsp_node", "rsp_dir"),
                ref_label.strip() or _name(h, "ref_node", "ref_dir"))
    rk, qk = _dof_key(h, "rsp_node", "rsp_dir"), _dof_key(h, "ref_node", "ref_dir")
    return f"{rk[0]}{rk[1].lstrip('+')}", f"{qk[0]}{qk[1].lstrip('+')}"


def _exact_lines(freqs, settings):
    """The frequency lines k fs/nperseg of an hcdamp file (its header keeps 6 digits), else `freqs`."""
    fs, nperseg = settings.get("fs"), settings.get("nperseg")
    if not fs or not nperseg or freqs.size < 2:
        return freqs
    df = fs / nperseg
    k0 = np.round(freqs[0] / df)
    exact = (k0 + np.arange(freqs.size)) * df
    return exact if np.allclose(exact, freqs, rtol=1e-5, atol=1e-5 * df) else freqs


def _dof_key(h, node_key, dir_key):
    return int(h[node_key]), direction_name(h[dir_key])


def _frf_entries(blocks, headers, mm, source):
    """(header, x, values) of the FRF/transmissibility and coherence datasets; refuse other types."""
    frfs, cohs, other = [], [], {}
    for b, h in zip(blocks, headers):
        if h["type"] != 58:
            continue
        ft = int(h["func_type"])
        if ft not in (FUNC_FRF, FUNC_TRANSMISSIBILITY, FUNC_COHERENCE):
            other[ft] = other.get(ft, 0) + 1
            continue
        if b["binary"]:
            x, values = binary_values(b, h, mm, source)
        else:
            full = parse_block(b, mm, source, header_only=False)
            x, values = np.asarray(full["x"], float), np.asarray(full["data"])
        if ft != FUNC_COHERENCE and not np.iscomplexobj(values):
            raise InputError(f"{source}: FRF dataset 58 at byte {b['start']} holds real values (ordinate data type "
                             f"{int(h['ord_data_type'])}: a magnitude or one part only); modal analysis needs "
                             f"complex FRFs")
        (cohs if ft == FUNC_COHERENCE else frfs).append((h, np.asarray(x, float), np.asarray(values)))
    if not frfs:
        found = ", ".join(f"{n} x type {t} ({FUNCTION_NAMES.get(t, 'other')})" for t, n in sorted(other.items()))
        raise InputError(f"{source}: no FRF dataset (58 with function type 4 FRF or 5 transmissibility); "
                         f"found {found or 'no dataset 58'}")
    return frfs, cohs


def read_frf_uff(path, reciprocity=True):
    """Read FRFs / transmissibilities (dataset 58/58b, function types 4 and 5) into the FRF schema.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.uff`` / ``.unv`` file (ASCII 58 or binary 58b, any writer).
    reciprocity : bool
        A roving-hammer file (one response, several references) is turned into one
        reference and several responses by Maxwell reciprocity (H_ij = H_ji), so the
        mode shapes are over the hammer points; only for FRFs (function type 4), not
        for transmissibilities.

    Returns
    -------
    xarray.Dataset
        ``frf(frequency, response, reference)`` complex in SI-consistent units (attrs
        ``units`` "m/s2/N", "m/s/N", "m/N" or "g/g" for acceleration transmissibility;
        ``unit_factor`` the factor applied; ``units_source`` where the units came from,
        or ``units`` "" when the file does not say), ``coherence(frequency, response,
        reference)`` when the file holds a matching coherence (type 6) for every FRF,
        coords ``node``/``direction`` per response and ``reference_node``/
        ``reference_direction`` per reference.  Estimator attrs: files written by
        hcdamp keep theirs (``window``, ``nperseg``, ``fs``: the resolution correction
        of :mod:`hcdamp.ema.resolution` applies); for other writers ``estimator`` is
        "unknown", ``window`` "unknown", ``nperseg`` 0 and ``fs`` absent (the window is
        not in dataset 58, so no resolution correction is made).

    Raises
    ------
    InputError
        No FRF dataset (naming the function types found), FRFs and transmissibilities
        mixed, FRFs on different frequency lines or of different units, an incomplete
        response x reference matrix, a unit label that is not a known unit.
    """
    source = str(path)
    with mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        headers = [parse_block(b, mm, source) for b in blocks]
        system = unit_system(headers)
        frfs, cohs = _frf_entries(blocks, headers, mm, source)
    pyuff_half_count_warning(blocks, source)
    kinds = {int(h["func_type"]) for h, _, _ in frfs}
    if len(kinds) > 1:
        raise InputError(f"{source}: the file mixes FRFs (type 4) and transmissibilities (type 5); split it")
    freqs = frfs[0][1]
    hcdamp = _hcdamp_settings(frfs[0][0])
    exact = _exact_lines(freqs, hcdamp)
    resp, ref, resp_dof, ref_dof, units = [], [], {}, {}, set()
    for h, x, _ in frfs:
        if x.shape != freqs.shape or not np.allclose(x, freqs, rtol=1e-6, atol=1e-9):
            raise InputError(f"{source}: FRF datasets are on different frequency lines")
        rk, qk = _dof_key(h, "rsp_node", "rsp_dir"), _dof_key(h, "ref_node", "ref_dir")
        r, q = _pair_names(h, bool(hcdamp))
        resp.append(r)
        ref.append(q)
        resp_dof.setdefault(r, rk)
        ref_dof.setdefault(q, qk)
        units.add(_frf_units(h, system, f"{source}: FRF {r}/{q}"))
    if len(units) > 1:
        raise InputError(f"{source}: FRFs of different units ({', '.join(sorted(u[0] or 'unknown' for u in units))})")
    unit, factor, note = units.pop()
    responses, references = list(dict.fromkeys(resp)), list(dict.fromkeys(ref))
    frf = np.full((freqs.size, len(responses), len(references)), np.nan + 0j)
    filled = np.zeros(frf.shape[1:], dtype=bool)
    for (_, _, v), r, q in zip(frfs, resp, ref):
        i, j = responses.index(r), references.index(q)
        if filled[i, j]:
            raise InputError(f"{source}: two FRF datasets for response {r} and reference {q}")
        frf[:, i, j] = np.asarray(v, complex) * factor
        filled[i, j] = True
    if not filled.all():
        i, j = np.argwhere(~filled)[0]
        raise InputError(f"{source}: incomplete FRF matrix: {int((~filled).sum())} of {filled.size} response x "
                         f"reference pairs missing (first: {responses[i]}/{references[j]}); give one file per "
                         f"reference set")
    coherence = _match_coherence(cohs, freqs, bool(hcdamp), responses, references)
    function = "transmissibility" if kinds == {FUNC_TRANSMISSIBILITY} or unit == "g/g" else "frf"
    swapped = reciprocity and function == "frf" and len(responses) == 1 and len(references) > 1
    if swapped:  # roving hammer
        frf = frf.transpose(0, 2, 1)
        coherence = None if coherence is None else coherence.transpose(0, 2, 1)
        responses, references, resp_dof, ref_dof = references, responses, ref_dof, resp_dof
    freqs = exact
    settings = dict(hcdamp)
    attrs = {"unit_factor": factor, "units_source": note, "source": source,
             "source_format": "UFF 58b" if any(b["binary"] for b in blocks) else "UFF 58"}
    if swapped:
        attrs["reciprocity"] = ("roving hammer: the file's references are the responses here and its one "
                                "response the reference (Maxwell reciprocity H_ij = H_ji)")
    xy = _response_xy(path, [resp_dof[r][0] for r in responses], attrs)
    return make_frf(
        frf, freqs, responses, references, function=function, units=unit,
        estimator=settings.get("estimator", "unknown"), coherence=coherence, fs=settings.get("fs"),
        window=settings.get("window"), nperseg=settings.get("nperseg"),
        overlap=settings.get("overlap", 0.0), n_averages=settings.get("n_averages", 0),
        resolution=float(np.median(np.diff(freqs))) if freqs.size > 1 else 0.0,
        response_coords={**{k: (v[1], v[2]) for k, v in xy.items()},
                         "node": np.array([resp_dof[r][0] for r in responses]),
                         "direction": np.array([resp_dof[r][1] for r in responses], dtype=object)},
        reference_coords={"reference_node": np.array([ref_dof[q][0] for q in references]),
                          "reference_direction": np.array([ref_dof[q][1] for q in references], dtype=object)},
        attrs=attrs, source=source)


def _response_xy(path, nodes, attrs):
    """Coords x, y (m) of the response nodes from the file's 15/2411 geometry, if it has one.

    Geometry that cannot be used (a node missing, an unsupported coordinate system) leaves
    the coords out and says why in ``attrs["geometry"]``.
    """

    try:
        geo = read_nodes_uff(path)
    except InputError as exc:
        if "no node coordinates" not in str(exc):
            attrs["geometry"] = f"not used: {exc}"
        return {}
    index = {int(n): i for i, n in enumerate(geo["node"])}
    missing = [n for n in nodes if n not in index]
    if missing:
        attrs["geometry"] = f"not used: response node(s) {', '.join(map(str, missing[:5]))} have no coordinates"
        return {}
    rows = [index[n] for n in nodes]
    attrs["geometry"] = f"x, y of the response nodes from dataset 15/2411, {geo['length_units']}"
    return {"x": ("response", geo["xyz"][rows, 0], {"units": "m"}), "y": ("response", geo["xyz"][rows, 1], {"units": "m"})}


def _match_coherence(cohs, freqs, hcdamp, responses, references):
    """Coherence (F, O, I) from type-6 datasets matched to the FRFs by their names, else None."""
    if not cohs:
        return None
    out = np.full((freqs.size, len(responses), len(references)), np.nan)
    for h, x, v in cohs:
        r, q = _pair_names(h, hcdamp)
        if r in responses and q in references and x.shape == freqs.shape and np.allclose(x, freqs, rtol=1e-6,
                                                                                          atol=1e-9):
            out[:, responses.index(r), references.index(q)] = np.abs(np.asarray(v))
    return out if np.all(np.isfinite(out)) else None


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

    A sine-dwell schedule (recording attrs ``dwell_frequencies_hz``, ``dwell_starts_s``,
    ``dwell_durations_s``) follows as one dataset 58b of function type 0 ("general", float64)
    whose ID line 1 is :data:`SCHEDULE_ID`; :func:`read_recording_uff` reads it back.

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
                rsp_dir=direction_code(rec["direction"].values[i]), ref_node=0, ref_dir=0,
                ord_data_type=2, num_pts=n, x_min=0.0, dx=1.0 / fs,
                abscissa=(17, 0, "Time", "s"), ordinate=_channel_axis(rec["unit"].values[i]),
                denominator=(0, 0, "NONE", "NONE"), binary_bytes=data.nbytes))
            fh.write(data.tobytes())
            fh.write(b"    -1\n")
        if all(k in rec.attrs for k in _rec.DWELL_ATTRS):  # the schedule the sine-dwell estimator needs
            values = np.concatenate([np.atleast_1d(np.asarray(rec.attrs[k], dtype="<f8"))
                                     for k in _rec.DWELL_ATTRS])
            fh.write(_header58(
                ids=(SCHEDULE_ID, "frequency_hz, start_s, duration_s of each dwell, in turn", "NONE", "NONE",
                     "hcdamp recording"), func_type=0, rsp_node=0, rsp_dir=0, ref_node=0, ref_dir=0,
                ord_data_type=4, num_pts=values.size, x_min=0.0, dx=1.0, abscissa=(0, 0, "NONE", "NONE"),
                ordinate=(0, 0, "NONE", "NONE"), denominator=(0, 0, "NONE", "NONE"),
                binary_bytes=values.nbytes))
            fh.write(values.tobytes())
            fh.write(b"    -1\n")


#: Dataset 58 axis (spec data type, length exponent, force exponent, label) of each FRF
#: numerator/denominator quantity (UFF record 9/10 codes: 8 displacement, 11 velocity,
#: 12 acceleration, 13 excitation force; 9 reaction force as a numerator).
_AXES58 = {"acceleration": (12, 1, 0, "Acceleration"), "velocity": (11, 1, 0, "Velocity"),
           "displacement": (8, 1, 0, "Displacement"), "force": (13, 0, 1, "Excitation Force")}


def _record(unit, numerator):
    """Record 9/10 fields (spec data type, length and force exponents, label, unit) of one FRF unit."""
    try:
        q = _units.quantity(_units.canonical_unit(unit))
    except (InputError, KeyError):
        return 0, 0, 0, "NONE", unit or "NONE"
    code, len_exp, force_exp, label = _AXES58[q]
    if q == "force" and numerator:
        code, label = 9, "Reaction Force"
    return code, len_exp, force_exp, label, unit


def _channel_axis(unit):
    """Dataset 58 ordinate axis of a recording channel (acceleration or force) in `unit`."""
    return _record(str(unit), numerator=False)


def _numerator_denominator(ds):
    """Numerator and denominator units of an FRF dataset ("m/s2", "N"), as recorded or split from ``units``."""
    if "numerator_units" in ds.attrs and "denominator_units" in ds.attrs:
        return str(ds.attrs["numerator_units"]), str(ds.attrs["denominator_units"])
    units = str(ds.attrs.get("units", ""))
    try:  # "m/s2/N": split where both sides are units (not at the first "/")
        return _units.ratio_units(units, "FRF") if units else ("", "")
    except InputError:
        return units, ""


def _settings_line(attrs):
    """ID line 2 of hcdamp's FRF datasets: the estimator settings :func:`_hcdamp_settings` reads back."""
    words = [str(attrs.get("estimator", "unknown")) or "unknown", str(attrs.get("window", "unknown")) or "unknown"]
    if "n_averages" in attrs:
        words.append(f"n_avg={int(attrs['n_averages'])}")
    if "nperseg" in attrs:
        words.append(f"nperseg={int(attrs['nperseg'])}")
    if "fs" in attrs:
        words.append(f"fs={float(attrs['fs'])!r}")
    if "overlap" in attrs:
        words.append(f"overlap={float(attrs['overlap'])!r}")
    return " ".join(w.replace(" ", "_") for w in words)


def write_frf_uff(ds, path, binary=False, coherence=False):
    """Write FRFs as UFF dataset 58, atomically.

    Function type 5 for a transmissibility (acceleration/acceleration), 4 for an
    accelerance, mobility or receptance (ordinate acceleration, velocity or
    displacement over excitation force, in the dataset's ``numerator_units`` /
    ``denominator_units``).

    With ``coherence``, the dataset's coherence follows as function type 6 (real), one
    dataset per response and reference; ID line 1 names the pair ``"resp/ref"``, ID line 2
    holds the estimator settings, ID line 5 is ``"hcdamp frf"`` (what
    :func:`read_frf_uff` reads back).

    Parameters
    ----------
    ds : xarray.Dataset
        An FRF dataset (``frf(frequency, response, reference)``).
    path : str or os.PathLike
        Destination.
    binary : bool
        58b (complex double) instead of ASCII 58.
    coherence : bool
        Also write the coherence (``hcdamp frf -o X.uff`` does).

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
    num, den = _numerator_denominator(ds)
    ref_nodes = ds["reference_node"].values if "reference_node" in ds.coords else [-1] * ds.sizes["reference"]
    ref_dirs = ds["reference_direction"].values if "reference_direction" in ds.coords else ["+Z"] * ds.sizes["reference"]
    settings = _settings_line(ds.attrs)
    ordinate, denominator = _record(num, numerator=True), _record(den, numerator=False)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        for j, ref in enumerate(ds["reference"].values):
            for i, resp in enumerate(ds["response"].values):
                values = frf.values[:, i, j]
                flat = np.empty(2 * values.size)
                flat[0::2], flat[1::2] = values.real, values.imag
                node = int(ds["node"].values[i]) if "node" in ds.coords else -1
                direction = ds["direction"].values[i] if "direction" in ds.coords else "+Z"
                ids = (f"{resp}/{ref}", settings, "NONE", "NONE", "hcdamp frf")
                payload = flat.astype("<f8").tobytes() if binary else _ascii_values(flat)
                fh.write(_header58(
                    ids=ids, func_type=function, rsp_node=node if node >= 0 else i + 1,
                    rsp_dir=direction_code(direction), ref_node=int(ref_nodes[j]) if int(ref_nodes[j]) >= 0 else 0,
                    ref_dir=direction_code(ref_dirs[j]), ord_data_type=6, num_pts=values.size,
                    x_min=float(freqs[0]), dx=df, abscissa=(18, 0, "Frequency", "Hz"),
                    ordinate=ordinate, denominator=denominator,
                    binary_bytes=len(payload) if binary else None))
                fh.write(payload)
                fh.write(b"    -1\n")
        if not coherence or "coherence" not in ds:
            return
        coh = ds["coherence"]
        coh = coh if "reference" in coh.dims else coh.expand_dims(reference=ds["reference"].values)
        coh = coh.transpose("frequency", "response", "reference").values
        for j, ref in enumerate(ds["reference"].values):
            for i, resp in enumerate(ds["response"].values):
                values = np.asarray(coh[:, i, j], dtype=float)
                node = int(ds["node"].values[i]) if "node" in ds.coords else -1
                direction = ds["direction"].values[i] if "direction" in ds.coords else "+Z"
                payload = values.astype("<f8").tobytes() if binary else _ascii_values(values)
                fh.write(_header58(
                    ids=(f"{resp}/{ref}", "multiple coherence", "NONE", "NONE", "hcdamp frf"),
                    func_type=FUNC_COHERENCE, rsp_node=node if node >= 0 else i + 1,
                    rsp_dir=direction_code(direction), ref_node=int(ref_nodes[j]) if int(ref_nodes[j]) >= 0 else 0,
                    ref_dir=direction_code(ref_dirs[j]), ord_data_type=4, num_pts=values.size,
                    x_min=float(freqs[0]), dx=df, abscissa=(18, 0, "Frequency", "Hz"),
                    ordinate=(0, 0, "Coherence", "NONE"), denominator=(0, 0, "NONE", "NONE"),
                    binary_bytes=len(payload) if binary else None))
                fh.write(payload)
                fh.write(b"    -1\n")
