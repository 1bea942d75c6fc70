"""Checkpoints of long coupled runs: the complete state in one atomic ``.npz`` file.

A checkpoint holds every array that decides the rest of the run (modal state, base
motion, particle states, the recording so far, the step counter) and the SHA-256 of
the scene's canonical text (:meth:`dem.coupling.scene.Scene.identity`) together with
the run settings that fix the chunking.  Resuming from a checkpoint of another scene
or other settings is refused with an :class:`~data.errors.InputError`: it would
silently mix two runs.
"""

import hashlib
from pathlib import Path

import numpy as np

from data.atomic import atomic_path
from data.errors import InputError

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
    except (OSError, ValueError) as exc:
        raise InputError(f"{path} is not a readable hcdamp checkpoint ({exc})") from None
    if str(arrays.pop("_format", "")) != FORMAT:
        raise InputError(f"{path} is not an hcdamp checkpoint")
    if str(arrays.pop("_fingerprint")) != fingerprint_hex:
        raise InputError(f"checkpoint {path} belongs to another scene or other run settings; remove it or run without --resume")
    return arrays
