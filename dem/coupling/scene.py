"""The scene of a virtual shaker test: plate, patches of particles, excitation, output.

A pure description: parsing and validation only.  Nothing here solves the plate or caches
a result; every ``auto`` choice (``n_rep``, the fidelity) is resolved by
:func:`hcdamp.dem.coupling.plan.plan`.

A scene is read from TOML (``data/scenes/*.toml``; :func:`load_scene`) or built from a
dict (:func:`scene_from_dict`) and validated as a whole: every impossible choice is an
:class:`~hcdamp.data.errors.InputError` with one sentence.  Units are SI unless a key says
otherwise (``_hz``, ``_g``, ``_s``, ``_m``).

TOML layout (every table optional except ``[[patch]]`` for a treated plate)::

    [plate]            mesh = "28x26"; [plate.properties] overrides of Table 1 (e.g. gxz_pa)
    [damping]          other = 0.015; [damping.modes] "(1,1)" = 0.0227 ... (default: Table 3)
    [[patch]]          centre_m = [x, y]; size_m = [a, b]; fill = 0.75; material = "acrylic";
                       cells = 2400; n_rep = 100 or "auto"
    [particles]        contact = "coulomb" | "mindlin"; dt_s = "auto" (the largest
                       1/(fs k) <= 1 us; 1/(8 fs) for a bare plate) or seconds;
                       target_accuracy = 0.1 (for n_rep = "auto"); settle_s = 0.05;
                       run_in_cycles = 160 (2 g at 250 Hz before settling; 0: as poured)
    [excitation]       kind = "linear-sweep" | "log-sweep" | "stepped-sine" | "random";
                       amplitude_g; f0_hz, f1_hz with rate_hz_per_s (linear), rate_oct_per_min
                       (log) or duration_s; frequencies_hz + dwell_s (stepped); f0_hz, f1_hz,
                       duration_s, seed (random: amplitude_g is the RMS)
    [modes]            max_frequency_hz (default 2 x the top excitation frequency)
    [output]           fs_hz = 12800; sensors = "default" or a CSV path (name,x,y)

Particles per cell follow the paper's nominal counting, ``N = round(36 F)`` (docs/theory.md).
"""

from dataclasses import dataclass, field, replace
import math
from pathlib import Path
import tomllib

from hcdamp.data.constants import G
from hcdamp.data import load_bare_modes, load_contact_pair, load_materials, load_plate, load_sensors, read_sensors_csv
from hcdamp.data.errors import InputError
from hcdamp.dem.particles.contact import CONTACT_MODELS, ContactModel
from hcdamp.dem.particles.packing import FULL_CELL_PARTICLES as FULL_CELL, particles_for_fill
from hcdamp.dem.particles.runin import RUN_IN_CYCLES, RUN_IN_G, RUN_IN_HZ, check_run_in

#: The paper's patch: 250 x 250 mm with 2400 cells (427 g of acrylic at F = 1).
PAPER_PATCH_SIZE_M = (0.25, 0.25)
PAPER_PATCH_CELLS = 2400
EXCITATION_KINDS = ("linear-sweep", "log-sweep", "stepped-sine", "random")
#: Version of the representative-cell layout (:func:`hcdamp.dem.coupling.transient.representative_points`; 2: the
#: mirrored midpoint grid). Part of :meth:`Scene.identity`, so cached runs and checkpoints of another layout are
#: not reused.
LAYOUT_VERSION = 2
#: Largest default time step, s (docs/theory.md); "auto" picks the largest divisor of 1/fs below it.
DEFAULT_DT_MAX_S = 1.0e-6
#: Steps per output sample of a bare plate with ``dt_s = "auto"``.
BARE_STEPS_PER_SAMPLE = 8


def particles_per_cell(fill):
    """Return the nominal particle count ``round(36 F)`` of fill fraction `fill` in [0, 1] (0: bare)."""
    if fill == 0:
        return 0
    if not (isinstance(fill, (int, float)) and math.isfinite(fill) and 0.0 <= fill <= 1.0):
        raise InputError(f"fill fraction must be a number in [0, 1] (0.75, not 75), got {fill!r}")
    return particles_for_fill(fill)


