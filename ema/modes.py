"""Modes to and from NetCDF, UFF 55 and CSV, and the CLI's JSON of modes.

The modes schema (``frequency``, ``damping_ratio``, their 95 % intervals, ``warning``,
``reason`` and ``shape(mode, dof)``), its constructor :func:`make_modes` and its validator
:func:`check_modes` live in the data contract :mod:`hcdamp.data.datasets.modes`
(re-exported here).  Every reader here ends in :func:`make_modes`.
"""

import csv
import io

import numpy as np
import xarray as xr

from hcdamp.data.atomic import atomic_path, write_netcdf
from hcdamp.data.datasets.modes import SCHEMA, SCHEMA_VERSION, check_modes, make_modes, upgrade_modes  # noqa: F401
from hcdamp.data.errors import InputError

#: ``reason`` of a mode read from a file that does not hold its damping ratio.
NO_DAMPING = "damping ratio not in the file"

#: Prefix of the UFF 55 ID line (record 3) that carries the reason of a failed damping ratio.
DAMPING_UNKNOWN = "damping unknown: "


def _number(value):
    """A float, or None for NaN (JSON has no NaN)."""
    value = float(value)
    return value if np.isfinite(value) else None


def _interval(values):
    """[lo, hi], or None when either bound is unknown."""
    lo, hi = (_number(v) for v in values)
    return None if lo is None or hi is None else [lo, hi]


def to_json(modes):
    """The CLI's JSON document of a modes Dataset (keys of the CLI contract, docs/cli.md).

    A mode whose damping ratio could not be estimated has ``damping_ratio``,
    ``damping_ratio_ci`` and ``frequency_ci`` null and says why in ``reason`` (null otherwise).
    The document carries the band used (``band_hz``) and what was left out of it (``band_note``).
    """
    out = []
    reason = modes["reason"].values if "reason" in modes else [""] * modes.sizes["mode"]
    for i in range(modes.sizes["mode"]):
        w = str(modes["warning"].values[i])
        out.append({
            "frequency_hz": float(modes["frequency"].values[i]),
            "damping_ratio": _number(modes["damping_ratio"].values[i]),
            "damping_ratio_ci": _interval(modes["damping_ratio_ci"].values[i]),
            "frequency_ci": _interval(modes["frequency_ci"].values[i]),
            "warning": w or None,
            "reason": str(reason[i]) or None,
        })
    doc = {"method": modes.attrs["method"], "modes": out}
    if "band" in modes.attrs:
        doc["band_hz"] = [float(v) for v in np.atleast_1d(modes.attrs["band"])]
        doc["band_note"] = str(modes.attrs.get("band_note", "")) or None
    return doc


def read(path):
    """Read modes from ``.nc``/``.h5`` (NetCDF), ``.uff``/``.unv`` (dataset 55) or ``.csv``, validated.

    Raises
    ------
    FileNotFoundError
        Missing file.
    InputError
        Unknown extension, unreadable file, or not the modes schema
        (:func:`hcdamp.data.datasets.modes.check_modes`; one line naming the file).
    """
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    suffix = path.suffix.lower()
    if suffix in (".nc", ".h5"):
        try:
            with xr.open_dataset(path, engine="h5netcdf") as ds:
                ds = ds.load()
        except (OSError, ValueError) as exc:
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise InputError(f"{path}: not a readable NetCDF/HDF5 file ({text})") from None
        ds = upgrade_modes(ds)
        check_modes(ds, str(path))
        return ds
    if suffix in (".uff", ".unv"):
        return read_uff55(path)
    if suffix == ".csv":
        return read_csv(path.read_text(), source=str(path))
    raise InputError(f"unknown modes file type {path.name!r}; use .nc, .h5, .uff, .unv or .csv")


def write(modes, path):
    """Write modes to ``.nc``/``.h5`` (NetCDF), ``.uff``/``.unv`` (dataset 55) or ``.csv``, atomically."""
    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix in ("nc", "h5"):
        ds = modes.copy()
        ds["warning"] = ds["warning"].astype(str)
        if "reason" in ds:
            ds["reason"] = ds["reason"].astype(str)
        write_netcdf(ds, path)
    elif suffix in ("uff", "unv"):
        write_uff55(modes, path)
    elif suffix == "csv":
        with atomic_path(path) as tmp:
            tmp.write_text(to_csv(modes))
    else:
        raise InputError(f"unknown modes file type {path!r}; use .nc, .h5, .uff, .unv or .csv")


#: UFF 55 components r1..r6 and the direction names of their DOFs.
COMPONENTS = ("X", "Y", "Z", "RX", "RY", "RZ")


