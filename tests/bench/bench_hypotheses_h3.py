"""H3's maps: the 75%-fill describing-function map with the roughness stiffness floor, and its control.

Both use the same coarse grid (:func:`hcdamp.validation.studies.hypotheses.h3_grid`: 10 accelerations,
5 frequencies, 4 cells x 2 blocks, dt 0.5 us); the control keeps Table 2's modulus, H3 multiplies
the spheres' Young's modulus by :data:`hcdamp.validation.studies.hypotheses.H3_MODULUS_SCALE` (7.9).
Writes ``control.h5`` and ``stiffness-floor.h5`` into the folder given (default ``h3_maps``)
and prints each build's wall and CPU time; then score them with
``hcdamp study hypotheses --maps h3_maps``.

Run:  python tests/bench/bench_hypotheses_h3.py [FOLDER]
"""

import sys
import time
from pathlib import Path

from hcdamp.dem.coupling.surrogate import build_map, write_map
from hcdamp.validation.studies.hypotheses import H3_FILL, H3_MODULUS_SCALE, h3_grid


def main(folder="h3_maps"):
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    for name, scale in (("control", 1.0), ("stiffness-floor", H3_MODULUS_SCALE)):
        t0 = time.perf_counter()
        m = build_map(H3_FILL, grid=h3_grid(), progress=True, modulus_scale=scale)
        write_map(m, out / f"{name}.h5")
        print(f"{name}: modulus x {scale:.3g}, wall {time.perf_counter() - t0:.0f} s, cpu {m.attrs['cpu_s']:.0f} s, "
              f"{m.attrs['particle_steps'] / 1e6:.0f} M particle-steps -> {out / (name + '.h5')}")


if __name__ == "__main__":
    main(*sys.argv[1:])