@dataclass(frozen=True)
class Patch:
    """A rectangular patch of filled honeycomb cells.

    Attributes
    ----------
    centre : tuple of float
        Patch centre (x, y), m, plate frame.
    size : tuple of float
        Side lengths along X and Y, m.
    fill : float
        Nominal fill fraction in [0, 1].
    material : str
        Particle material name of Table 2 (``data.load_materials``).
    cells : int
        Honeycomb cells in the patch (2400 for the paper's 250 x 250 mm).
    n_rep : int or "auto"
        Representative (simulated) cells of the patch; ``"auto"`` is resolved by the plan
        (:func:`hcdamp.dem.coupling.plan.plan`), never by the scene.
    """

    centre: tuple
    size: tuple = PAPER_PATCH_SIZE_M
    fill: float = 0.75
    material: str = "acrylic"
    cells: int = PAPER_PATCH_CELLS
    n_rep: object = "auto"

    @property
    def particles_per_cell(self):
        return particles_per_cell(self.fill)

    def bounds(self):
        """Return (xmin, xmax, ymin, ymax), m."""
        (x, y), (a, b) = self.centre, self.size
        return x - a / 2, x + a / 2, y - b / 2, y + b / 2


@dataclass(frozen=True)
class Excitation:
    """Base acceleration of the shaker table (edges move rigidly with it).

    Attributes
    ----------
    kind : str
        One of :data:`EXCITATION_KINDS`.
    amplitude_g : float
        Peak acceleration (sweeps, stepped sine) or RMS (random), g.
    f0_hz, f1_hz : float
        Band (sweeps: start and end frequency; random: band edges), Hz.
    duration_s : float
        Length of the excitation, s (settling excluded).
    frequencies_hz : tuple of float
        Stepped sine: the dwell frequencies, Hz.
    dwell_s : float
        Stepped sine: seconds per frequency.
    seed : int
        Random: seed of the generator.
    """

    kind: str = "linear-sweep"
    amplitude_g: float = 0.5
    f0_hz: float = 10.0
    f1_hz: float = 1000.0
    duration_s: float = 99.0
    frequencies_hz: tuple = ()
    dwell_s: float = 0.0
    seed: int = 0

    @property
    def top_frequency_hz(self):
        return max(self.frequencies_hz) if self.kind == "stepped-sine" else max(self.f0_hz, self.f1_hz)

    def describe(self):
        """One line for the recording's ``excitation`` attribute."""
        if self.kind == "stepped-sine":
            freqs = ", ".join(f"{f:g}" for f in self.frequencies_hz)
            return f"base stepped sine {self.amplitude_g:g} g peak at [{freqs}] Hz, {self.dwell_s:g} s dwell"
        what = "RMS band-limited random" if self.kind == "random" else f"peak {self.kind}"
        return (
            f"base {what} {self.amplitude_g:g} g, {self.f0_hz:g}-{self.f1_hz:g} Hz, "
            f"{self.duration_s:g} s" + (f", seed {self.seed}" if self.kind == "random" else "")
        )