def _node_components(modes):
    """UFF (node, component index) per DOF from channel names ("12Z" -> (12, 2), "3RX" -> (3, 3)).

    Channels that do not read as node digits + component (or repeat one) fall back to
    nodes 1..n, component Z.
    """
    out = []
    for name in modes["channel"].values:
        text = str(name)
        digits = len(text) - len(text.lstrip("0123456789"))
        comp = text[digits:].lstrip("+").upper()
        if digits == 0 or comp not in COMPONENTS:
            out = None
            break
        out.append((int(text[:digits]), COMPONENTS.index(comp)))
    if out is None or len(set(out)) != len(out):
        out = [(k + 1, 2) for k in range(modes.sizes["dof"])]
    return out


def write_uff55(modes, path):
    """Write modes as UFF dataset 55 (complex eigenvalue, first order), all components.

    Each mode stores its pole λ = −ζΩ + iΩ√(1−ζ²) (rad/s) and its complex shape; a mode whose
    damping ratio failed (NaN) stores λ = NaN + iΩ (its frequency kept, its damping not
    invented) and its reason in ID line 3 (``"damping unknown: <reason>"``).  A DOF
    named ``<node><X|Y|Z|RX|RY|RZ>`` goes to that node and component (3 translations, or
    6 values per node when any rotation is present), other names to nodes 1..n, Z.  When
    every DOF has a position (coords ``x``, ``y``), a dataset 2411 with the nodes comes
    first, so the file is its own sensor geometry for ``hcdamp expand``.
    """
    dofs = _node_components(modes)
    nodes = np.array(sorted({n for n, _ in dofs}))
    per_node = 6 if any(c >= 3 for _, c in dofs) else 3
    row = {n: i for i, n in enumerate(nodes)}
    xy = _node_positions(modes, dofs, nodes)
    with atomic_path(path, suffix=".uff") as tmp, open(tmp, "w", encoding="ascii") as fh:
        if xy is not None:  # the DOFs' positions as nodes (2411, metres), so the file also serves as geometry
            fh.write(_block2411(nodes, xy))
        reasons = modes["reason"].values if "reason" in modes else [""] * modes.sizes["mode"]
        for i in range(modes.sizes["mode"]):
            om = 2 * np.pi * float(modes["frequency"].values[i])
            z = float(modes["damping_ratio"].values[i])
            comps = np.zeros((nodes.size, per_node), dtype=complex)
            for (n, c), v in zip(dofs, modes["shape"].values[i]):
                comps[row[n], c] = v
            if np.isfinite(z):
                pole, note = complex(-z * om, om * np.sqrt(1 - z * z)), "NONE"
            else:  # a failed damping ratio: the pole's real part is unknown (NaN), its frequency is not
                pole, note = complex(np.nan, om), DAMPING_UNKNOWN + (str(reasons[i]).strip() or "not estimated")
            fh.write(_block55(comps, nodes, i + 1, pole, f"method {modes.attrs['method']}", note))


def _node_positions(modes, dofs, nodes):
    """(n_nodes, 2) x, y in m per UFF node from the DOFs' coords, or None if any is unknown or differs."""
    if "x" not in modes.coords or "y" not in modes.coords:
        return None
    x, y = modes["x"].values.astype(float), modes["y"].values.astype(float)
    out = {}
    for (n, _), px, py in zip(dofs, x, y):
        if not (np.isfinite(px) and np.isfinite(py)) or out.setdefault(n, (px, py)) != (px, py):
            return None
    return np.array([out[n] for n in nodes])


def _block2411(nodes, xy):
    """Dataset 2411 text: nodes in the global system, double precision, z = 0."""
    lines = ["    -1", "  2411"]
    for n, (px, py) in zip(nodes, xy):
        lines.append("%10i%10i%10i%10i" % (n, 0, 0, 11))
        lines.append("%25.16E%25.16E%25.16E" % (px, py, 0.0))
    return "\n".join(lines + ["    -1"]) + "\n"


def _block55(values, nodes, mode_n, eig, id2, id3="NONE"):
    """Dataset 55 text, complex eigenvalue (analysis type 3), complex data, 3 or 6 values per node.

    Written here because pyuff's writer keeps only the first three complex values per
    node (the rotations are lost).
    """
    per_node = values.shape[1]
    lines = ["    -1", "    55", "%-80s" % "hcdamp modes", "%-80s" % id2, "%-.80s" % id3, "NONE", "NONE",
             "%10i%10i%10i%10i%10i%10i" % (1, 3, 3 if per_node == 6 else 2, 12, 5, per_node),
             "%10i%10i%10i%10i" % (2, 6, 1, mode_n),
             "%13.5E%13.5E%13.5E%13.5E%13.5E%13.5E" % (eig.real, eig.imag, 0.0, 0.0, 0.0, 0.0)]
    for n, row in zip(nodes, values):
        flat = np.empty(2 * per_node)
        flat[0::2], flat[1::2] = row.real, row.imag
        lines.append("%10i" % n)
        for j in range(0, flat.size, 6):
            lines.append("".join("%13.5E" % v for v in flat[j:j + 6]))
    return "\n".join(lines + ["    -1"]) + "\n"


