"""One recording, three file formats: CSV, NetCDF and UFF 58b, written and read back.

A short synthetic sweep (2 s, 14 channels at 12.8 kHz) is written in each format hcdamp reads, read
back with :func:`hcdamp.ema.read_recording` (which picks the reader by the file's extension), and compared
with the original.  Then its FRFs are written as NetCDF and UFF 58, and identified modes as CSV, the
layout ``hcdamp expand`` reads.  The files go to a temporary folder, removed at the end.
"""

import shutil
import tempfile
from pathlib import Path

import numpy as np

from hcdamp.ema import estimate_frf, read_frf, read_recording, write_frf, write_frf_uff
from hcdamp.ema import write_recording, write_recording_csv, write_recording_uff
from hcdamp.ema.modal import identify
from hcdamp.ema import modes as modes_io
from hcdamp.ema.synth import simulate_sweep

recording = simulate_sweep(duration=4.0, f0=100.0, f1=300.0, noise=0.01, seed=2)
folder = Path(tempfile.mkdtemp(prefix="hcdamp-formats-"))
writers = {"rec.csv": write_recording_csv, "rec.nc": write_recording, "rec.uff": write_recording_uff}
for name, write in writers.items():
    write(recording, folder / name)
    back = read_recording(folder / name)
    error = float(np.max(np.abs(back.accel.values - recording.accel.values)))
    print(f"{name:8} {(folder / name).stat().st_size / 1e6:6.2f} MB  channels {back.sizes['channel']:2d}  "
          f"fs {back.attrs['fs']:.0f} Hz  max |difference| {error:.2g} g")
    assert list(back.channel.values) == list(recording.channel.values) and error < 1e-6

print("CSV head:")
print("\n".join((folder / "rec.csv").read_text().splitlines()[:4]))

frf = estimate_frf(recording, reference="base", resolution=1.0)
write_frf(frf, folder / "frf.nc")
write_frf_uff(frf, folder / "frf.uff")
assert np.allclose(read_frf(folder / "frf.nc").frf.values, frf.frf.values)

modes = identify(frf, method="lscf", band=(120.0, 280.0))
modes_io.write(modes, folder / "modes.csv")
print("modes.csv:", (folder / "modes.csv").read_text().splitlines()[0][:60], "...")
print("written:", ", ".join(sorted(p.name for p in folder.iterdir())))
shutil.rmtree(folder)