@dataclass(frozen=True)
class Scene:
    """A complete virtual test. Build with :func:`scene_from_dict` / :func:`load_scene`.

    Attributes
    ----------
    plate_overrides : dict
        Overrides of Table 1 (``data.load_plate`` keywords).
    mesh : str
        Plate mesh ``"NXxNY"``.
    excited_damping : dict
        Modal damping ratio by mode label, e.g. ``{"(1,1)": 0.0227}``.
    other_damping : float
        Damping ratio of every other retained mode.
    patches : tuple of Patch
    contact : str
        ``"coulomb"`` or ``"mindlin"``.
    dt : float
        DEM and plate time step, s (``1/(fs dt)`` is an integer).
    settle_s : float
        Settling time of the particles before the excitation starts, s.
    run_in_cycles : int
        Cycles of the run-in (``RUN_IN_G`` at ``RUN_IN_HZ``) the poured beds get before
        they settle on the plate (0: as poured and settled).
    target_accuracy : float
        Relative accuracy aimed at by ``n_rep = "auto"``.
    excitation : Excitation
    max_mode_hz : float
        Retained modes: every mode up to this frequency, Hz.
    fs : float
        Output (recording) rate, Hz.
    sensors : object
        ``"default"`` or the path of a sensor CSV.
    """

    plate_overrides: dict = field(default_factory=dict)
    mesh: str = "28x26"
    excited_damping: dict = field(default_factory=dict)
    other_damping: float = 0.015
    patches: tuple = ()
    contact: str = "coulomb"
    dt: float = 0.0
    settle_s: float = 0.05
    run_in_cycles: int = RUN_IN_CYCLES
    target_accuracy: float = 0.1
    excitation: Excitation = field(default_factory=Excitation)
    max_mode_hz: float = 0.0
    fs: float = 12800.0
    sensors: object = "default"

    @property
    def steps_per_sample(self):
        return int(round(1.0 / (self.fs * self.dt)))

    def plate_properties(self):
        return load_plate(**self.plate_overrides)

    def sensor_table(self):
        """Return the sensor Dataset (``data.load_sensors`` layout or the scene's CSV)."""
        if self.sensors == "default":
            return load_sensors()
        path = Path(self.sensors)
        return read_sensors_csv(path.read_text(), source=str(path))

    def particle_mass_kg(self, patch):
        """Total particle mass of `patch` acting on the plate, kg."""
        mat = load_materials()[patch.material]
        return patch.cells * patch.particles_per_cell * mat.sphere_mass_kg

    def with_fill(self, fill):
        """Return the scene with every patch at fill fraction `fill`."""
        return validate_scene(replace(self, patches=tuple(replace(p, fill=fill) for p in self.patches)))

    def with_patches(self, centres, template=None):
        """Return the scene with patches at `centres` (m), like `template` (default: the first patch)."""
        base = template or (self.patches[0] if self.patches else Patch(centre=(0.0, 0.0)))
        return validate_scene(replace(self, patches=tuple(replace(base, centre=tuple(c)) for c in centres)))

    def with_excitation(self, **changes):
        """Return the scene with fields of its :class:`Excitation` changed (e.g. ``duration_s=20.0``)."""
        return validate_scene(replace(self, excitation=replace(self.excitation, **changes)))

    def identity(self):
        """Return a canonical text of everything that decides the simulated result."""
        return repr(
            (
                sorted(self.plate_overrides.items()), self.mesh, sorted(self.excited_damping.items()),
                self.other_damping, self.patches, self.contact, self.dt, self.settle_s,
                ("run_in", self.run_in_cycles, RUN_IN_G, RUN_IN_HZ), self.target_accuracy,
                self.excitation, self.max_mode_hz, self.fs, str(self.sensors),
                ("layout", LAYOUT_VERSION),
            )
        )


def _number(table, key, default, where, positive=True, allow_zero=False):
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where}.{key} must be a finite number, got {value!r}")
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        raise InputError(f"{where}.{key} must be {'>= 0' if allow_zero else 'positive'}, got {value!r}")
    return float(value)


def _pair(value, where):
    try:
        a, b = value
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        raise InputError(f"{where} must be a pair of numbers [x, y] in metres, got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{where} must be finite, got {value!r}")
    return (a, b)


def _check_keys(table, allowed, where):
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(f"unknown key(s) in {where}: {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}")


def _patch(d, i):
    where = f"patch[{i}]"
    if not isinstance(d, dict):
        raise InputError(f"{where} must be a table")
    _check_keys(d, {"centre_m", "size_m", "fill", "material", "cells", "n_rep"}, where)
    if "centre_m" not in d:
        raise InputError(f"{where} needs centre_m = [x, y] (m, plate frame, origin at the centre)")
    cells = d.get("cells", PAPER_PATCH_CELLS)
    if isinstance(cells, bool) or not isinstance(cells, int) or cells < 1:
        raise InputError(f"{where}.cells must be a positive integer, got {cells!r}")
    n_rep = d.get("n_rep", "auto")
    if n_rep != "auto" and (isinstance(n_rep, bool) or not isinstance(n_rep, int) or not 1 <= n_rep <= cells):
        raise InputError(f"{where}.n_rep must be 'auto' or an integer in [1, cells = {cells}], got {n_rep!r}")
    fill = d.get("fill", 0.75)
    particles_per_cell(fill)
    return Patch(
        centre=_pair(d["centre_m"], f"{where}.centre_m"),
        size=_pair(d.get("size_m", PAPER_PATCH_SIZE_M), f"{where}.size_m"),
        fill=float(fill),
        material=str(d.get("material", "acrylic")),
        cells=cells,
        n_rep=n_rep,
    )