def read_uff55(path):
    """Read UFF dataset 55 modes (complex eigenvalue or normal mode) into a modes Dataset.

    Every component the datasets hold (``n_data_per_node`` 3: x, y, z translations; 6:
    and rotations) becomes a DOF ``<node><X|Y|Z|RX|RY|RZ>`` with direction ``+X`` ...
    ``+RZ`` (in each node's displacement coordinate system, as written); components
    that are zero at every node in every mode (unmeasured) are left out and named in
    attrs ``components``.  Node coordinates from a dataset 15/2411 in the same file
    give the DOFs' ``x``, ``y`` (m).
    """
    sets = _read_55_sets(path)
    if not sets:
        raise InputError(f"{path}: no dataset 55 (modes) in the file")
    freq, zeta, reason, shapes, nodes = [], [], [], [], None
    for d in sets:
        if d["eig"] is not None and not np.isfinite(d["eig"].real) and np.isfinite(d["eig"].imag):
            freq.append(abs(d["eig"].imag) / (2 * np.pi))  # damping unknown: Ω from the imaginary part
            zeta.append(np.nan)
        elif d["eig"] is not None:
            lam = d["eig"]
            freq.append(abs(lam) / (2 * np.pi))
            zeta.append(-lam.real / abs(lam))
        else:
            freq.append(d["freq"])
            zeta.append(d["damping"])
        note = d["id3"].strip()
        reason.append("" if np.isfinite(zeta[-1]) else
                      note[len(DAMPING_UNKNOWN):].strip() if note.startswith(DAMPING_UNKNOWN) else NO_DAMPING)
        if nodes is not None and not np.array_equal(d["nodes"], nodes):
            raise InputError(f"{path}: the datasets 55 are on different node sets")
        nodes = d["nodes"]
        shapes.append(d["values"].T)  # (component, node)
    if len({s.shape for s in shapes}) > 1:
        raise InputError(f"{path}: the datasets 55 have different numbers of components per node")
    stack = np.array(shapes)  # (mode, component, node)
    kept = [k for k in range(stack.shape[1]) if np.any(stack[:, k] != 0)] or [2]
    channel, direction, node_of = [], [], []
    for k in kept:
        for n in nodes:
            channel.append(f"{n}{COMPONENTS[k]}")
            direction.append(f"+{COMPONENTS[k]}")
            node_of.append(int(n))
    shape = stack[:, kept, :].reshape(len(freq), -1)
    dofs = {"channel": channel, "direction": direction}
    xy = _node_xy(path, node_of)
    if xy is not None:
        dofs["x"], dofs["y"] = xy
    n = len(freq)
    nan2 = np.full((n, 2), np.nan)
    return make_modes(freq, zeta, nan2, nan2, shape, dofs, [""] * n, "uff55", reason=reason, source=str(path),
                      components=[COMPONENTS[k] for k in kept])


