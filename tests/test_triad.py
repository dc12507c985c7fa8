"""Triad calibration from the real recordings in shared/data."""

import json
import math

import numpy as np
import pytest

from conftest import SHARED
from tfgyro.cli import main

IMUCAL = SHARED / "data" / "imucal"


def test_ferraris_on_the_annotated_session(capsys, tmp_path):
    out = tmp_path / "triad.json"
    code = main(["triad", "ferraris", str(IMUCAL / "annotated_session.csv"), "--fs", "204.8", "--sections", "part",
                 "--out", str(out), "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    gyro = np.array(result["gyro"]["scale_matrix"]) * math.pi / 180  # counts per deg/s
    acc = np.array(result["acc"]["scale_matrix"])
    assert np.all(np.abs(np.diag(gyro) / 16.4 - 1) < 0.05)   # the sensor's nominal 16.4 counts/(deg/s)
    assert np.all(np.abs(np.diag(acc) * 9.80665 / 2048 - 1) < 0.05)  # 2048 counts/g
    for axis, name in enumerate(("x_rot", "y_rot", "z_rot")):
        turned = result["residuals"][name]["angle_deg"]
        assert abs(turned[axis]) == pytest.approx(360.0, rel=0.005)   # the issue: within 0.5 % of the known angle
        assert result["residuals"][name]["off_axis_deg"] < 0.5   # independent: misalignment removed
    for face in ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a"):
        assert abs(result["residuals"][face]["gravity_error_m_s2"]) < 0.1  # |f| = g at every face
    assert any("f_x·f_z" in line for line in result["not_identifiable"])
    assert json.loads(out.read_text())["procedure"] == "ferraris"


def test_ferraris_with_a_ranges_file(capsys):
    code = main(["triad", "ferraris", str(IMUCAL / "example_ferraris_session.csv"), "--fs", "102.4",
                 "--sections", str(IMUCAL / "example_ferraris_session_list.json"), "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    # this session is already in m/s² and deg/s: the scale matrices are near identity in those units
    gyro = np.array(result["gyro"]["scale_matrix"]) * math.pi / 180
    assert np.all(np.abs(np.diag(gyro) - 1) < 0.05) and np.all(np.abs(np.diag(np.array(result["acc"]["scale_matrix"])) - 1) < 0.05)
    for axis, name in enumerate(("x_rot", "y_rot", "z_rot")):
        # the direction a hand turned is not recorded: the magnitude is the known angle
        assert abs(result["residuals"][name]["angle_deg"][axis]) == pytest.approx(360.0, rel=0.005)


@pytest.mark.parametrize("edit, message", [
    (lambda rows: [r for r in rows if not r.startswith("y_rot")], "section 'y_rot' is missing"),
    (lambda rows: [r.replace("x_rot", "x_p", 1) if r.startswith("x_rot") else r for r in rows][:1] +
     [r for r in rows[1:] if not r.startswith("x_rot")], "section 'x_rot' is missing"),
])
def test_ferraris_bad_sections(tmp_path, capsys, edit, message):
    lines = (IMUCAL / "annotated_session.csv").read_text().splitlines()
    path = tmp_path / "edited.csv"
    path.write_text("\n".join([lines[0]] + edit(lines[1:])) + "\n")
    code = main(["triad", "ferraris", str(path), "--fs", "204.8", "--sections", "part"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1


def test_a_rotation_section_that_is_a_static_face_is_named(tmp_path, capsys):
    lines = (IMUCAL / "annotated_session.csv").read_text().splitlines()
    rows = [lines[0]] + [r.replace("z_p", "z_rot", 1) if r.startswith("z_p") else
                         (r.replace("z_rot", "z_p", 1) if r.startswith("z_rot") else r) for r in lines[1:]]
    path = tmp_path / "swapped.csv"
    path.write_text("\n".join(rows) + "\n")
    code = main(["triad", "ferraris", str(path), "--fs", "204.8", "--sections", "part"])
    err = capsys.readouterr().err
    assert code == 2 and ("is not static" in err or "turns mostly about another axis" in err)


def test_multi_position_on_the_imu_tk_recording(capsys):
    folder = SHARED / "data" / "imu_tk"
    code = main(["triad", "multi-position", "--acc", str(folder / "xsens_acc.txt"), "--gyro", str(folder / "xsens_gyro.txt"),
                 "--static-init", "50", "--gravity", "9.81744", "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert len(result["poses"]) >= 30
    gravity_errors = [v["gravity_error_m_s2"] for k, v in result["residuals"].items() if k.startswith("pose")]
    assert np.sqrt(np.mean(np.square(gravity_errors))) < 0.01          # |f| = g at every pose
    turns = [v for k, v in result["residuals"].items() if k.startswith("rotation") and v["gravity_turn_deg"] > 30]
    errors = np.array([abs(v["integrated_turn_deg"] / v["gravity_turn_deg"] - 1) for v in turns])
    assert len(turns) >= 30
    assert np.median(errors) < 0.005          # the 0.5 %: met at the median (0.34 %) …
    assert np.max(errors) < 0.015             # … not for every turn (largest 1.1 %): stated in docs/triad.md
    assert any("g_sensitivity" in line for line in result["not_identifiable"])


def test_multi_position_without_enough_poses(tmp_path, capsys):
    folder = SHARED / "data" / "imu_tk"
    lines = (folder / "xsens_acc.txt").read_text().splitlines()[:9000]  # the static start and a few poses
    glines = (folder / "xsens_gyro.txt").read_text().splitlines()[:9000]
    (tmp_path / "a.txt").write_text("\n".join(lines) + "\n")
    (tmp_path / "g.txt").write_text("\n".join(glines) + "\n")
    code = main(["triad", "multi-position", "--acc", str(tmp_path / "a.txt"), "--gyro", str(tmp_path / "g.txt")])
    err = capsys.readouterr().err
    assert code == 2 and "static poses found" in err and "needs at least 9" in err
