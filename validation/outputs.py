"""Output-path safety for every ``hcdamp`` command that writes: checked before any work.

A command calls :func:`check_output` (one file) or :func:`check_output_folder` (a folder
of named files) right after parsing, before it reads or computes anything, so a bad
``-o`` costs nothing and never destroys data:

* the output is not one of the inputs (same path, symbolic link or hard link: compared
  by device and inode with :func:`os.path.samefile`), so ``hcdamp frf rec.uff -o rec.uff``
  refuses instead of replacing the recording with its FRF;
* its extension is one the command writes (``out.csv`` is not silently NetCDF);
* it is not an existing directory, and the nearest existing ancestor of its folder is a
  directory this process may write into (missing folders are created when writing, as
  :func:`hcdamp.data.atomic.atomic_path` always did).

Writing itself stays :func:`hcdamp.data.atomic.atomic_path` (temporary file beside the target,
then rename; removed on failure): there is one atomic writer in the project.
"""

import os
from pathlib import Path

from hcdamp.data.errors import InputError


def _existing(paths):
    """The input paths that exist on disk (None and non-paths such as "builtin" skipped)."""
    for p in paths:
        if p is None:
            continue
        p = Path(p)
        if p.exists():
            yield p


def _same_file(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _check_not_input(out, inputs):
    if not out.exists():
        return
    for inp in _existing(inputs):
        if _same_file(out, inp):
            how = "" if out.resolve() == inp.resolve() else f" ({inp}, the same file through a link)"
            raise InputError(f"{out}: is an input of this command{how}; refusing to overwrite it "
                             "(choose another output)")


def _check_folder_writable(out):
    """The nearest existing ancestor of `out` must be a writable directory."""
    parent = out.parent if str(out.parent) else Path(".")
    probe = parent
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise InputError(f"{out}: {probe} is not a directory")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"{out}: permission denied (cannot write into {probe})")


def check_output(path, inputs=(), suffixes=None, what="output"):
    """Refuse an output file that would destroy an input or fail after the work.

    Parameters
    ----------
    path : str or os.PathLike
        The output file the command will write.
    inputs : iterable of (str or os.PathLike or None)
        Every file (or folder) the command reads; missing ones and None are ignored.
    suffixes : iterable of str, optional
        The extensions the command writes (lower case, with the dot); None: any.
    what : str
        What the output is, for the message ("FRF output", "report folder", ...).

    Returns
    -------
    pathlib.Path
        `path` as a Path.

    Raises
    ------
    InputError
        One line naming `path` and the cause.
    """
    out = Path(path)
    if suffixes is not None:
        suffixes = tuple(suffixes)
        if out.suffix.lower() not in suffixes:
            raise InputError(f"{out}: unknown {what} format {out.suffix!r}; expected one of {', '.join(suffixes)}")
    if out.is_dir():
        raise InputError(f"{out}: is a directory (the {what} is a file)")
    _check_not_input(out, inputs)
    _check_folder_writable(out)
    return out


def check_output_folder(folder, names=(), inputs=(), what="output folder"):
    """Refuse an output folder that is a file, is not writable, or whose files would replace an input.

    Parameters
    ----------
    folder : str or os.PathLike
        Destination folder (created when writing if missing).
    names : iterable of str
        The files the command writes into it (each checked like :func:`check_output`).
    inputs : iterable of (str or os.PathLike or None)
        Every file the command reads.
    what : str
        For the message.

    Returns
    -------
    pathlib.Path
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: is not a directory (the {what} must be a folder)")
    inputs = list(inputs)
    for inp in _existing(inputs):
        if folder.exists() and _same_file(folder, inp):
            raise InputError(f"{folder}: is an input of this command; refusing to write into it")
    if folder.exists():
        if not os.access(folder, os.W_OK | os.X_OK):
            raise InputError(f"{folder}: permission denied (cannot write into it)")
        for name in names:
            _check_not_input(folder / name, inputs)
    else:
        _check_folder_writable(folder / "x")
    return folder
