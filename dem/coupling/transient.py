"""Fidelity L2: the coupled DEM-plate transient of the paper, as a virtual shaker test.

The modal plate (:mod:`hcdamp.dem.coupling.modal`) and ``N_rep`` representative DEM cells per
patch run in one numba time loop (:mod:`hcdamp.dem.coupling._coupled_kernel`), in chunks of
steps per Python call for progress, checkpoints and resumption:

* Representative cells sit on a midpoint grid of their patch, mirrored about its axes
  (:func:`representative_points`); each stands for ``cells / N_rep`` cells.  Its
  walls follow the plate's ABSOLUTE deflection (``Phi q + z_b``) and slopes there; its
  wall reactions times ``cells / N_rep`` act back as consistent nodal loads.
* Start: the spheres are deposited and settled under gravity in cells at rest
  (:meth:`hcdamp.dem.particles.engine.CellEnsemble.settle`), run in (``scene.run_in_cycles``
  of a 2 g, 250 Hz sine, :meth:`~hcdamp.dem.particles.engine.CellEnsemble.run_in`) and settled
  again, the walls level and uncoupled; the plate is pre-deflected by their
  weight (``q_0 = Omega^-2 Phi^T f_weight``), the spheres are moved with it, and plate and
  cells then settle together for ``scene.settle_s`` before the excitation starts.
  The plate's own weight is a static offset of a linear system and is left out.
* Output: a virtual recording (13 sensors + base, ``scene.fs``) of the absolute
  accelerations, averaged over each sample interval (a boxcar, identical on every
  channel), in the recording schema (:mod:`hcdamp.dem.coupling.virtual`).

The result states the cells each simulated cell stands for and the particle mass
acting on the plate (attrs ``cells_per_representative``, ``particle_mass_kg``, per
patch and in total).
"""

import math
import sys
import time
import warnings

import numpy as np
from tqdm import tqdm

from hcdamp.data.errors import InputError
from hcdamp.data.memory import check_memory
from hcdamp.dem.coupling._coupled_kernel import coupled_chunk
from hcdamp.dem.coupling.checkpoint import fingerprint, load_checkpoint, remove_checkpoint, save_checkpoint
from hcdamp.dem.coupling.excitation import base_acceleration, random_grid
from hcdamp.dem.coupling.modal import modal_plate, point_rows, propagator, sensor_rows
from hcdamp.data.constants import G
from hcdamp.dem.coupling.scene import contact_model, impact_speed_estimate
from hcdamp.dem.coupling.virtual import virtual_recording
from hcdamp.dem.particles import kernels as K
from hcdamp.dem.particles.engine import CellEnsemble
from hcdamp.dem.particles.runin import RUN_IN_G, RUN_IN_HZ

#: Output samples per chunk of the time loop (the unit of progress and checkpoints).
CHUNK_SAMPLES = 64
#: Largest coupling block, steps (the cells run this many steps between plate updates).
MAX_BLOCK = 8
#: Modes with a base participation below this fraction of the largest are not excited (``auto_n_rep``).
EXCITED_PARTICIPATION = 0.05


def _elongation(a, b, aspect):
    """|log| of the length-to-width ratio of the cells of an ``a x b`` grid on a quadrant of ``aspect = hx / hy``."""
    return abs(math.log(aspect * b / a))


