"""icocal.read / icocal.inspect: the shared sample files read to their reference values, the
same numbers as the CLI, the errors it gives, and reading from several threads at once."""

import csv
import os
import threading

import numpy as np
import pytest

import icocal
from conftest import cli_json, run_cli

# file: (samples, damaged blocks, gaps, rate_hz, range_g, start prefix) as tests/cli checks
# them for `inspect --json` (formats.md §4).
SAMPLE_FILES = {
    "ggirread_ax3_testfile.cwa": (17400, 0, 0, 100, 8, "2019-02-26T10:55:05.9"),
    "ggirread_ax3_testfile_corrupt_blocks_0_13_14_142_143_144.cwa": (
        17400 - 6 * 120, 6, None, 100, 8, "2019-02-26T10:55:0"),
    "ggirread_ax6_testfile.cwa": (11320, 0, 0, 100, 16, None),
    "skdh_ax6_sample.cwa": (10360, 0, None, 100, None, None),
    "ggir_actigraph_testfile.gt3x": (17640, 0, 23, 30, 8, "2020-08-26T10:09:00.000+02:00"),
    "ggirread_GENEActiv_testfile.bin": (4800 + 231, 0, 0, None, None, None),
    "skdh_gnactv_sample.bin": (900, 0, None, 50, 8, "2019-05-21T"),
}


@pytest.mark.parametrize("name", sorted(SAMPLE_FILES))
def test_every_sample_file_reads_as_the_cli_says(data_dir, name, tmp_path):
    path = os.path.join(data_dir, name)
    data, info = icocal.read(path)
    samples, damaged, gaps, rate, g_range, start = SAMPLE_FILES[name]
    assert info == cli_json("inspect", path)
    assert info == icocal.inspect(path)
    assert info["samples"] == samples and info["damaged_blocks"] == damaged
    if gaps is not None:
        assert info["gaps"] == gaps
    if rate is not None:
        assert info["rate_hz"] == rate
    if g_range is not None:
        assert info["range_g"] == g_range
    if start is not None:
        assert info["start"].startswith(start), info["start"]
    for key, dtype in (("t", np.float64), ("x", np.float64), ("y", np.float64),
                       ("z", np.float64), ("temperature", np.float32), ("flags", np.uint32)):
        assert data[key].dtype == dtype and data[key].shape == (samples,), key
    assert np.all(np.diff(data["t"]) > 0)
    # Sample for sample what `icocal convert` writes (t,x,y,z[,temperature]; 9 decimals in g).
    out = tmp_path / "converted.csv"
    run_cli("convert", "--input", path, "--output", str(out), statuses=(0, 3))  # 3: damage
    with open(out) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    header, rows = rows[0], rows[1:]
    assert len(rows) == samples
    table = np.array([[float(v) if v else np.nan for v in r] for r in rows])
    for k, key in enumerate(header):
        if key.startswith("temp"):  # the shortest text of each float32: exactly it
            np.testing.assert_array_equal(data["temperature"], table[:, k].astype(np.float32))
            continue
        tol = 1e-9 if key != "t" else 1e-6
        np.testing.assert_allclose(data[key], table[:, k], rtol=0, atol=tol, err_msg=key)


def test_the_skdh_ax6_file_matches_its_reference(data_dir):
    data, info = icocal.read(os.path.join(data_dir, "skdh_ax6_sample.cwa"))
    ref = np.loadtxt(os.path.join(data_dir, "skdh_ax6_sample.reference.csv"), delimiter=",",
                     skiprows=1)
    assert len(ref) == info["samples"] == 10360
    for k, axis in enumerate("xyz"):
        # The reference has 6 decimals; the file's resolution is 1/2048 g.
        np.testing.assert_array_equal(np.rint(data[axis] * 2048), np.rint(ref[:, 1 + k] * 2048))
        np.testing.assert_allclose(data[axis], ref[:, 1 + k], rtol=0, atol=5.001e-7)
    assert np.max(np.abs(data["t"] - ref[:, 0])) < 0.020  # the timing models differ by < 20 ms
    assert info["device"].startswith("AX6") and info["serial"] == "6011802"


