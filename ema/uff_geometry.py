"""Test geometry from Universal Files: nodes (15, 2411), coordinate systems (18, 2420), sensors.

A node's coordinates are given in its *definition* coordinate system and the measured
directions of dataset 58 (response node and direction) in its *displacement*
coordinate system (Test.Lab, for example, gives every node its own).  Both are turned
into the global frame here:

- dataset 18 defines a Cartesian system by its origin, a point on its x axis and a
  point in its xz plane, all in a reference system (0 = global);
- dataset 2420 gives a 4x3 matrix (rotation and origin); only systems equal to the
  global frame are accepted, since the format's text does not settle whether the
  rotation's rows or its columns are the local axes (a wrong guess would silently
  turn every direction);
- system 0 (and 1 when it is not defined) is the global frame; a cylindrical or
  spherical system, or a system that is used but not defined, is refused.

Lengths are converted to metres with the 164 unit system (``value_SI = value /
length_factor``); without a 164 dataset the file is taken to be in metres, and the
table says so (attrs ``length_units``).

The sensor table has the schema of :func:`hcdamp.data.read_sensors_csv` (over ``channel``:
``x``, ``y`` in m, ``direction``) plus ``z`` and ``node``: one sensor per response
node and direction of the 58 datasets, named as :func:`hcdamp.ema.uff.read_frf_uff` names
FRF responses (``"12Z"``: node and the direction as written), with the direction in
the global frame (``"+Z"``, ``"-Z"``, ... or ``"skew"`` for one along no global axis).
A file without dataset 58 gives one ``+Z`` sensor per node.
"""

import numpy as np
import xarray as xr
from pyuff.datasets.dataset_15 import _extract15
from pyuff.datasets.dataset_18 import _extract18
from pyuff.datasets.dataset_2411 import _extract2411
from pyuff.datasets.dataset_2420 import _extract2420

from hcdamp.data.errors import InputError
from hcdamp.ema.uff_blocks import direction_name, mapped, parse_block, read_uff_headers, scan_blocks, unit_system

_EXTRACT = {15: _extract15, 18: _extract18, 2411: _extract2411, 2420: _extract2420}
_AXES = {"X": 0, "Y": 1, "Z": 2}


def _blocks(mm, source, kinds):
    """Parsed datasets of the given types, in file order."""
    out = []
    for b in scan_blocks(mm, source):
        if b["type"] not in kinds:
            continue
        text = bytes(mm[b["start"]:b["end"]]).decode("utf-8", errors="replace")
        try:
            out.append(_EXTRACT[b["type"]](text))
        except Exception as exc:  # pyuff raises bare Exceptions for corrupt records
            raise InputError(f"{source}: corrupt dataset {b['type']} at byte {b['start']} ({exc})") from None
    return out


def _systems(sets, source):
    """Coordinate systems: label -> (rotation R with local axes as columns, origin), global frame."""
    raw = {}
    for d in sets:
        if d["type"] == 18:
            for k, num in enumerate(np.asarray(d["cs_num"], dtype=int)):
                raw[int(num)] = ("18", int(d["cs_type"][k]), int(d["ref_cs_num"][k]),
                                 np.asarray(d["ref_o"][k], float), np.asarray(d["x_point"][k], float),
                                 np.asarray(d["xz_point"][k], float))
        elif d["type"] == 2420:
            for num, kind, m in zip(d["CS_sys_labels"], d["CS_types"], d["CS_matrices"]):
                m = np.asarray(m, float)
                raw[int(num)] = ("2420", int(kind), 0, m[3], m[:3].T, None)
    resolved = {}

    def get(num, depth=0):
        if num in resolved:
            return resolved[num]
        if num not in raw:
            if num in (0, 1):
                return np.eye(3), np.zeros(3)
            raise InputError(f"{source}: coordinate system {num} is used but not defined (no dataset 18 or 2420)")
        origin_kind, kind, ref, o, a, b = raw[num]
        if kind != 0:
            raise InputError(f"{source}: coordinate system {num} is not Cartesian (type {kind}); "
                             f"only Cartesian systems are supported")
        if depth > 20:
            raise InputError(f"{source}: coordinate systems refer to each other in a loop")
        if origin_kind == "2420":
            if not (np.allclose(a, np.eye(3), atol=1e-9) and np.allclose(o, 0.0, atol=1e-12)):
                raise InputError(f"{source}: coordinate system {num} of dataset 2420 is not the global frame; "
                                 f"rotated 2420 systems are not supported (whether its matrix rows or columns "
                                 f"are the local axes is not settled by the format's text)")
            rot, origin = a, o
        else:
            x = a - o
            v = b - o
            x /= np.linalg.norm(x)
            z = v - (v @ x) * x
            if np.linalg.norm(z) < 1e-12:
                raise InputError(f"{source}: coordinate system {num}: its xz-plane point lies on its x axis")
            z /= np.linalg.norm(z)
            rot, origin = np.stack([x, np.cross(z, x), z], axis=1), o
        if ref not in (0, num):
            r_ref, o_ref = get(ref, depth + 1)
            rot, origin = r_ref @ rot, o_ref + r_ref @ origin
        resolved[num] = (rot, origin)
        return resolved[num]

    return get


