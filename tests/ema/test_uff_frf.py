"""UFF 58/58b FRF reading: every writer's FRFs, references, function types and units.

Files are written at test time by pyuff (the most common Python writer) and by
hcdamp; the FRFs are exact SDOF/2-DOF accelerances so values can be checked against
the analytic function.
"""

import importlib.util
import json
import pathlib
import warnings

import numpy as np
import pytest
import pyuff
import xarray as xr

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.ema.modal import identify
from hcdamp.ema.uff import read_frf_uff
from hcdamp.ema.units import G
from hcdamp.validation.cli import main

_SPEC = importlib.util.spec_from_file_location("uff_fixtures", pathlib.Path(__file__).with_name("uff_fixtures.py"))
fx = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(fx)

FREQS = np.arange(0.0, 400.0, 0.5)


def accelerance(f, fn=(120.0, 260.0), zeta=(0.02, 0.015), modal=(1.0, -0.6)):
    """Exact accelerance (m/s²/N) of a 2-mode system: sum of -ω² A/(Ω² - ω² + 2iζΩω)."""
    w = 2 * np.pi * np.asarray(f)
    out = np.zeros(w.size, complex)
    for fk, zk, ak in zip(fn, zeta, modal):
        om = 2 * np.pi * fk
        out += -w ** 2 * ak / (om ** 2 - w ** 2 + 2j * zk * om * w)
    return out


def write_pyuff(path, sets, binary=0, func_type=4, num="m/s2", den="N", num_spec=12, den_spec=13, extra=()):
    """Write FRFs with pyuff; `sets` = [(rsp_node, rsp_dir, ref_node, ref_dir, values)]."""
    uf = pyuff.UFF(str(path))
    for d in extra:
        uf.write_sets(d, mode="add")
    for rn, rd, qn, qd, values in sets:
        uf.write_sets(pyuff.prepare_58(
            binary=binary, func_type=func_type, rsp_node=rn, rsp_dir=rd, ref_node=qn, ref_dir=qd,
            id1="peer FRF", rsp_ent_name="pt", ref_ent_name="pt", data=np.asarray(values),
            x=FREQS, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=0.5, abscissa_spec_data_type=18,
            ordinate_spec_data_type=num_spec, ordinate_axis_units_lab=num,
            orddenom_spec_data_type=den_spec, orddenom_axis_units_lab=den), mode="add")


def as_transmissibility(raw):
    """Function type 4 -> 5 in record 6 of every dataset 58 (pyuff does not write type 5)."""
    return raw.replace(b"\n    4         0    0         0", b"\n    5         0    0         0")


# --- item 1: what `hcdamp frf -o X.uff` writes, `hcdamp modal` reads ----------------------------------

@pytest.fixture
def resonant_csv(tmp_path, simulate, rng_seed):
    """A base-excited 2-mode recording (120 Hz, ζ 2%; 260 Hz, ζ 1.5%) as CSV, 2048 Hz, 40 s."""
    fs = 2048.0
    rng = np.random.default_rng(rng_seed(11))
    base = rng.standard_normal(int(40 * fs))
    resp = simulate(base, fs, [120.0, 260.0], [0.02, 0.015], share=[1.0, -0.4])
    rec = ema.make_recording(np.stack([resp, base]), ["1Z", "base"], fs, is_reference=[False, True])
    path = tmp_path / "rec.csv"
    ema.write_recording_csv(rec, path)
    return path


def test_cli_frf_to_uff_then_modal(resonant_csv, tmp_path, capsys):
    uff, nc = tmp_path / "f.uff", tmp_path / "f.nc"
    assert main(["frf", str(resonant_csv), "-o", str(uff)]) == 0
    assert main(["frf", str(resonant_csv), "-o", str(nc)]) == 0
    capsys.readouterr()
    assert main(["modal", str(uff), "--json", "--band", "60", "400"]) == 0  # failed on the original code
    via_uff = json.loads(capsys.readouterr().out)["modes"]
    assert main(["modal", str(nc), "--json", "--band", "60", "400"]) == 0
    via_nc = json.loads(capsys.readouterr().out)["modes"]
    freqs = [m["frequency_hz"] for m in via_uff]
    assert len(via_uff) == len(via_nc) and min(abs(f - 120.0) for f in freqs) < 0.5
    # the writer keeps window, nperseg and fs: the same resolution correction, the same modes
    for a, b in zip(via_uff, via_nc):
        assert a["frequency_hz"] == pytest.approx(b["frequency_hz"], rel=1e-6)
        assert a["damping_ratio"] == pytest.approx(b["damping_ratio"], rel=1e-4)
    back = read_frf_uff(uff)
    ref = ema.read_frf(nc)
    for key in ("window", "nperseg", "fs", "estimator", "n_averages"):
        assert back.attrs[key] == ref.attrs[key]
    np.testing.assert_allclose(back["frf"].values, ref["frf"].values, rtol=1e-10)  # ASCII: 12 digits
    np.testing.assert_allclose(back["frequency"].values, ref["frequency"].values, rtol=1e-14)
    for binary in (False, True):  # the writer's coherence option: it comes back
        path = tmp_path / f"coh{int(binary)}.uff"
        ema.write_frf_uff(ref, path, binary=binary, coherence=True)
        again = read_frf_uff(path)
        np.testing.assert_allclose(again["coherence"].values[:, :, 0], ref["coherence"].values,
                                   rtol=0 if binary else 1e-10)


