"""icocal.calibrate, autocal, apply, read_calibration, write_calibration: the CLI's JSON on the
same input, from a path and from arrays; the calibration applied as `icocal apply` applies it;
the errors it gives."""

import json
import os

import numpy as np
import pytest

import icocal
from conftest import cli_json, run_cli

# A sensor with every parameter away from its ideal (S symmetric, O in g).
TRUE_S = np.array([[1.012, 0.004, -0.003], [0.004, 0.991, 0.002], [-0.003, 0.002, 1.006]])
TRUE_O = np.array([0.021, -0.013, 0.034])


def desk_tour(targets, hold_s=3.0, move_s=1.0, rate=100.0, noise_g=0.002, seed=7):
    """Holds at each target (unit vectors, the true acceleration) with moves between, read by
    a sensor V = S⁻¹ A − O: a realistic MEMS part's 2 mg of AR(1) noise (0.1 s)."""
    rng = np.random.default_rng(seed)
    inverse = np.linalg.inv(TRUE_S)
    rows, t = [], 0.0
    previous = None
    for target in targets:
        target = np.asarray(target, float)
        for k in range(int(move_s * rate) if previous is not None else 0):  # a turn: the direction sweeps, |a| swings
            u = previous + (target - previous) * (k + 1) / (move_s * rate)
            if np.linalg.norm(u) < 0.1:  # through the centre (opposite targets): go round it
                u = u + np.array([0.3, 0.2, 0.1])
            a = u / np.linalg.norm(u) * (1.0 + 0.3 * np.sin(np.pi * k / (move_s * rate)))
            rows.append((t, *(inverse @ a - TRUE_O)))
            t += 1 / rate
        phi, e = np.exp(-1 / (0.1 * rate)), np.zeros(3)
        for _ in range(int(hold_s * rate)):
            e = phi * e + np.sqrt(1 - phi * phi) * rng.normal(0, noise_g, 3)
            rows.append((t, *(inverse @ target - TRUE_O + e)))
            t += 1 / rate
        previous = target
    return np.array(rows)


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write("t,x,y,z\n")
        for r in rows:
            f.write("%.4f,%.7f,%.7f,%.7f\n" % tuple(r))
    return str(path)


@pytest.fixture(scope="module")
def tour(tmp_path_factory):
    rows = desk_tour(icocal.design()["targets"])
    return write_csv(tmp_path_factory.mktemp("tour") / "tour.csv", rows)


def without(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


def test_calibrate_is_the_cli_json_from_a_path_and_from_arrays(tour):
    cli = cli_json("calibrate", "--input", tour)
    from_path = icocal.calibrate(tour)
    assert without(from_path, "calibration") == cli
    data, _ = icocal.read(tour)
    from_data = icocal.calibrate(data)
    assert without(from_data, "calibration") == cli
    assert cli["windows"] == 12 and cli["verdict"]["good_enough"] is True
    # It finds the sensor: S and O within a few standard errors of the truth.
    se = np.array(cli["stderr"])
    assert np.all(np.abs(np.array(cli["O"]) - TRUE_O) < 5 * se[6:] + 1e-4)
    assert abs(cli["S"][0][0] - TRUE_S[0, 0]) < 5 * se[0] + 1e-4


def test_calibrate_options_are_the_cli_flags(tour):
    cli = cli_json("calibrate", "--input", tour, "--model", "offset-scale-6", "--latitude", "52",
                   "--pose-error", "1", "--hold", "1.5")
    mine = icocal.calibrate(tour, model="offset-scale-6", latitude=52, pose_error=1, hold=1.5)
    assert without(mine, "calibration") == cli
    assert cli["model"] == "offset-scale-6" and cli["pose_error_mg"] == 1.0
    with pytest.raises(ValueError, match="unknown method 'magic'"):
        icocal.calibrate(tour, method="magic")
    status, _, err = run_cli("calibrate", "--input", tour, "--method", "magic", check=False)
    assert status == 2


def test_the_calibration_written_is_the_cli_file(tour, tmp_path):
    out = tmp_path / "cli.icocal.json"
    run_cli("calibrate", "--input", tour, "--out", str(out))
    cli_file = icocal.read_calibration(out)
    mine = icocal.calibrate(tour)["calibration"]
    assert without(mine, "created") == without(cli_file, "created")
    written = tmp_path / "mine.icocal.json"
    icocal.write_calibration(mine, written)
    assert icocal.read_calibration(written) == mine
    run_cli("info", str(written))  # the CLI reads what the module wrote
    with pytest.raises(icocal.FormatError, match="format"):
        icocal.write_calibration({**mine, "format": "something else"}, tmp_path / "bad.json")
    with pytest.raises(icocal.FileError):
        icocal.read_calibration(tmp_path / "missing.icocal.json")


def test_a_design_that_cannot_identify_is_a_design_error(tmp_path):
    # Twelve poses, but only along the axes, twice each: the cross-axis terms are not seen.
    axes = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)] * 2
    path = write_csv(tmp_path / "axes.csv", desk_tour(axes))
    with pytest.raises(icocal.DesignError) as e:
        icocal.calibrate(path, model="symmetric-9")
    assert "poses identify only 6 of the 9 parameters" in str(e.value)
    status, _, err = run_cli("calibrate", "--input", path, "--model", "symmetric-9", check=False)
    assert status == 1 and str(e.value) in err