def _excitation(d):
    where = "excitation"
    _check_keys(
        d,
        {"kind", "amplitude_g", "f0_hz", "f1_hz", "rate_hz_per_s", "rate_oct_per_min", "duration_s",
         "frequencies_hz", "dwell_s", "seed"},
        where,
    )
    kind = d.get("kind", "linear-sweep")
    if kind not in EXCITATION_KINDS:
        raise InputError(f"excitation.kind must be one of {', '.join(EXCITATION_KINDS)}, got {kind!r}")
    amp = _number(d, "amplitude_g", 0.5, where)
    if kind == "stepped-sine":
        freqs = d.get("frequencies_hz")
        if isinstance(freqs, (int, float)) and not isinstance(freqs, bool):
            freqs = [freqs]
        if not isinstance(freqs, list) or not freqs:
            raise InputError("a stepped-sine excitation needs frequencies_hz = [f1, f2, ...] (Hz)")
        freqs = tuple(_number({"f": f}, "f", None, "excitation.frequencies_hz") for f in freqs)
        if "dwell_s" not in d:
            raise InputError("a stepped-sine excitation needs dwell_s (seconds per frequency)")
        dwell = _number(d, "dwell_s", None, where)
        return Excitation(kind=kind, amplitude_g=amp, frequencies_hz=freqs, dwell_s=dwell,
                          duration_s=dwell * len(freqs), f0_hz=min(freqs), f1_hz=max(freqs))
    f0 = _number(d, "f0_hz", 10.0, where)
    f1 = _number(d, "f1_hz", 1000.0, where)
    if f1 <= f0 and kind != "linear-sweep":
        raise InputError(f"excitation needs f1_hz > f0_hz for a {kind}, got {f0:g} and {f1:g} Hz")
    if f1 == f0:
        raise InputError(f"excitation needs f1_hz != f0_hz, got {f0:g} Hz twice")
    given = [k for k in ("rate_hz_per_s", "rate_oct_per_min", "duration_s") if k in d]
    if len(given) != 1:
        raise InputError(f"excitation ({kind}) needs exactly one of rate_hz_per_s, rate_oct_per_min, duration_s")
    key = given[0]
    value = _number(d, key, None, where)
    if key == "rate_hz_per_s":
        if kind != "linear-sweep":
            raise InputError("rate_hz_per_s applies to a linear-sweep; use rate_oct_per_min or duration_s")
        duration = abs(f1 - f0) / value
    elif key == "rate_oct_per_min":
        if kind != "log-sweep":
            raise InputError("rate_oct_per_min applies to a log-sweep; use rate_hz_per_s or duration_s")
        duration = 60.0 * math.log2(f1 / f0) / value
    else:
        duration = value
    seed = d.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"excitation.seed must be a non-negative integer, got {seed!r}")
    return Excitation(kind=kind, amplitude_g=amp, f0_hz=f0, f1_hz=f1, duration_s=duration, seed=seed)