def test_cli_frf_to_uff_then_modal_all_defaults(resonant_csv, tmp_path, capsys):
    uff = tmp_path / "f.uff"
    assert main(["frf", str(resonant_csv), "-o", str(uff)]) == 0
    assert main(["modal", str(uff), "--json"]) == 0
    freqs = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert min(abs(f - 120.0) for f in freqs) < 0.5


def test_hcdamp_multi_reference_round_trip(tmp_path):
    # an odd resolution (fs/nperseg = 0.30029... Hz): the header's 6 digits are restored from fs and nperseg
    f = np.arange(40, 1300) * 2460.0 / 8192
    h = np.stack([np.stack([(r + 1) * (q + 2) * accelerance(f) for q in range(2)], axis=-1) for r in range(3)], axis=1)
    ds = xr.Dataset({"frf": (("frequency", "response", "reference"), h)},
                    coords={"frequency": f, "response": ["a1", "a2", "a3"], "reference": ["hammer", "shaker"],
                            "node": ("response", [11, 12, 13]), "direction": ("response", ["+Z", "-Z", "+X"]),
                            "reference_node": ("reference", [1, 2]),
                            "reference_direction": ("reference", ["+Z", "+Y"])},
                    attrs={"schema": "frf", "estimator": "H1", "window": "hann", "nperseg": 8192, "fs": 2460.0,
                           "n_averages": 12, "overlap": 2 / 3, "units": "m/s2/N", "function": "frf"})
    for binary in (False, True):
        path = tmp_path / f"mimo{int(binary)}.uff"
        ema.write_frf_uff(ds, path, binary=binary)
        back = read_frf_uff(path)
        assert list(back["response"].values) == ["a1", "a2", "a3"]
        assert list(back["reference"].values) == ["hammer", "shaker"]
        assert list(back["direction"].values) == ["+Z", "-Z", "+X"]
        assert list(back["reference_direction"].values) == ["+Z", "+Y"]
        assert back.attrs["units"] == "m/s2/N" and back.attrs["nperseg"] == 8192
        np.testing.assert_allclose(back["frequency"].values, f, rtol=1e-14)
        np.testing.assert_allclose(back["frf"].values, h, rtol=0 if binary else 1e-10)


def test_foreign_frf_has_no_window_attrs(tmp_path):
    path = tmp_path / "peer.uff"
    write_pyuff(path, [(1, 3, 1, 3, accelerance(FREQS))])
    ds = read_frf_uff(path)
    assert ds.attrs["estimator"] == "unknown"
    assert not {"window", "nperseg", "fs"} & set(ds.attrs)  # not in dataset 58: no resolution correction
    modes = identify(ds, "lscf", (60, 380))
    f = np.sort(modes["frequency"].values)
    assert np.min(np.abs(f - 120.0)) < 0.12 and np.min(np.abs(f - 260.0)) < 0.26  # exact FRF: 0.1%
    k = np.argmin(np.abs(modes["frequency"].values - 120.0))
    assert modes["damping_ratio"].values[k] == pytest.approx(0.02, rel=0.05)


# --- item 5: pyuff <= 2.5.x 58b byte counts -------------------------------------------------------------

def test_pyuff_58b_half_byte_count_is_read_with_one_warning(tmp_path):
    h = accelerance(FREQS)
    path = tmp_path / "pyuff58b.uff"
    write_pyuff(path, [(1, 3, 1, 3, h), (2, 3, 1, 3, 0.5 * h)], binary=1)
    raw = path.read_bytes()
    declared = int(raw.split(b"\n")[1][31:43])
    if declared == FREQS.size * 16:
        pytest.skip(f"the installed pyuff {pyuff.__version__} writes correct 58b byte counts")
    # the installed pyuff declares num_pts * 8 for complex doubles that take num_pts * 16 bytes
    assert declared == FREQS.size * 8
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = read_frf_uff(path)
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1 and "pyuff <= 2.5.x" in messages[0] and str(path) in messages[0]
    np.testing.assert_array_equal(ds["frf"].values[:, 0, 0], h)
    np.testing.assert_array_equal(ds["frf"].values[:, 1, 0], 0.5 * h)
    # a real truncation is still a truncation
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[:-200])
    with pytest.raises(InputError, match="truncated|not closed"):
        read_frf_uff(cut)