def read_nodes_uff(path):
    """Node coordinates (m, global frame) and displacement systems of a Universal File.

    Returns
    -------
    dict
        ``node`` (int array), ``xyz`` ((n, 3) m, global), ``rotation`` ((n, 3, 3): each
        node's displacement system, local axes as columns), ``length_units`` (text).

    Raises
    ------
    InputError
        No dataset 15 or 2411, or a coordinate system that is not supported.
    """
    source = str(path)
    with mapped(path) as mm:
        sets = _blocks(mm, source, set(_EXTRACT))
        headers = [parse_block(b, mm, source) for b in scan_blocks(mm, source) if b["type"] == 164]
    system = unit_system(headers)
    nodes = [d for d in sets if d["type"] in (15, 2411)]
    if not nodes:
        raise InputError(f"{source}: no node coordinates (dataset 15 or 2411)")
    get = _systems(sets, source)
    num, xyz, rot = [], [], []
    for d in nodes:
        for k, n in enumerate(np.asarray(d["node_nums"], dtype=int)):
            r_def, o_def = get(int(d["def_cs"][k]))
            local = np.array([d["x"][k], d["y"][k], d["z"][k]], dtype=float)
            num.append(int(n))
            xyz.append(o_def + r_def @ local)
            rot.append(get(int(d["disp_cs"][k]))[0])
    length = 1.0 if system is None else system[0]
    units = "m (no dataset 164: metres assumed)" if system is None else f"1/{length:g} m (164 system {system[2]!r})"
    return {"node": np.asarray(num), "xyz": np.asarray(xyz) / length, "rotation": np.asarray(rot),
            "length_units": units}


def _global_direction(rotation, code):
    """Global name ("+Z", "-X", "skew") of a 58 direction code in a node's displacement system."""
    name = direction_name(code)
    if not name:
        return ""
    sign = -1.0 if name.startswith("-") else 1.0
    axis = name.lstrip("+-")
    prefix = "R" if axis.startswith("R") else ""
    vec = sign * rotation[:, _AXES[axis[-1]]]
    k = int(np.argmax(np.abs(vec)))
    if abs(abs(vec[k]) - 1.0) > 1e-6:
        return "skew"
    return ("+" if vec[k] > 0 else "-") + prefix + "XYZ"[k]


def read_sensors_uff(path):
    """Sensor table from a Universal File's geometry and 58 response DOFs.

    Parameters
    ----------
    path : str or os.PathLike
        ``.uff`` / ``.unv`` with dataset 15 or 2411 (and optionally 18/2420, 164, 58).

    Returns
    -------
    xarray.Dataset
        Over ``channel``: coords ``x``, ``y``, ``z`` (m, global), ``node``,
        ``direction`` (global); attrs ``length_units``, ``source``.

    Raises
    ------
    InputError
        No geometry, or a response node of the 58 datasets without coordinates.
    """
    source = str(path)
    geo = read_nodes_uff(path)
    index = {int(n): i for i, n in enumerate(geo["node"])}
    dofs = []
    for h in read_uff_headers(path):
        if h["type"] == 58:
            key = (int(h["rsp_node"]), int(h["rsp_dir"]))
            if key not in dofs:
                dofs.append(key)
    if not dofs:
        dofs = [(int(n), 3) for n in geo["node"]]
    missing = sorted({n for n, _ in dofs if n not in index})
    if missing:
        raise InputError(f"{source}: response node(s) {', '.join(map(str, missing[:10]))} of the 58 datasets "
                         f"have no coordinates in dataset 15/2411")
    names, rows, dirs = [], [], []
    for node, code in dofs:
        i = index[node]
        names.append(f"{node}{direction_name(code).lstrip('+')}")
        rows.append(i)
        dirs.append(_global_direction(geo["rotation"][i], code))
    xyz = geo["xyz"][rows]
    return xr.Dataset(coords={
        "channel": ("channel", names),
        "x": ("channel", xyz[:, 0], {"units": "m"}),
        "y": ("channel", xyz[:, 1], {"units": "m"}),
        "z": ("channel", xyz[:, 2], {"units": "m"}),
        "node": ("channel", geo["node"][rows]),
        "direction": ("channel", dirs),
    }, attrs={"length_units": geo["length_units"], "source": source})


def select_out_of_plane(sensors):
    """The sensors along ±Z (what a plate model's out-of-plane DOFs read), and the names left out."""
    dirs = [str(d) for d in sensors["direction"].values]
    keep = [i for i, d in enumerate(dirs) if d in ("+Z", "-Z")]
    dropped = [str(sensors["channel"].values[i]) for i in range(len(dirs)) if i not in set(keep)]
    if not keep:
        raise InputError(f"{sensors.attrs.get('source', 'sensors')}: no sensor along Z (directions: "
                         f"{', '.join(sorted(set(dirs)))})")
    return sensors.isel(channel=keep), dropped

