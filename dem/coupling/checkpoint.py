"""Checkpoints of long coupled runs: the complete state in one atomic ``.npz`` file.

A checkpoint holds every array that decides the rest of the run (modal state, base
motion, particle states, the recording so far, the step counter) and the SHA-256 of
the scene's canonical text (:meth:`hcdamp.dem.coupling.scene.Scene.identity`) together with
the run settings that fix the chunking.  Resuming from a checkpoint of another scene
or other settings is refused with an :class:`~hcdamp.data.errors.InputError`: it would
silently mix two runs; so is an unreadable (truncated, corrupt) file.

A write is atomic against a kill at any moment: the state goes to a temporary file in
the checkpoint's folder, is flushed to disk (``fsync``) and only then renamed onto the
checkpoint (``os.replace``), so the previous checkpoint stays valid until the new one
is complete.  A killed writer leaves at most its temporary file, which
:func:`remove_checkpoint` clears at the end of the run.
"""

import hashlib
import os
from pathlib import Path
import zipfile

import numpy as np

from hcdamp.data.atomic import atomic_path
from hcdamp.data.errors import InputError

FORMAT = "hcdamp-checkpoint-1"


def fingerprint(text):
    """SHA-256 hex digest of `text` (the scene identity plus run settings)."""
    return hashlib.sha256(text.encode()).hexdigest()


def save_checkpoint(path, fingerprint_hex, arrays):
    """Write `arrays` (dict of numpy arrays) and the run fingerprint to `path`, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination, ``.npz``.
    fingerprint_hex : str
        :func:`fingerprint` of the run.
    arrays : dict
        Name -> numpy array (or scalar).
    """
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, _format=np.array(FORMAT), _fingerprint=np.array(fingerprint_hex), **arrays)
            fh.flush()
            os.fsync(fh.fileno())
    _fsync_folder(Path(path).parent)


def _fsync_folder(folder):
    """Flush the folder entry of a rename to disk (POSIX; a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def stale_temporaries(path):
    """Temporary files a killed :func:`save_checkpoint` left beside `path` (``.NAME.*.npz``)."""
    path = Path(path)
    return sorted(path.parent.glob(f".{path.name}.*.npz"))


def remove_checkpoint(path):
    """Remove the checkpoint `path` and any temporary files killed writers left beside it."""
    for p in [Path(path), *stale_temporaries(path)]:
        p.unlink(missing_ok=True)


def load_checkpoint(path, fingerprint_hex):
    """Read a checkpoint written by :func:`save_checkpoint` for the same run.

    Returns
    -------
    dict
        Name -> numpy array.

    Raises
    ------
    InputError
        If the file is not a checkpoint or belongs to another scene or other settings.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"{path} is not a readable hcdamp checkpoint ({reason}); remove it or run without --resume") from None
    if str(arrays.pop("_format", "")) != FORMAT:
        raise InputError(f"{path} is not an hcdamp checkpoint")
    if str(arrays.pop("_fingerprint", "")) != fingerprint_hex:
        raise InputError(f"checkpoint {path} belongs to another scene or other run settings; remove it or run without --resume")
    return arrays