def _read_55_sets(path):
    """Parse every dataset 55 of a file: pole or frequency, nodes and (node, component) values.

    Written here and not left to pyuff, whose reader refuses complex data with six values
    per node (translations and rotations), which hcdamp writes.  Fixed-width fields
    (records 6-7: I10, record 8 and the values: E13.5) as in the dataset's description.
    """
    from hcdamp.ema.uff_blocks import mapped, scan_blocks  # the file scanner of the UFF readers

    out = []
    source = str(path)
    with mapped(path) as mm:
        blocks = [b for b in scan_blocks(mm, source) if b["type"] == 55]
        texts = [bytes(mm[b["start"]:b["end"]]).decode("latin-1") for b in blocks]
    for b, text in zip(blocks, texts):
        where = f"{source}: dataset 55 at byte {b['start']}"
        lines = text.splitlines()
        try:
            rec6 = [int(lines[7][i:i + 10]) for i in range(0, 60, 10)]
            analysis, data_type, per_node = rec6[1], rec6[4], rec6[5]
            reals = [float(lines[9][i:i + 13].replace("D", "E")) for i in range(0, len(lines[9].rstrip()), 13)]
        except (IndexError, ValueError):
            raise InputError(f"{where}: corrupt header (records 6-8)") from None
        if analysis not in (2, 3, 7):
            raise InputError(f"{where}: analysis type {analysis} is not a mode (2 normal mode, 3/7 complex "
                             f"eigenvalue)")
        if data_type not in (2, 5) or per_node not in (3, 6):
            raise InputError(f"{where}: data type {data_type} with {per_node} values per node is not supported")
        n_values = per_node * (2 if data_type == 5 else 1)
        nodes, values, k = [], [], 10
        try:
            while k < len(lines):
                if not lines[k].strip():
                    k += 1
                    continue
                nodes.append(int(lines[k].split()[0]))  # some writers overflow the I10 field
                k += 1
                row = []
                while len(row) < n_values:
                    line = lines[k].rstrip()
                    row += [float(line[i:i + 13].replace("D", "E")) for i in range(0, len(line), 13)]
                    k += 1
                values.append(row[:n_values])
        except (IndexError, ValueError):
            raise InputError(f"{where}: corrupt node data near line {k + 1}") from None
        v = np.asarray(values, dtype=float).reshape(len(nodes), n_values)
        if data_type == 5:
            v = v[:, 0::2] + 1j * v[:, 1::2]
        if analysis == 2:  # normal mode: frequency, modal mass, viscous damping ratio, hysteretic damping
            eig, f, damping = None, reals[0], reals[2] if len(reals) > 2 else np.nan
        else:
            eig, f, damping = complex(reals[0], reals[1]), None, None
        out.append({"eig": eig, "freq": f, "damping": damping, "nodes": np.asarray(nodes, dtype=int),
                    "values": v.astype(complex), "id3": lines[4] if len(lines) > 4 else ""})
    return out


def _node_xy(path, node_of):
    """(x, y) in m of the given nodes from a dataset 15/2411 of the same file, else None."""
    from hcdamp.ema.uff_geometry import read_nodes_uff  # geometry is optional in a modes file

    try:
        geo = read_nodes_uff(path)
    except InputError:
        return None
    index = {int(k): i for i, k in enumerate(geo["node"])}
    if not all(k in index for k in node_of):
        return None
    rows = [index[k] for k in node_of]
    return geo["xyz"][rows, 0], geo["xyz"][rows, 1]


def select_directions(modes, directions=("+Z", "-Z")):
    """The modes restricted to DOFs measured along the given directions (e.g. out of plane).

    Returns
    -------
    (xarray.Dataset, list of str)
        The selected modes and the channel names left out.
    """
    dirs = [str(d) for d in modes["direction"].values]
    keep = [i for i, d in enumerate(dirs) if d in directions]
    dropped = [str(modes["channel"].values[i]) for i in range(len(dirs)) if i not in set(keep)]
    if not keep:
        raise InputError(f"the modes have no DOF along {', '.join(directions)} (directions: "
                         f"{', '.join(sorted(set(dirs)))})")
    return modes.isel(dof=keep), dropped


def to_csv(modes):
    """CSV text ``mode,frequency_hz,<channel>...`` with real shapes (each rotated to its largest entry)."""
    shape = modes["shape"].values
    k = np.argmax(np.abs(shape), axis=1)
    phase = shape[np.arange(shape.shape[0]), k] / np.maximum(np.abs(shape[np.arange(shape.shape[0]), k]), 1e-300)
    real = (shape / phase[:, None]).real
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["mode", "frequency_hz"] + [str(c) for c in modes["channel"].values])
    for i in range(shape.shape[0]):
        w.writerow([i + 1, repr(float(modes["frequency"].values[i]))] + [repr(float(v)) for v in real[i]])
    return buf.getvalue()


def read_csv(text, source="modes.csv"):
    """Parse ``mode,frequency_hz,<channel>...`` CSV into a modes Dataset (damping unknown: NaN)."""
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows or rows[0][:2] != ["mode", "frequency_hz"] or len(rows[0]) < 3:
        raise InputError(f"{source}: expected a header mode,frequency_hz,<channel>...")
    names = rows[0][2:]
    try:
        data = np.array([[float(v) for v in r[1:]] for r in rows[1:]])
    except ValueError:
        raise InputError(f"{source}: every value after the header must be a number") from None
    if data.ndim != 2 or data.shape[1] != len(names) + 1:
        raise InputError(f"{source}: every row needs a frequency and {len(names)} shape values")
    n = data.shape[0]
    nan2 = np.full((n, 2), np.nan)
    return make_modes(data[:, 0], np.full(n, np.nan), nan2, nan2, data[:, 1:], {"channel": names},
                      [""] * n, "csv", reason=[NO_DAMPING + " (a modes CSV holds frequencies and shapes)"] * n,
                      source=source)