def scene_from_dict(d):
    """Build and validate a :class:`Scene` from a TOML-like dict (layout in the module docstring).

    Raises
    ------
    InputError
        On any unknown key, impossible value or inconsistent combination.
    """
    if not isinstance(d, dict):
        raise InputError("a scene must be a table")
    _check_keys(d, {"plate", "damping", "patch", "particles", "excitation", "modes", "output", "title"}, "scene")
    plate = d.get("plate", {})
    _check_keys(plate, {"mesh", "properties"}, "plate")
    damping = d.get("damping", {})
    _check_keys(damping, {"other", "modes"}, "damping")
    table3 = load_bare_modes()
    excited = {str(l): float(z) for l, z in zip(table3["label"].values, table3["damping_ratio"].values)}
    for label, zeta in damping.get("modes", {}).items():
        excited[str(label)] = _number({"z": zeta}, "z", None, f"damping.modes.{label}")
    other = _number(damping, "other", float(table3.attrs["other_modes_damping_ratio"]), "damping")
    patches = d.get("patch", [])
    if not isinstance(patches, list):
        raise InputError("patches are written as [[patch]] tables")
    particles = d.get("particles", {})
    _check_keys(particles, {"contact", "dt_s", "settle_s", "run_in_cycles", "target_accuracy"}, "particles")
    exc = _excitation(d.get("excitation", {"duration_s": 99.0}))
    modes = d.get("modes", {})
    _check_keys(modes, {"max_frequency_hz"}, "modes")
    output = d.get("output", {})
    _check_keys(output, {"fs_hz", "sensors"}, "output")
    fs = _number(output, "fs_hz", 12800.0, "output")
    dt = particles.get("dt_s", "auto")
    patch_list = tuple(_patch(p, i) for i, p in enumerate(patches))
    if dt == "auto":
        has_particles = any(p.particles_per_cell > 0 for p in patch_list)
        # a bare plate needs no DEM step: the modal update is exact, 8 steps per sample
        # keep the zero-order hold of the base acceleration within 0.02% at 1 kHz
        per_sample = math.ceil(1.0 / (fs * DEFAULT_DT_MAX_S) - 1e-9) if has_particles else BARE_STEPS_PER_SAMPLE
        dt = 1.0 / (fs * per_sample)
    else:
        dt = _number(particles, "dt_s", None, "particles")
    scene = Scene(
        plate_overrides=dict(plate.get("properties", {})),
        mesh=str(plate.get("mesh", "28x26")),
        excited_damping=excited,
        other_damping=other,
        patches=patch_list,
        contact=str(particles.get("contact", "coulomb")),
        dt=dt,
        settle_s=_number(particles, "settle_s", 0.05, "particles", allow_zero=True),
        run_in_cycles=particles.get("run_in_cycles", RUN_IN_CYCLES),
        target_accuracy=_number(particles, "target_accuracy", 0.1, "particles"),
        excitation=exc,
        max_mode_hz=_number(modes, "max_frequency_hz", 2.0 * exc.top_frequency_hz, "modes"),
        fs=fs,
        sensors=output.get("sensors", "default"),
    )
    return validate_scene(scene)


def contact_model(scene, patch):
    """The :class:`hcdamp.dem.particles.contact.ContactModel` of `patch`'s particles in `scene`."""
    mats = load_materials()
    return ContactModel(
        particle=mats[patch.material],
        wall=mats["aluminium"],
        pp=load_contact_pair(patch.material, patch.material),
        pw=load_contact_pair(patch.material, "aluminium"),
        tangential=scene.contact,
    )


def impact_speed_estimate(scene):
    """Upper estimate of particle-wall impact speeds, m/s.

    The cell walls move with the plate; the bare plate's response at resonance is
    about ``Q = 1/(2 zeta)`` times the base acceleration with a mode-shape factor <= 2,
    at the lowest excited frequency (~160 Hz for Table 1's plate).  Impacts are at most
    twice the wall speed (a particle leaving one face meets the other coming back).
    """
    zeta = min(list(scene.excited_damping.values()) + [scene.other_damping])
    accel = 2.0 * scene.excitation.amplitude_g * G / (2.0 * zeta)
    if scene.excitation.kind == "random":
        accel *= 3.0
    return 2.0 * accel / (2.0 * math.pi * 160.0)


