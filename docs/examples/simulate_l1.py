"""The paper's test simulated at fidelity L1, L0 beside it.

The scene is ``data/scenes/paper_centre.toml``: the Table 1 plate clamped to the shaker on all four
edges, a 250 x 250 mm patch of 2400 cells at the plate centre filled to 75 % (27 acrylic spheres per
cell), 0.5 g base excitation.  L0 adds the particles as rigidly attached mass; L1 replaces every cell
by its describing function (equivalent mass and damping of the bed versus wall acceleration and
frequency, read from the maps shipped in ``data/maps``) and solves the harmonic balance of the modal
plate.  Each level prints the four excited modes' frequencies and damping ratios, with the bare
plate's damping (Table 3) for reference.
"""

from hcdamp.dem.coupling.scene import load_scene
from hcdamp.validation.simulate import run_fidelity

scene = load_scene()  # the default scene: the paper's centre patch at 75 % fill
print(f"fill {scene.patches[0].fill:.2f}, {scene.patches[0].cells} cells, excitation "
      f"{scene.excitation.amplitude_g} g ({scene.excitation.kind})")
print(f"{'level':>5} {'mode':>6} {'f Hz':>8} {'zeta':>8} {'bare zeta':>10}")
for fidelity in ("L0", "L1"):
    modes, _, info = run_fidelity(scene, fidelity)
    for mode in modes:
        bare = scene.excited_damping[mode["label"]]
        print(f"{fidelity:>5} {mode['label']:>6} {mode['frequency_hz']:8.1f} {mode['damping_ratio']:8.4f} {bare:10.4f}")
        if fidelity == "L0":  # rigid mass adds no damping: the bare ratios come back
            assert abs(mode["damping_ratio"] / bare - 1) < 0.02, mode
        else:  # the particles damp every excited mode
            assert mode["damping_ratio"] > bare, mode
