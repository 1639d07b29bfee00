"""``rrtapf replay`` through the console script: every mode, and the files it must refuse."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from handmade import write_aborted_flight, write_navigator_flight

from rrtapf_flight.flightlog import FORMAT_VERSION, read_flight_log

pytestmark = [pytest.mark.realtime, pytest.mark.xdist_group("replay-sim-flight")]

REPO = Path(__file__).resolve().parents[2]
RRTAPF = str(Path(sys.executable).with_name("rrtapf"))
CURRENT = str(FORMAT_VERSION).encode()
NEWER = str(FORMAT_VERSION + 1).encode()


def replay(*args, cwd=None):
    return subprocess.run(
        [RRTAPF, "replay", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


@pytest.fixture(scope="module")
def log_path(sim_flight):
    return sim_flight[0]


def test_that_a_sim_flight_replays_as_a_report_with_its_events(log_path):
    result = replay(log_path)
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert "mission table3" in text and "outcome: time_limit" in text
    for uav in ("cf1:", "cf2:", "cf3:"):
        assert uav in text
    assert "tracking error |reference - pose|" in text
    assert "stale_pose_hold  cf3" in text and "stale_pose_land  cf3" in text
    assert "loop: " in text and result.stderr == ""


def test_that_json_is_one_document_with_the_reports_facts(log_path, sim_flight):
    result = replay(log_path, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["truncated"] is False and report["mission"]["name"] == "table3"
    assert report["outcome"]["status"] == sim_flight[1].outcome
    assert set(report["uavs"]) == {"cf1", "cf2", "cf3"}
    # cf3's (another UAV's pose may be late once on a loaded machine: a hold of its own)
    monitored = [
        e for e in report["events"] if e["kind"].startswith("stale_pose") and e["uav_id"] == "cf3"
    ]
    kinds = [(e["kind"], e["uav_id"]) for e in monitored]
    assert kinds[:2] == [("stale_pose_hold", "cf3"), ("stale_pose_land", "cf3")]
    assert 1.9 < monitored[0]["t_s"] < 3.0  # the fault came 2 s into the navigation
    assert report["collisions"] == 0
    for uav in report["uavs"].values():
        assert 0 < uav["tracking_error"]["norm_m"]["mean"] < uav["tracking_error"]["norm_m"]["max"]
        assert all(c > 0 for c in uav["min_obstacle_clearance_m"])
    assert 45 < report["loop"]["rate_hz"] < 55


def test_that_rerun_matches_exactly_and_says_so(log_path):
    result = replay(log_path, "--rerun")
    assert result.returncode == 0, result.stderr
    assert "outputs match exactly" in result.stdout
    assert result.stdout.count("no divergence") == 3


def test_that_rerun_json_reports_zero_differences(log_path):
    result = replay(log_path, "--rerun", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["matches"] is True and document["first_divergent_tick"] is None
    assert {max(u["max_difference"].values()) for u in document["uavs"].values()} == {0.0}


def test_that_a_divergent_rerun_exits_1_naming_the_tick(tmp_path):
    write_navigator_flight(tmp_path / "moved.mcap", moved_setpoint=(12, 0, -0.002))
    result = replay(tmp_path / "moved.mcap", "--rerun")
    assert result.returncode == 1
    assert "DIVERGE from tick 12" in result.stdout
    assert "cf1: max difference reference 0 m" in result.stdout


def test_that_plot_writes_the_five_figures(log_path, tmp_path):
    pytest.importorskip("matplotlib")
    result = replay(log_path, "--plot", tmp_path / "figs")
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert names == [
        "fig2_snapshots.png",
        "fig4_distance_to_goal.png",
        "fig5_compute_time.png",
        "fig7_trajectories.png",
        "fig8_tracking_error.png",
    ]
    for name in names:
        assert (tmp_path / "figs" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {tmp_path / 'figs' / name}" in result.stdout


def test_that_plot_without_matplotlib_is_a_one_line_usage_error(log_path, tmp_path):
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from rrtapf_flight.cli import main\n"
        f"sys.exit(main(['replay', {str(log_path)!r}, '--plot', "
        f"{str(tmp_path / 'figs')!r}]))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "matplotlib" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "figs").exists()


def test_that_export_writes_one_csv_per_channel_with_the_logs_numbers(log_path, tmp_path):
    result = replay(log_path, "--export", "csv", tmp_path / "csv")
    assert result.returncode == 0, result.stderr
    log = read_flight_log(log_path)
    written = {p.stem for p in (tmp_path / "csv").iterdir()}
    nonempty = {t.rsplit("/", 1)[-1] for t in log.channels() if log.message_count(t)}
    assert written == nonempty and {"pose", "tick", "setpoint", "event"} <= written
    with (tmp_path / "csv" / "tick.csv").open() as f:
        rows = list(csv.DictReader(f))
    inputs = log.tick_inputs()
    assert len(rows) == len(inputs.tick)
    assert float(rows[7]["y_m.cf2"]) == inputs.position_m[7, 1, 1]  # bit-identical
    assert rows[0]["active.cf3"] == "1"
    with (tmp_path / "csv" / "setpoint.csv").open() as f:
        header = next(csv.reader(f))
    assert header[:6] == ["log_time_ns", "t_s", "tick", "uav_id", "kind", "x_m"]


def test_that_export_needs_the_csv_format(log_path, tmp_path):
    result = replay(log_path, "--export", "parquet", tmp_path / "out")
    assert result.returncode == 2
    assert result.stderr == "rrtapf: --export parquet: the only format is csv\n"


def test_that_a_truncated_log_replays_up_to_its_last_record_and_says_so(log_path, tmp_path):
    data = log_path.read_bytes()
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6) + 5])
    result = replay(cut, "--json")
    assert result.returncode == 0, result.stderr
    assert "truncated" in result.stderr
    report = json.loads(result.stdout)
    assert report["truncated"] is True and report["outcome"] is None
    full = read_flight_log(log_path).message_count("/rrtapf/tick")
    assert 0 < report["navigation"]["ticks"] < full
    text = replay(cut).stdout
    assert text.splitlines()[1].startswith("TRUNCATED: ")
    assert "outputs match exactly" in replay(cut, "--rerun").stdout


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda data: b"this is a text file\n", "not an MCAP file, so not a flight log"),
        (lambda data: data[:20], "flight log truncated inside its header"),
        (
            lambda data: data.replace(
                b"format_version\x01\x00\x00\x00" + CURRENT,
                b"format_version\x01\x00\x00\x00" + NEWER,
            ),
            "is newer than this program",
        ),
        (
            lambda data: data[:5000] + bytes(b ^ 0xFF for b in data[5000:5010]) + data[5010:],
            "corrupt flight log",
        ),
    ],
    ids=["text", "header-cut", "newer", "corrupted"],
)
def test_that_a_bad_file_is_one_line_with_exit_status_2(log_path, tmp_path, make, message):
    bad = tmp_path / "bad.mcap"
    changed = make(log_path.read_bytes())
    assert changed != log_path.read_bytes()
    bad.write_bytes(changed)
    result = replay(bad)
    assert result.returncode == 2
    assert result.stderr.startswith(f"rrtapf: {bad}: ")
    assert message in result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert result.stdout == ""


def test_that_a_missing_file_is_one_line_with_exit_status_2(tmp_path):
    result = replay(tmp_path / "nothing.mcap")
    assert result.returncode == 2
    assert "cannot read flight log" in result.stderr and result.stderr.count("\n") == 1


def test_that_a_log_without_ticks_reports_but_has_nothing_to_rerun_or_plot(tmp_path):
    write_aborted_flight(tmp_path / "aborted.mcap")
    assert replay(tmp_path / "aborted.mcap").returncode == 0
    rerun = replay(tmp_path / "aborted.mcap", "--rerun")
    assert rerun.returncode == 2 and "no navigation tick to re-run" in rerun.stderr
    pytest.importorskip("matplotlib")
    plot = replay(tmp_path / "aborted.mcap", "--plot", tmp_path / "figs")
    assert plot.returncode == 2 and "no navigation tick to plot" in plot.stderr


def test_that_json_lists_the_files_written_beside_the_rerun(tmp_path):
    write_navigator_flight(tmp_path / "f.mcap")
    result = replay(tmp_path / "f.mcap", "--rerun", "--json", "--export", "csv", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["matches"] is True
    assert sorted(Path(p).name for p in document["files"]) == sorted(
        p.name for p in (tmp_path / "out").iterdir()
    )
