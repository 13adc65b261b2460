"""The sensors where users meet them: networked runs on their boards' IMU heading (calibrated
or not), sensor faults in a scenario, `fleet calibrate` and the calibration it writes, and
the ideal loop on a vessel's own sensors (`autopilot.state: estimated`)."""

import json

import pytest
from conftest import ROOT, digest, scenario

from fleet.apps.cli import main
from fleet.apps.run import run_scenario

NETWORKED = """
name: sensed-follow
seed: 4
duration: 90
vessels:
  - id: eb
    type: egoboat
    start: {{speed_mps: 4}}
    route: {{waypoints: [[200, 0], [300, 150], [150, 300]]}}
    autopilot: {{r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}}
  - id: rr
    type: rescuerunner
    control_loop: networked
    dynamics: 6dof
    start: {{x: -25}}
    follow: {{leader: eb, distance_m: 25, angle_deg: 180}}
    autopilot: {{r_a_m: 15, v_max_mps: 10}}
    controller: {{heading_source: {source}}}
environment:
  waves: {{significant_height_m: 0.6, peak_period_s: 4.5, direction_deg: 60}}
links:
  radio: {{model: fixed, drop_pct: 0, latency_ms: 3}}
  onboard:
    imu: {{calibration: {calibration}, faults: {faults}}}
    gps_events: {gps_events}
"""


def run(tmp_path, name, calibration="procedure", source="imu", faults="[]", gps_events="[]"):
    out = tmp_path / name
    result = run_scenario(scenario(NETWORKED.format(calibration=calibration, source=source,
                                                    faults=faults, gps_events=gps_events)),
                          out, plots=False)
    assert result.status == "completed", result.error
    return out, result.metrics["vessels"]["rr"]


def events(folder):
    return [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()]


def test_a_networked_follower_steers_on_its_calibrated_compass_in_waves(tmp_path):
    _, good = run(tmp_path, "calibrated")
    _, bad = run(tmp_path, "uncalibrated", calibration="none")
    assert good["heading_error_imu_rms_deg"] < 3.0
    assert bad["heading_error_imu_rms_deg"] > 3.0
    assert good["waypoints_missed"] == 0
    assert good["mean_follow_distance_m"] == pytest.approx(25, rel=0.25)
    # 1.5 m per axis (2.1 m in the plane), the 0.1 s lag and up to a 0.2 s old fix at ~5 m/s
    assert 1.5 < good["gps_position_error_rms_m"] < 4.0
    _, gps = run(tmp_path, "on-the-gps-course", source="gps")
    assert gps["mean_follow_distance_m"] == pytest.approx(25, rel=0.3)
    assert gps["heading_error_gps_course_rms_deg"] > 0


def test_sensor_faults_in_a_scenario_are_counted_dropped_and_logged(tmp_path):
    faults = ("[{vessel: rr, kind: stuck_gyro, at_s: 30, duration_s: 5}, ]")
    gps = ("[{vessel: rr, kind: dropout, at_s: 40, duration_s: 3},"
           " {vessel: rr, kind: corrupt, at_s: 50, duration_s: 1}]")
    out, m = run(tmp_path, "faults", faults=faults, gps_events=gps)
    seen = [(e["type"], e["t"], e.get("reason")) for e in events(out)
            if e["type"] in ("imu_dropped", "gps_no_fix", "nmea_dropped")]
    # the 50th repeat of the stuck gyro; the first fixes of the dropout and the corruption
    assert seen == [("imu_dropped", 30.98, "stuck_gyro"), ("gps_no_fix", 40.02, None),
                    ("nmea_dropped", 50.02, None)]
    # a recoverable gap: the follower carries on (a breadcrumb or two may go), the failsafe
    # does not fire
    assert m["waypoints_missed"] <= 2
    assert m["mean_follow_distance_m"] == pytest.approx(25, rel=0.3)
    assert not any(e["type"] == "failsafe" for e in events(out))


def test_a_fault_on_a_vessel_without_a_board_is_a_clear_error(tmp_path, capsys):
    text = NETWORKED.format(calibration="procedure", source="imu",
                            faults="[{vessel: nobody, kind: unread, at_s: 1}]", gps_events="[]")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "imu.faults" in err[0] and "'nobody'" in err[0]
    assert not (tmp_path / "out").exists()


def test_fleet_calibrate_writes_what_a_run_reads(tmp_path, capsys):
    path = tmp_path / "follow.yaml"
    path.write_text(NETWORKED.format(calibration="procedure", source="imu", faults="[]",
                                     gps_events="[]"))
    assert main(["calibrate", str(path), "--out", str(tmp_path / "cal")]) == 0
    cal = tmp_path / "cal"
    doc = json.loads((cal / "calibration.json").read_text())
    assert list(doc["vessels"]) == ["rr"]
    assert doc["declination_deg"] == pytest.approx(3.13, abs=0.05)
    assert (cal / "rr.eep").read_text().startswith(":10000000464C4331")  # "FLC1"
    assert (cal / "calibration_rr.png").stat().st_size > 10_000
    # the file's constants are the procedure's: the runs are the same, bit for bit
    a, _ = run(tmp_path, "procedure")
    b, _ = run(tmp_path, "from-file", calibration=str(cal / "calibration.json"))
    for name in ("tracks.parquet", "events.jsonl"):
        assert digest(a / name) == digest(b / name)
    assert main(["calibrate", str(path), "--vessel", "eb", "--out", str(tmp_path / "x")]) == 2
    assert "not a networked Rescuerunner" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_ideal_loop_on_its_own_sensors_in_waves(tmp_path):
    text = (ROOT / "scenarios" / "thesis" / "test05.yaml").read_text().replace(
        "      turn_throttle_pct: 0", "      turn_throttle_pct: 0\n      state: estimated")
    text = text.replace("type: rescuerunner", "type: rescuerunner\n    dynamics: 6dof")
    text += ("environment:\n  waves: {significant_height_m: 0.5, peak_period_s: 4, "
             "direction_deg: 90}\n")
    result = run_scenario(scenario(text), tmp_path / "sensed", plots=True)
    m = result.metrics["vessels"]["rr"]
    assert m["waypoints_missed"] == 0 and m["waypoints_reached"] == 14
    assert m["heading_error_imu_rms_deg"] < 3.0
    assert (tmp_path / "sensed" / "plots" / "heading-rr.png").exists()
    again = run_scenario(scenario(text), tmp_path / "again", plots=False)
    assert again.metrics == result.metrics