def test_apply_is_icocal_apply(tour, tmp_path):
    cal_path = tmp_path / "tour.icocal.json"
    run_cli("calibrate", "--input", tour, "--out", str(cal_path))
    out = tmp_path / "applied.csv"
    run_cli("apply", "--cal", str(cal_path), "--input", tour, "--output", str(out))
    expected = np.loadtxt(out, delimiter=",", skiprows=1, comments="#")
    data, _ = icocal.read(tour)
    mine = icocal.apply(cal_path, data)
    assert mine.keys() >= {"t", "x", "y", "z"}
    for k, axis in enumerate("xyz"):
        np.testing.assert_allclose(mine[axis], expected[:, 1 + k], rtol=0, atol=1e-9)
    # The dict from read_calibration, and calibrate's own result, apply the same.
    again = icocal.apply(icocal.read_calibration(cal_path), data)
    np.testing.assert_array_equal(again["x"], mine["x"])
    norm = np.sqrt(mine["x"] ** 2 + mine["y"] ** 2 + mine["z"] ** 2)
    raw = np.sqrt(data["x"] ** 2 + data["y"] ** 2 + data["z"] ** 2)
    still = np.abs(raw - 1) < 0.2  # holds, roughly
    assert np.median(np.abs(norm[still] - 1)) < np.median(np.abs(raw[still] - 1))


@pytest.fixture(scope="module")
def week(tmp_path_factory):
    d = tmp_path_factory.mktemp("week")
    path, truth = str(d / "day.cwa"), str(d / "truth.json")
    run_cli("simulate", "--out", path, "--days", "2", "--rate", "25", "--seed", "4",
            "--truth", truth)
    return path, truth


def test_autocal_is_the_cli_json_from_a_path_and_from_arrays(week, tmp_path):
    path, truth = week
    cli = cli_json("autocal", "--input", path, statuses=(0, 3))
    varying = ("seconds", "written", "calibration")
    mine = icocal.autocal(path)
    assert without(mine, *varying) == without(cli, *varying)
    data, _ = icocal.read(path)
    from_data = icocal.autocal(data, range=8)
    # Arrays name no file, format or device.
    arrays_lack = ("file", "format", "device", "serial")
    assert without(from_data, *varying, *arrays_lack) == without(cli, *varying, *arrays_lack)
    assert from_data["file"] == "(data)"
    # The calibration dict is what --out writes.
    out = tmp_path / "day.icocal.json"
    run_cli("autocal", "--input", path, "--out", str(out), check=False)
    if mine["verdict"]["good_enough"]:
        assert without(mine["calibration"], "created") == \
            without(icocal.read_calibration(out), "created")
    assert mine["verdict"]["good_enough"], mine["verdict"]
    true_o = np.array(json.load(open(truth))["O"])
    # The engine's accuracy is tests/cli's business; here: the module found the same sensor.
    assert np.max(np.abs(np.array(mine["O"]) - true_o)) < 0.010


def test_autocal_options_and_errors(week, tmp_path):
    path, _ = week
    cli = cli_json("autocal", "--input", path, "--temperature", "off", "--epoch", "5",
                   statuses=(0, 3))
    mine = icocal.autocal(path, temperature="off", epoch=5)
    assert without(mine, "seconds", "written", "calibration") == without(cli, "seconds",
                                                                          "written")
    with pytest.raises(ValueError, match="--temperature"):
        icocal.autocal(path, temperature="sometimes")
    with pytest.raises(icocal.FileError):
        icocal.autocal(tmp_path)
    with pytest.raises(ValueError, match="'z'"):
        icocal.autocal({"t": np.zeros(3), "x": np.zeros(3), "y": np.zeros(3)})
    with pytest.raises(ValueError, match="one per sample"):
        icocal.autocal({"t": np.zeros(3), "x": np.zeros(3), "y": np.zeros(3), "z": np.zeros(2)})