def test_cli_modal_reports_pyuff_bug_once(tmp_path, capsys):
    path = tmp_path / "pyuff58b.uff"
    write_pyuff(path, [(1, 3, 1, 3, accelerance(FREQS)), (2, 3, 1, 3, accelerance(FREQS))], binary=1)
    if int(path.read_bytes().split(b"\n")[1][31:43]) == FREQS.size * 16:
        pytest.skip(f"the installed pyuff {pyuff.__version__} writes correct 58b byte counts")
    assert main(["modal", str(path), "--band", "60", "380"]) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if "pyuff" in ln]
    assert len(err) == 1 and err[0].startswith("hcdamp: warning:") and "2 dataset(s) 58b" in err[0]


def test_cli_modal_error_is_the_only_line(tmp_path, capsys):
    """Found on the corpus's pyuff-written 58b: a refused band printed the reader's warning and then the error
    (two lines); on error only the error line is printed."""
    path = tmp_path / "pyuff58b.uff"
    write_pyuff(path, [(1, 3, 1, 3, accelerance(FREQS)), (2, 3, 1, 3, accelerance(FREQS))], binary=1)
    if int(path.read_bytes().split(b"\n")[1][31:43]) == FREQS.size * 16:
        pytest.skip(f"the installed pyuff {pyuff.__version__} writes correct 58b byte counts")
    assert main(["modal", str(path), "--band", "100", "101"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hcdamp: error: {path}: band 100-101 Hz holds only"), err


# --- item 6: units from the 58 header and UFF 164 -------------------------------------------------------

@pytest.mark.parametrize("num, den, factor", [
    ("m/s2", "N", 1.0), ("g", "N", G), ("mm/s^2", "N", 1e-3), ("m/s²", "kN", 1e-3), ("g", "lbf", G / 4.4482216152605),
])
def test_units_from_58_labels(tmp_path, num, den, factor):
    path = tmp_path / "u.uff"
    h = accelerance(FREQS)
    write_pyuff(path, [(1, 3, 1, 3, h)], num=num, den=den)
    ds = read_frf_uff(path)
    assert ds.attrs["units"] == "m/s2/N" and ds.attrs["unit_factor"] == pytest.approx(factor, rel=1e-12)
    np.testing.assert_allclose(ds["frf"].values[:, 0, 0], h * factor, rtol=1e-10)


def test_ratio_label_in_latin1(tmp_path):
    # a commercial writer's "(1/N)*(m/s²)" in record 9 alone, the superscript two in Latin-1
    path = tmp_path / "latin1.uff"
    path.write_bytes(fx.ascii58("(1/N)*(m/s\u00b2)").encode("latin-1"))
    ds = read_frf_uff(path)
    assert ds.attrs["units"] == "m/s2/N" and ds.attrs["unit_factor"] == 1.0
    assert list(ds["response"].values) == ["5Z"] and list(ds["reference"].values) == ["1Z"]


def test_units_from_164_system(tmp_path):
    # no labels: acceleration (12) over excitation force (13) in a mm / mN system
    h = accelerance(FREQS[:40])
    path = tmp_path / "mm.uff"
    path.write_text(fx.uff164(1000.0, 1000.0) + fx.ascii58("NONE", 12, "NONE", 13, values=h))
    ds = read_frf_uff(path)
    assert ds.attrs["units"] == "m/s2/N" and ds.attrs["unit_factor"] == pytest.approx(1.0)
    # inches and pound-force (US customary: length 1/0.0254 in per m, force 1/4.448 lbf per N)
    path.write_text(fx.uff164(1 / 0.0254, 1 / 4.4482216152605) + fx.ascii58("NONE", 12, "NONE", 13, values=h))
    ds = read_frf_uff(path)
    assert ds.attrs["unit_factor"] == pytest.approx(0.0254 / 4.4482216152605, rel=1e-12)
    np.testing.assert_allclose(ds["frf"].values[:, 0, 0], h * 0.0254 / 4.4482216152605, rtol=1e-10)
    # neither labels nor 164: units unknown, said so (frequencies and damping do not need them)
    path.write_text(fx.ascii58("NONE", 12, "NONE", 13, values=h))
    ds = read_frf_uff(path)
    assert ds.attrs["units"] == "" and "unknown" in ds.attrs["units_source"]


def test_unknown_unit_label_is_refused(tmp_path):
    path = tmp_path / "bad.uff"
    write_pyuff(path, [(1, 3, 1, 3, accelerance(FREQS))], num="furlong/s2")
    with pytest.raises(InputError, match="unknown unit 'furlong/s2'"):
        read_frf_uff(path)


# --- references and function types ----------------------------------------------------------------------

def test_roving_sensor_and_roving_hammer(tmp_path):
    shapes = [1.0, 0.6, -0.3]
    sensor = tmp_path / "sensor.uff"
    write_pyuff(sensor, [(k + 1, 3, 9, 3, s * accelerance(FREQS)) for k, s in enumerate(shapes)])
    ds = read_frf_uff(sensor)
    assert list(ds["response"].values) == ["1Z", "2Z", "3Z"] and list(ds["reference"].values) == ["9Z"]
    assert list(ds["node"].values) == [1, 2, 3] and "reciprocity" not in ds.attrs
    hammer = tmp_path / "hammer.uff"
    write_pyuff(hammer, [(9, 3, k + 1, 3, s * accelerance(FREQS)) for k, s in enumerate(shapes)])
    hd = read_frf_uff(hammer)
    assert list(hd["response"].values) == ["1Z", "2Z", "3Z"] and list(hd["reference"].values) == ["9Z"]
    assert "Maxwell reciprocity" in hd.attrs["reciprocity"]
    np.testing.assert_array_equal(hd["frf"].values, ds["frf"].values)
    assert read_frf_uff(hammer, reciprocity=False).sizes["reference"] == 3


def test_multi_reference_matrix_and_incomplete(tmp_path):
    sets = [(r, 3, q, 3, (r + 0.1 * q) * accelerance(FREQS)) for q in (7, 8) for r in (1, 2, 3)]
    path = tmp_path / "mimo.uff"
    write_pyuff(path, sets, binary=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = read_frf_uff(path)
    assert ds["frf"].shape == (FREQS.size, 3, 2)
    np.testing.assert_array_equal(ds["frf"].sel(response="2Z", reference="8Z").values, 2.8 * accelerance(FREQS))
    assert list(ds["reference_node"].values) == [7, 8]
    holes = tmp_path / "holes.uff"
    write_pyuff(holes, sets[:-1])
    with pytest.raises(InputError, match="incomplete FRF matrix: 1 of 6 .* missing \\(first: 3Z/8Z\\)"):
        read_frf_uff(holes)


def test_function_types(tmp_path):
    psd = tmp_path / "psd.uff"
    write_pyuff(psd, [(1, 3, 0, 0, np.abs(accelerance(FREQS)))], func_type=9, num="g^2/Hz", den="NONE")
    with pytest.raises(InputError, match=r"found 1 x type 9 \(power spectral density\)"):
        read_frf_uff(psd)
    a, b, mixed = tmp_path / "a.uff", tmp_path / "b.uff", tmp_path / "mixed.uff"
    write_pyuff(a, [(1, 3, 1, 3, accelerance(FREQS))])
    write_pyuff(b, [(2, 3, 1, 3, accelerance(FREQS))], num="g", den="g")
    mixed.write_bytes(a.read_bytes() + as_transmissibility(b.read_bytes()))
    with pytest.raises(InputError, match="mixes FRFs"):
        read_frf_uff(mixed)
    coh, a, b = tmp_path / "coh.uff", tmp_path / "a2.uff", tmp_path / "b2.uff"
    write_pyuff(a, [(1, 3, 1, 3, accelerance(FREQS)), (2, 3, 1, 3, accelerance(FREQS))])
    c = np.linspace(0.5, 1.0, FREQS.size)
    write_pyuff(b, [(2, 3, 1, 3, c), (1, 3, 1, 3, c ** 2)], func_type=6, num="NONE", den="NONE")
    coh.write_bytes(a.read_bytes() + b.read_bytes())
    ds = read_frf_uff(coh)
    np.testing.assert_allclose(ds["coherence"].values[:, :, 0], np.stack([c ** 2, c], axis=1))
    real = tmp_path / "magnitude.uff"
    write_pyuff(real, [(1, 3, 1, 3, np.abs(accelerance(FREQS)))])
    with pytest.raises(InputError, match="holds real values .* needs complex FRFs"):
        read_frf_uff(real)
    trans = tmp_path / "trans.uff"
    write_pyuff(trans, [(1, 3, 1, 3, accelerance(FREQS))], num="m/s2", den="g")
    trans.write_bytes(as_transmissibility(trans.read_bytes()))
    ds = read_frf_uff(trans)
    assert ds.attrs["function"] == "transmissibility" and ds.attrs["units"] == "g/g"
    assert ds.attrs["unit_factor"] == pytest.approx(1 / G)