def _quadrant_grid(k, aspect):
    """Factors ``(a, b)``, ``a b = k``, of the quadrant grid whose cells are the squarest for ``aspect = hx / hy``."""
    return min(((a, k // a) for a in range(1, k + 1) if k % a == 0), key=lambda ab: _elongation(*ab, aspect))


def representative_points(patch, n):
    """`n` points in `patch` (m) that sample its modes like all its cells, symmetric about both its axes: ``(x, y)``.

    ``n // 4`` points form the midpoint grid ``a x b`` (``a b = n // 4``, cells as square as the
    factors allow) of one quadrant, mirrored into all four: each stands for an equal area, and
    the mean of a smooth ``phi^2`` over them converges like the midpoint rule (the measured
    sampling error of the paper's four modes: 2% at 16 cells, 1.2% at 24, 0.6% at 64 — an R2
    low-discrepancy sequence still had 9% at 100).  An odd remainder adds the centre, a
    remainder of 2 or 3 a pair on the X axis.  A full bed excites only modes symmetric about
    the patch axes through a centred patch, and so does this layout: an asymmetric sample of a
    few cells would also drive the antisymmetric modes (e.g. (2,2) near 475 Hz) that the real
    bed leaves alone.  Counts whose ``n // 4`` has no near-square factors (a prime: a strip)
    sample worse; :func:`sampling_error` measures any layout.
    """
    x0, x1, y0, y1 = patch.bounds()
    cx, cy, hx, hy = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0)
    dx, dy = [], []
    if n >= 4:
        a, b = _quadrant_grid(n // 4, hx / hy)
        u, v = np.meshgrid(hx * (np.arange(a) + 0.5) / a, hy * (np.arange(b) + 0.5) / b)
        u, v = u.ravel(), v.ravel()
        dx, dy = [u, -u, u, -u], [v, v, -v, -v]
    if n % 2:
        dx.append(np.zeros(1))
        dy.append(np.zeros(1))
    if n % 4 >= 2:
        dx.append(np.array([0.5 * hx, -0.5 * hx]))
        dy.append(np.zeros(2))
    return cx + np.concatenate(dx), cy + np.concatenate(dy)


def candidate_counts(patch):
    """The N_rep that ``auto`` chooses from: 1, 2, and the ``4 a b`` whose quadrant grid has cells at most 2:1."""
    x0, x1, y0, y1 = patch.bounds()
    aspect = (x1 - x0) / (y1 - y0)
    quads = [k for k in range(1, patch.cells // 4 + 1) if _elongation(*_quadrant_grid(k, aspect), aspect) <= math.log(2.0)]
    return np.array([n for n in (1, 2) if n <= patch.cells] + [4 * k for k in quads], dtype=int)


def patch_cells(patch):
    """Centres of the patch's cells, m: a uniform ``nx x ny`` grid, ``nx ny ~ cells``, aspect of the patch.

    Honeycomb cells are hexagons, not squares; sampling the plate's modes only needs their
    density over the patch.
    """
    x0, x1, y0, y1 = patch.bounds()
    nx = max(1, round(math.sqrt(patch.cells * (x1 - x0) / (y1 - y0))))
    ny = max(1, round(patch.cells / nx))
    X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx, y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny)
    return X.ravel(), Y.ravel()


def excited_mode_rows(scene, plate=None, modes=None):
    """The retained modes the excitation drives at resonance (the lowest if none).

    Those up to the excitation's top frequency whose base participation ``|Gamma_k|`` is at least
    :data:`EXCITED_PARTICIPATION` of the largest there: the base moves the clamped edges
    uniformly, so modes antisymmetric about a plate axis (e.g. (2,1), (2,2)) are not driven.

    Returns
    -------
    plate, modes : dem.plate.Plate, xarray.Dataset
        The scene's modal plate and the excited subset of its modes.
    """
    if modes is None:
        plate, modes = modal_plate(scene)
    gamma = np.abs(modes.participation.values) * (modes.frequency.values <= scene.excitation.top_frequency_hz)
    keep = np.flatnonzero(gamma >= EXCITED_PARTICIPATION * gamma.max()) if gamma.max() > 0 else [0]
    return plate, modes.isel(mode=keep)


def sampling_error(plate, modes, patch, n_max=None):
    """Modal sampling error of the representative layouts of :func:`candidate_counts` against all the patch's cells.

    For each mode ``k`` and candidate ``n`` (:func:`representative_points`),
    ``e_k(n) = max(|<phi_k^2>_n / <phi_k^2> - 1|, |<phi_k>_n - <phi_k>| / <phi_k^2>^(1/2))``,
    ``<.>`` the mean over the patch's cells (:func:`patch_cells`), ``<.>_n`` over the ``n`` points.
    ``<phi^2>`` is the particle mass the cells put on the mode (added mass and the dissipation
    scale with it), ``<phi>`` the force their weight and inertia exert on it.

    Returns
    -------
    n : numpy.ndarray
        Candidate cell counts (up to `n_max`, default the patch's cells).
    error : numpy.ndarray
        ``(n.size, n_modes)``, 1.
    """
    n_max = patch.cells if n_max is None else min(int(n_max), patch.cells)
    xc, yc = patch_cells(patch)
    full = point_rows(plate, modes, xc, yc)[:, 0, :]
    ms, m = np.mean(full**2, axis=0), np.mean(full, axis=0)
    rms = np.sqrt(ms)
    counts = candidate_counts(patch)
    counts = counts[counts <= n_max]
    err = np.empty((counts.size, full.shape[1]))
    for i, n in enumerate(counts):
        r = point_rows(plate, modes, *representative_points(patch, n))[:, 0, :]
        err[i] = np.maximum(np.abs(np.mean(r**2, axis=0) / ms - 1), np.abs(np.mean(r, axis=0) - m) / rms)
    return counts, err


def auto_n_rep(scene, patch, plate=None, modes=None):
    """Smallest symmetric N_rep from which on the modal sampling error stays within ``scene.target_accuracy``.

    The error (:func:`sampling_error`, worst over the excited modes of
    :func:`excited_mode_rows`) need not fall monotonically with ``n`` (grids of other
    shapes sample differently), so the count returned is the first candidate after which
    every larger candidate also meets the target; the patch's own cell count (every cell
    simulated) is the ceiling.
    """
    plate, modes = excited_mode_rows(scene, plate, modes)
    n, err = sampling_error(plate, modes, patch)
    bad = np.flatnonzero(err.max(axis=1) > scene.target_accuracy)
    if not bad.size:
        return int(n[0])
    if bad[-1] + 1 < n.size:
        return int(n[bad[-1] + 1])
    warnings.warn(f"n_rep = 'auto': no subset of the patch's {patch.cells} cells samples the excited modes within "
                  f"target_accuracy = {scene.target_accuracy:g}; simulating every cell", UserWarning, stacklevel=2)
    return int(patch.cells)


def resolve_n_rep(scene, plate=None, modes=None):
    """Representative cells of every patch of `scene`: integers as given, ``"auto"`` by :func:`auto_n_rep`.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    plate, modes : dem.plate.Plate, xarray.Dataset, optional
        The scene's modal plate (:func:`hcdamp.dem.coupling.modal.modal_plate`); solved here,
        once for all patches, only if some patch has ``n_rep = "auto"`` and none is given.

    Returns
    -------
    tuple of int
        One count per patch.
    """
    out = []
    for p in scene.patches:
        if p.n_rep == "auto":
            if modes is None:
                plate, modes = modal_plate(scene)
            out.append(int(auto_n_rep(scene, p, plate, modes)))
        else:
            out.append(int(p.n_rep))
    return tuple(out)


def cell_layout(scene, n_rep=None):
    """Representative cells of every filled patch.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    n_rep : sequence of int, optional
        Representative cells per patch (default: :func:`resolve_n_rep`).

    Returns
    -------
    dict
        ``x``, ``y`` (m), ``scale`` (cells represented), ``patch`` (index),
        ``particles`` (per cell) arrays over the representative cells, and per-patch lists
        ``cells_per_representative``, ``particle_mass_kg``, ``n_rep``.
    """
    xs, ys, scale, which, counts = [], [], [], [], []
    per_rep, mass, nrep = [], [], []
    counts_per_patch = resolve_n_rep(scene) if n_rep is None else tuple(int(n) for n in n_rep)
    if len(counts_per_patch) != len(scene.patches):
        raise InputError(f"n_rep needs one count per patch ({len(scene.patches)}), got {len(counts_per_patch)}")
    for k, (p, n) in enumerate(zip(scene.patches, counts_per_patch)):
        per_rep.append(p.cells / n)
        mass.append(scene.particle_mass_kg(p))
        nrep.append(n)
        if p.particles_per_cell == 0:
            continue
        x, y = representative_points(p, n)
        xs.append(x)
        ys.append(y)
        scale.append(np.full(n, p.cells / n))
        which.append(np.full(n, k))
        counts.append(np.full(n, p.particles_per_cell))
    cat = (lambda a, dt=float: np.concatenate(a) if a else np.zeros(0, dtype=dt))
    return dict(x=cat(xs), y=cat(ys), scale=cat(scale), patch=cat(which, int), particles=cat(counts, int),
                cells_per_representative=per_rep, particle_mass_kg=mass, n_rep=nrep)


def _ensemble(scene, layout):
    """Deposited and settled cells for the layout (None without particles)."""
    if layout["particles"].size == 0:
        return None
    materials = {scene.patches[k].material for k in set(layout["patch"].tolist())}
    if len(materials) > 1:
        raise InputError(f"L2 runs one particle material per scene, got {', '.join(sorted(materials))}")
    patch = scene.patches[int(layout["patch"][0])]
    ens = CellEnsemble(layout["particles"], contact=contact_model(scene, patch), dt=scene.dt,
                       impact_speed=impact_speed_estimate(scene), gravity=G)
    ens.settle()
    ens.run_in(RUN_IN_G, RUN_IN_HZ, scene.run_in_cycles)
    return ens


def run_steps(scene):
    """Steps of settling and in all of an L2 run of `scene`: ``(n_settle, n_total)``, multiples of the steps per sample."""
    sps = scene.steps_per_sample
    n_settle = sps * int(math.ceil(scene.settle_s / (sps * scene.dt)))
    n_exc = sps * int(math.ceil(scene.excitation.duration_s * scene.fs)) + sps
    return n_settle, n_settle + n_exc


def run_fingerprint(scene):
    """Fingerprint of an L2 run of `scene` (:func:`hcdamp.dem.coupling.checkpoint.fingerprint`): its checkpoints carry it.

    The scene identity and the settings that fix the chunking; ``v3``: the coupled kernel
    with the cells' step inlined (checkpoints of earlier kernels are refused).
    """
    n_settle, n_total = run_steps(scene)
    return fingerprint(f"{scene.identity()}|chunk={CHUNK_SAMPLES}|block={MAX_BLOCK}|steps={n_total}|settle={n_settle}|v3")


def predeflect(ens, rows, scale, omega):
    """Pre-deflect the plate by the settled particles' weight and move the cells with it.

    Parameters
    ----------
    ens : dem.particles.engine.CellEnsemble
        Settled cells (walls at rest); their particles and walls are moved rigidly
        (``p -> p + (0, 0, w) + theta x p``, ``theta = (dw/dy, -dw/dx, 0)``) in place and
        their forces re-evaluated.
    rows : numpy.ndarray
        ``(ncell, 3, nm)`` modal rows at the cells.
    scale : numpy.ndarray
        Cells each representative stands for.
    omega : numpy.ndarray
        ``(nm,)`` natural circular frequencies, rad/s.

    Returns
    -------
    q : numpy.ndarray
        Static modal displacement ``Omega^-2 Phi^T f_weight``.
    g_dem : numpy.ndarray
        Modal force of the weight ``Phi^T f_weight``.
    """
    weight = -ens.counts * ens.contact.mass * ens.gravity
    g_dem = rows[:, 0, :].T @ (scale * weight)
    q = g_dem / omega**2
    arrays = ens.arrays()
    kin, ps = arrays[7], arrays[0]
    kin[:, 0] = rows[:, 0, :] @ q
    kin[:, 1] = rows[:, 1, :] @ q
    kin[:, 2] = rows[:, 2, :] @ q
    kin[:, 3:] = 0.0
    w, sx, sy = kin[:, 0:1], kin[:, 1:2], kin[:, 2:3]
    for fx, fy, fz in ((K.X, K.Y, K.Z), (K.RX, K.RY, K.RZ)):  # the neighbour-list reference too
        x, y, z = ps[:, fx, :].copy(), ps[:, fy, :].copy(), ps[:, fz, :].copy()
        ps[:, fx, :] = x - sx * z
        ps[:, fy, :] = y - sy * z
        ps[:, fz, :] = z + w + sx * x + sy * y
    K.init_cells(*arrays)
    return q, g_dem


#: Default wall-clock seconds between checkpoints (``hcdamp simulate --checkpoint-every``).
CHECKPOINT_EVERY_S = 180.0


def simulate_l2(scene, checkpoint=None, resume=False, checkpoint_every_s=CHECKPOINT_EVERY_S, progress=True,
                stop_after_chunks=None, checkpoint_every_chunks=None, keep_checkpoint=False, n_rep=None,
                plate_and_modes=None):
    """Run the coupled transient of `scene` and return its virtual recording.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    checkpoint : str or os.PathLike, optional
        Checkpoint file (``.npz``), written atomically (:func:`hcdamp.dem.coupling.checkpoint.save_checkpoint`)
        after the first chunk that ends `checkpoint_every_s` of wall time after the last
        write, and removed at the end of a completed run.  A run killed at any moment
        (during a write too) and resumed gives the recording of the uninterrupted run, bit
        for bit.
    resume : bool
        Continue from `checkpoint` (refused if it is unreadable or belongs to another
        scene or other run settings).
    checkpoint_every_s : float
        Wall-clock seconds between checkpoints (positive; the resolution is one chunk,
        :data:`CHUNK_SAMPLES` output samples).
    checkpoint_every_chunks : int, optional
        Also checkpoint after every this many chunks (a trigger independent of the
        machine's speed, for tests).
    keep_checkpoint : bool
        Leave the last checkpoint in place at the end, for a caller that removes it
        (:func:`hcdamp.dem.coupling.checkpoint.remove_checkpoint`) once it has stored the recording:
        a kill in between then still resumes.
    progress : bool
        tqdm progress bar with ETA on stderr.
    stop_after_chunks : int, optional
        Stop (returning None) after this many chunks, having checkpointed: the state a
        killed run leaves (for testing resumption).
    n_rep : sequence of int, optional
        Representative cells per patch, resolved (a plan's ``n_rep``; default:
        :func:`resolve_n_rep`).
    plate_and_modes : tuple, optional
        ``(plate, modes)`` of :func:`hcdamp.dem.coupling.modal.modal_plate` for `scene`, to reuse
        (a plan's); solved here if not given.

    Returns
    -------
    xarray.Dataset
        Recording schema, unit g; attrs ``fidelity="L2"``, ``n_modes``, ``dt``,
        ``cells_per_representative`` and ``n_rep`` (per patch), ``particle_mass_kg`` (total
        on the plate), ``particles_per_cell`` (per patch), ``cpu_s`` (process CPU of
        the whole run, a killed run's share included on resume) and ``particle_steps_per_s``.
    """
    t_start = time.process_time()
    wall_start = time.perf_counter()
    if resume and checkpoint is None:
        raise InputError("--resume needs a checkpoint file")
    if not (isinstance(checkpoint_every_s, (int, float)) and math.isfinite(checkpoint_every_s)
            and checkpoint_every_s > 0):
        raise InputError(f"the checkpoint interval must be a positive number of seconds, got {checkpoint_every_s!r}")
    if checkpoint_every_chunks is not None and not (isinstance(checkpoint_every_chunks, (int, np.integer))
                                                    and checkpoint_every_chunks >= 1):
        raise InputError(f"checkpoint_every_chunks must be a positive integer, got {checkpoint_every_chunks!r}")
    plate, modes = modal_plate(scene) if plate_and_modes is None else plate_and_modes
    sensors = scene.sensor_table()
    layout = cell_layout(scene, resolve_n_rep(scene, plate, modes) if n_rep is None else n_rep)
    nm = modes.sizes["mode"]
    sps = scene.steps_per_sample
    dt = scene.dt
    n_settle, n_total = run_steps(scene)
    chunk = sps * CHUNK_SAMPLES
    block = max(b for b in range(1, MAX_BLOCK + 1) if sps % b == 0)
    n_chunks = int(math.ceil(n_total / chunk))
    samples = float(n_chunks) * CHUNK_SAMPLES
    # modal + base velocities per sample, then sensor velocities, accelerations and the recording (float64, x3)
    check_memory(samples * (nm + 1) * 8 + samples * (sensors.sizes["channel"] + 1) * 8 * 3,
                 f"L2 run of {scene.excitation.duration_s:g} s ({float(n_total):.3g} time steps of "
                 f"{int(layout['x'].size)} simulated cells)")
    A, B = propagator(modes.omega.values, modes.damping_ratio.values, dt)
    gamma = np.ascontiguousarray(modes.participation.values)
    rows = np.ascontiguousarray(point_rows(plate, modes, layout["x"], layout["y"]) if layout["x"].size
                                else np.zeros((0, 3, nm)))
    scale = layout["scale"]
    srows = sensor_rows(plate, modes, sensors)
    fp = run_fingerprint(scene)
    grid = random_grid(scene.excitation, scene.fs) if scene.excitation.kind == "random" else None

    # modal and base velocities at steps 0, sps, 2 sps, ... (CHUNK_SAMPLES per chunk)
    out_qd = np.zeros((n_chunks * CHUNK_SAMPLES, nm))
    out_vb = np.zeros(n_chunks * CHUNK_SAMPLES)
    ens = None
    if resume:
        st = load_checkpoint(checkpoint, fp)
        # the modal basis too: eigsh starts from a random vector, so a re-solve may differ
        # in the last bits (or rotate within near-degenerate pairs)
        A, B, gamma, rows, srows = st["A"], st["B"], st["gamma"], st["rows"], st["srows"]
        arrays = [st[f"dem_{k}"] for k in range(9)]
        q, qd, base, g_dem = st["q"], st["qd"], st["base"], st["g_dem"]
        t_start -= float(st.get("cpu_s", 0.0))  # the killed run's CPU counts too
        first_chunk = int(st["chunk"])
        done = first_chunk * CHUNK_SAMPLES
        out_qd[:done], out_vb[:done] = st["out_qd"], st["out_vb"]
    else:
        ens = _ensemble(scene, layout)
        arrays = list(ens.arrays()) if ens is not None else _empty_dem()
        q = np.zeros(nm)
        qd = np.zeros(nm)
        base = np.zeros(2)
        g_dem = np.zeros(nm)
        if ens is not None:
            q, g_dem = predeflect(ens, rows, scale, modes.omega.values)
        first_chunk = 0
    ps, hist_pp, hist_pw, nl, ip, cp, en, kin, reaction = arrays
    bar = tqdm(total=n_chunks, initial=first_chunk, desc="L2 coupled transient", unit="chunk",
               file=sys.stderr, disable=not progress, leave=False)
    last_save = time.perf_counter()
    done_chunks = 0
    for ch in range(first_chunk, n_chunks):
        step0 = ch * chunk
        n = min(chunk, n_total - step0)
        t_mid = (np.arange(step0, step0 + n) + 0.5 - n_settle) * dt
        a_mid = base_acceleration(scene.excitation, t_mid, grid, scene.fs)
        s0 = ch * CHUNK_SAMPLES
        coupled_chunk(n, step0, sps, block, A, B, gamma, rows, scale, a_mid, q, qd, base, g_dem,
                      ps, hist_pp, hist_pw, nl, ip, cp, en, kin, dt, reaction, out_qd[s0:], out_vb[s0:])
        if not (np.isfinite(q).all() and np.isfinite(ps).all()):
            raise FloatingPointError("the coupled transient became non-finite: reduce dt")
        bar.update(1)
        done_chunks += 1
        last_chunk = ch == n_chunks - 1
        stop = stop_after_chunks is not None and done_chunks >= stop_after_chunks and not last_chunk
        by_chunks = checkpoint_every_chunks is not None and done_chunks % checkpoint_every_chunks == 0
        if checkpoint is not None and not last_chunk and (
                stop or by_chunks or time.perf_counter() - last_save >= checkpoint_every_s):
            state = {f"dem_{i}": a for i, a in enumerate(arrays)}
            state.update(A=A, B=B, gamma=gamma, rows=rows, srows=srows, q=q, qd=qd, base=base, g_dem=g_dem,
                         out_qd=out_qd[:s0 + CHUNK_SAMPLES], out_vb=out_vb[:s0 + CHUNK_SAMPLES],
                         chunk=np.int64(ch + 1), cpu_s=np.float64(time.process_time() - t_start))
            save_checkpoint(checkpoint, fp, state)
            last_save = time.perf_counter()
        if stop:
            bar.close()
            return None
    bar.close()
    # keep the samples from the excitation start
    vqd = out_qd[n_settle // sps:n_total // sps + 1]
    vb = out_vb[n_settle // sps:n_total // sps + 1]
    v_sens = vqd @ srows.T + vb[:, None]
    fs = scene.fs
    acc_s = np.diff(v_sens, axis=0).T * fs
    acc_b = np.diff(vb) * fs
    n_out = int(round(scene.excitation.duration_s * fs))
    cpu = time.process_time() - t_start
    wall = time.perf_counter() - wall_start
    particles = int(ip[:, K.NP].sum()) if ip.shape[0] else 0
    attrs = {
        "fidelity": "L2",
        "method": "coupled modal plate + DEM representative cells (one numba loop)",
        "n_modes": int(nm),
        "max_mode_hz": float(modes.frequency.values[-1]),
        "dt": dt,
        "contact": scene.contact,
        "n_rep": np.asarray(layout["n_rep"], dtype=np.int64),
        "cells_per_representative": np.asarray(layout["cells_per_representative"], dtype=float),
        "particles_per_cell": np.asarray([p.particles_per_cell for p in scene.patches], dtype=np.int64),
        "patch_particle_mass_kg": np.asarray(layout["particle_mass_kg"], dtype=float),
        "particle_mass_kg": float(sum(layout["particle_mass_kg"])),
        "simulated_particles": particles,
        "cpu_s": cpu,
        "wall_s": wall,
        "particle_steps_per_s": particles * (n_total - first_chunk * chunk) / wall if particles else 0.0,
    }
    if checkpoint is not None and not keep_checkpoint:
        remove_checkpoint(checkpoint)
    return virtual_recording(acc_s[:, :n_out], acc_b[:n_out], sensors, fs, scene.excitation, attrs)


def _empty_dem():
    """Zero-cell DEM arrays (a bare plate)."""
    return [np.zeros((0, K.NF, 1)), np.zeros((0, 1, 4)), np.zeros((0, 8, 4)), np.zeros((0, 1, 3), dtype=np.int32),
            np.zeros((0, K.NIP), dtype=np.int64), np.zeros((0, K.NCP)), np.zeros((0, K.NE)), np.zeros((0, 6)),
            np.zeros((0, 3))]


__all__ = ["simulate_l2", "cell_layout", "representative_points", "patch_cells", "excited_mode_rows", "sampling_error",
           "auto_n_rep", "resolve_n_rep", "predeflect", "CHUNK_SAMPLES", "MAX_BLOCK", "CHECKPOINT_EVERY_S",
           "run_steps", "run_fingerprint"]