def test_the_skdh_geneactiv_file_matches_its_reference(data_dir):
    data, info = icocal.read(os.path.join(data_dir, "skdh_gnactv_sample.bin"))
    ref = np.loadtxt(os.path.join(data_dir, "skdh_gnactv_sample.reference.csv"), delimiter=",",
                     skiprows=1)
    assert len(ref) == info["samples"] == 900
    for k, axis in enumerate("xyz"):
        np.testing.assert_allclose(np.round(data[axis], 4), ref[:, 1 + k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(data["temperature"], ref[:, 4], rtol=0, atol=1e-5)
    # The reference's time is the local clock: 4 h behind UTC in this file.
    assert np.max(np.abs(data["t"] - 4 * 3600 - ref[:, 0])) < 0.020


def test_the_ax3_file_has_its_temperature_and_rate(data_dir):
    data, info = icocal.read(os.path.join(data_dir, "ggirread_ax3_testfile.cwa"))
    lo, hi = info["temperature_c"]
    assert abs(lo - 25.59) < 0.01 and abs(hi - 26.46) < 0.01
    assert abs(info["measured_rate_hz"] - 98.86) < 0.05
    assert np.nanmin(data["temperature"]) == pytest.approx(lo, abs=1e-6)
    assert info["device"].startswith("AX3")


def test_a_text_recording_in_counts_reads_in_g(tmp_path):
    p = tmp_path / "own.csv"
    p.write_text("# sensitivity_per_g: 256\n# zero: 0,0,0\n# range_g: 2\n"
                 "t,x,y,z,temp\n0,0,0,256,20\n0.01,256,0,0,20.5\n0.02,0,-128,0,\n")
    data, info = icocal.read(p)
    np.testing.assert_array_equal(data["z"], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(data["x"], [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(data["y"], [0.0, 0.0, -0.5])
    assert data["temperature"][1] == 20.5 and np.isnan(data["temperature"][2])
    assert info["format"] == "csv" and info["range_g"] == 2 and info["start"] is None


def test_as_frame_is_a_dataframe_indexed_by_time(data_dir):
    pd = pytest.importorskip("pandas")
    frame, info = icocal.read(os.path.join(data_dir, "ggir_actigraph_testfile.gt3x"),
                              as_frame=True)
    assert isinstance(frame, pd.DataFrame) and len(frame) == info["samples"]
    assert list(frame.columns) == ["x", "y", "z", "temperature", "flags"]
    assert frame.index.tz is not None
    # 10:09 at +02:00 in the file: 08:09 UTC.
    assert frame.index[0] == pd.Timestamp("2020-08-26T08:09:00", tz="UTC")


def test_errors_carry_the_cli_message(data_dir, tmp_path):
    missing = str(tmp_path / "missing.cwa")
    with pytest.raises(icocal.FileError) as e:
        icocal.read(missing)
    assert run_cli("inspect", missing, check=False)[2].strip() == "icocal inspect: " + str(e.value)
    with pytest.raises(icocal.FileError):
        icocal.read(tmp_path)  # a directory
    notes = tmp_path / "notes.txt"
    notes.write_text("hello world\n")
    with pytest.raises(icocal.FormatError, match="x, y and z") as e:
        icocal.inspect(notes)
    assert str(e.value) in run_cli("inspect", str(notes), check=False)[2]
    # A .cwa whose header is damaged: refused, not read as zeros.
    raw = bytearray(open(os.path.join(data_dir, "ggirread_ax3_testfile.cwa"), "rb").read())
    raw[2:4] = b"\x00\x00"
    bad = tmp_path / "bad_header.cwa"
    bad.write_bytes(bytes(raw))
    with pytest.raises(icocal.Error) as e:
        icocal.read(bad)
    assert isinstance(e.value, icocal.FormatError), type(e.value)
    with pytest.raises(ValueError):
        icocal.read(notes, time_unit="fortnights")


def test_progress_is_called_and_can_cancel(data_dir):
    path = os.path.join(data_dir, "ggirread_ax3_testfile.cwa")
    seen = []
    icocal.read(path, progress=seen.append)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    with pytest.raises(icocal.Error, match="cancelled"):
        icocal.read(path, progress=lambda f: False)

    def boom(fraction):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        icocal.read(path, progress=boom)


def test_reading_from_several_threads_at_once(data_dir):
    names = sorted(SAMPLE_FILES) * 3
    expected = {n: icocal.read(os.path.join(data_dir, n)) for n in set(names)}
    results, errors = {}, []

    def work(i, name):
        try:
            results[i] = icocal.read(os.path.join(data_dir, name))
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i, n)) for i, n in enumerate(names)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for i, name in enumerate(names):
        data, info = results[i]
        assert info == expected[name][1]
        for key in data:
            np.testing.assert_array_equal(data[key], expected[name][0][key])
