"""The block layer of Universal Files: datasets located, headers parsed, 58b samples, directions, units.

Shared by the readers of :mod:`hcdamp.ema.uff` (58 time histories and FRFs),
:mod:`hcdamp.ema.uff_geometry` (nodes, coordinate systems) and :mod:`hcdamp.ema.modes`
(dataset 55), so that none of them reaches into another's private layer.

The file is memory-mapped (:func:`mapped`) and split into datasets by :func:`scan_blocks`,
which trusts the byte count of each 58b header (pyuff's ``UFF`` class reads the whole file
into memory and finds block ends by searching for ``    -1`` inside the binary data).  Each
block is then parsed by pyuff's own dataset extractors (:func:`parse_block`, 58 header
only unless asked); 58b samples are read with one ``numpy.frombuffer`` per channel straight
from the mapped bytes (:func:`binary_values`).
"""

import mmap
import re
import warnings
from contextlib import contextmanager

import numpy as np

# pyuff's per-dataset extractors parse one block's bytes; its UFF class would load the
# whole file first (see the module docstring), so the blocks are located here.
from pyuff.datasets.dataset_58 import _extract58
from pyuff.datasets.dataset_151 import _extract151
from pyuff.datasets.dataset_164 import _extract164

from hcdamp.data.errors import InputError

__all__ = ["DATA_TYPES", "DIRECTIONS", "binary_values", "direction_code", "direction_name", "mapped",
           "parse_block", "pyuff_half_count_warning", "read_uff_headers", "scan_blocks", "unit_system"]

_DELIM = re.compile(rb"(?m)^ {4}-1[ \t]*\r?$")
DIRECTIONS = {1: "X", 2: "Y", 3: "Z", 4: "RX", 5: "RY", 6: "RZ"}
DATA_TYPES = {2: np.dtype("f4"), 4: np.dtype("f8"), 5: np.dtype("c8"), 6: np.dtype("c16")}

@contextmanager
def mapped(path):
    """Context manager: the file at `path` memory-mapped read-only (InputError if it is empty)."""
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


def _needed_bytes(header_lines):
    """Bytes the samples of a 58b block need by its record 7 (None if unreadable).

    Record 7 (line 7 of the header) holds the ordinate data type (2 real single, 4 real
    double, 5 complex single, 6 complex double), the number of points and the abscissa
    spacing (1 even, 0 uneven: each point also stores its abscissa).
    """
    if len(header_lines) < 7:
        return None
    line = header_lines[6]
    try:
        code, n_pts, even = int(line[0:10]), int(line[10:20]), int(line[20:30])
    except ValueError:
        return None
    if code not in DATA_TYPES:
        return None
    item = DATA_TYPES[code].itemsize
    if even == 1:
        return n_pts * item
    return n_pts * (item + (DATA_TYPES[code].itemsize // 2 if code in (5, 6) else item))


def _closed_at(mm, pos):
    """True if a ``    -1`` delimiter line starts at `pos` (after optional line breaks)."""
    while mm[pos:pos + 1] in (b"\r", b"\n"):
        pos += 1
    return mm[pos:pos + 6] == b"    -1" and mm[pos + 6:pos + 7] in (b"", b"\r", b"\n", b" ")


def pyuff_half_count_warning(blocks, source):
    """Emit one warning if any 58b block carries pyuff's halved byte count (see :func:`scan_blocks`)."""
    bad = [b for b in blocks if "pyuff_half_count" in b]
    if bad:
        warnings.warn(f"{source}: {len(bad)} dataset(s) 58b declare half the data bytes they hold, the writer "
                      f"bug of pyuff <= 2.5.x; read with the byte count the samples need", stacklevel=3)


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
        ``data_start`` and ``n_bytes``.  A 58b header declaring exactly half of the
        bytes its samples need (record 7), with the closing ``-1`` right after the
        needed bytes, is the writer bug of pyuff <= 2.5.x (it counts ``num_pts *
        itemsize`` for complex and uneven data): such a block is read with the needed
        count and marked ``pyuff_half_count`` (the declared count).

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
            header_lines = []
            for _ in range(n_lines):
                line, data_start = _next_line(mm, data_start)
                header_lines.append(line)
            declared = n_bytes
            needed = _needed_bytes(header_lines) if kind == 58 else None
            if needed == 2 * n_bytes and _closed_at(mm, data_start + needed):
                # pyuff <= 2.5.x writes num_pts * itemsize: half of what complex or uneven data need
                n_bytes = needed
                block["pyuff_half_count"] = declared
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


def parse_block(block, mm, source, header_only=True):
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


def binary_values(block, header, mm, source):
    """Read a 58b block's samples with numpy: returns (abscissa, values)."""
    code = int(header["ord_data_type"])
    if code not in DATA_TYPES:
        raise InputError(f"{source}: dataset 58b at byte {block['start']} has unknown data type {code}")
    dtype = DATA_TYPES[code].newbyteorder("<" if int(header.get("byte_ordering", 1)) == 1 else ">")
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


def direction_name(code):
    """Name of a UFF direction code: 3 -> "+Z", -4 -> "-RX", 0 -> "", an unknown code as its digits."""
    code = int(code)
    if abs(code) not in DIRECTIONS:
        return "" if code == 0 else str(code)
    return ("-" if code < 0 else "+") + DIRECTIONS[abs(code)]


def direction_code(direction):
    """UFF direction code of a name ("+Z" -> 3, "-RX" -> -4); 0 for a name along no axis."""
    text = str(direction).strip().upper()
    sign = -1 if text.startswith("-") else 1
    axis = text.lstrip("+-")
    for code, name in DIRECTIONS.items():
        if axis == name:
            return sign * code
    return 0


def read_uff_headers(path):
    """Header-only pass: every dataset's parsed header (58 without data).

    Returns
    -------
    list of dict
        pyuff header dictionaries, with the scanner's byte offsets under ``"_block"``.
    """
    source = str(path)
    with mapped(path) as mm:
        blocks = scan_blocks(mm, source)
        out = []
        for b in blocks:
            header = parse_block(b, mm, source)
            header["_block"] = b
            out.append(header)
    return out

def unit_system(headers):
    """The 164 unit system: (length factor, force factor, description), or None if absent.

    A dataset 164 gives factors that convert file units to SI by division
    (``value_SI = value_file / factor``): length 1000 means millimetres.
    """
    h = next((h for h in headers if h["type"] == 164), None)
    if h is None:
        return None
    name = str(h.get("units_description", "")).strip() or f"code {h['units_code']}"
    return float(h["length"]), float(h["force"]), name