def validate_scene(scene):
    """Check a :class:`Scene` as a whole and return it.

    Raises
    ------
    InputError
        Patches off the plate or overlapping, unknown materials, fill out of range, an
        excitation above the retained modes or the Nyquist frequency, an output rate
        that is not an integer number of steps, or an unstable time step.
    """
    props = scene.plate_properties()
    from hcdamp.dem.plate.mesh import parse_mesh_spec

    parse_mesh_spec(scene.mesh)
    L, W = props.length_m, props.width_m
    if scene.contact not in CONTACT_MODELS:
        raise InputError(f"particles.contact must be one of {', '.join(CONTACT_MODELS)}, got {scene.contact!r}")
    materials = load_materials()
    for i, p in enumerate(scene.patches):
        if p.material not in materials or materials[p.material].radius_m is None:
            known = [k for k, v in materials.items() if v.radius_m is not None]
            raise InputError(f"patch[{i}] material {p.material!r} is not a particle material; known: {', '.join(known)}")
        particles_per_cell(p.fill)
        if min(p.size) <= 0:
            raise InputError(f"patch[{i}] size must be positive, got {p.size} m")
        x0, x1, y0, y1 = p.bounds()
        tol = 1e-9
        if x0 < -L / 2 - tol or x1 > L / 2 + tol or y0 < -W / 2 - tol or y1 > W / 2 + tol:
            raise InputError(
                f"patch[{i}] centred at ({p.centre[0]:g}, {p.centre[1]:g}) m with size {p.size[0]:g} x {p.size[1]:g} m "
                f"reaches off the {L:g} x {W:g} m plate (origin at the centre)"
            )
        for j, q in enumerate(scene.patches[:i]):
            a0, a1, b0, b1 = q.bounds()
            if min(x1, a1) - max(x0, a0) > tol and min(y1, b1) - max(y0, b0) > tol:
                raise InputError(f"patch[{i}] overlaps patch[{j}]")
    check_run_in(RUN_IN_G, RUN_IN_HZ, scene.run_in_cycles, where="particles.run_in_cycles")
    if not 0 < scene.target_accuracy < 1:
        raise InputError(f"particles.target_accuracy must be in (0, 1), got {scene.target_accuracy}")
    for label, zeta in list(scene.excited_damping.items()) + [("other", scene.other_damping)]:
        if not 0 <= zeta < 1:
            raise InputError(f"damping ratio of mode {label} must be in [0, 1), got {zeta}")
    exc = scene.excitation
    top = exc.top_frequency_hz
    if top >= scene.fs / 2:
        raise InputError(f"excitation reaches {top:g} Hz, at or above the Nyquist frequency {scene.fs / 2:g} Hz of the output")
    if scene.max_mode_hz < 2.0 * top:
        raise InputError(
            f"the excitation reaches {top:g} Hz, above half the retained modes' range ({scene.max_mode_hz:g} Hz); "
            f"retain modes up to at least {2 * top:g} Hz"
        )
    if scene.max_mode_hz >= scene.fs / 2:
        raise InputError(
            f"retained modes up to {scene.max_mode_hz:g} Hz would alias in a {scene.fs:g} Hz recording; "
            "lower modes.max_frequency_hz or raise output.fs_hz"
        )
    ratio = 1.0 / (scene.fs * scene.dt)
    if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
        raise InputError(
            f"output rate {scene.fs:g} Hz is not an integer number of {scene.dt:.6g} s steps "
            f"(1/(fs dt) = {ratio:.4f}); use dt_s = \"auto\" or 1/(fs k)"
        )
    filled = [p for p in scene.patches if p.particles_per_cell > 0]
    if filled:
        v = impact_speed_estimate(scene)
        for p in filled:
            limit = contact_model(scene, p).shortest_contact_time(v) / 10.0
            if scene.dt > limit:
                raise InputError(
                    f"dt = {scene.dt:.3g} s is unstable for {p.material} impacts up to ~{v:.2g} m/s: "
                    f"keep dt <= t_contact/10 = {limit:.3g} s"
                )
    if exc.duration_s <= 0:
        raise InputError("excitation duration must be positive")
    return scene


def read_scene_dict(path=None):
    """Read a scene TOML file as a dict, unvalidated (default: ``data/scenes/paper_centre.toml``).

    Raises
    ------
    InputError
        If the file is not valid TOML.
    """
    if path is None:
        from importlib import resources

        text = resources.files("hcdamp.data").joinpath("scenes", "paper_centre.toml").read_text()
        source = "data/scenes/paper_centre.toml"
    else:
        text = Path(path).read_text()
        source = str(path)
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source} is not valid TOML: {exc}") from None
    d.pop("title", None)
    return d


def load_scene(path=None):
    """Read and validate a scene TOML file (default: ``data/scenes/paper_centre.toml``).

    Raises
    ------
    InputError
        If the file is not valid TOML or the scene is invalid.
    """
    return scene_from_dict(read_scene_dict(path))


__all__ = [
    "G", "FULL_CELL", "Patch", "Excitation", "Scene", "particles_per_cell", "scene_from_dict",
    "load_scene", "read_scene_dict", "validate_scene", "contact_model", "impact_speed_estimate",
]
