"""``apprentice demo`` end to end (slow: a whole scripted session on the simulated arm)."""

from __future__ import annotations

import re

import pytest

from apprentice.app.cli import main
from apprentice.robot.demonstration import Demonstration


@pytest.mark.slow
def test_apprentice_demo_writes_the_report(tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--frames", "4"]) == 0
    report = (out / "report.md").read_text()
    for figure in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report):
        assert (out / figure).stat().st_size > 1000, figure
    for must in (
        "figurines.png",
        "paths_bear.png",
        "paths_rabbit.png",
        "insertion_vs_batch.png",
        "glue_bear.png",
        "glue_rabbit.png",
        "execution.gif",
    ):
        assert must in report
    assert "**operator**: the rabbit is the bear with another head" in report
    # the recordings are there as CSV and as ROS bags, the same in each
    csv = Demonstration.load_csv(out / "demonstrations" / "figurine_two__head.csv")
    for bag in ("figurine_two__head_ros2", "figurine_two__head.bag"):
        back = Demonstration.load_rosbag(out / "demonstrations" / bag)
        assert back.label == csv.label == "figurine_two/head"
        assert abs(back.position - csv.position).max() < 1e-6
    assert "Watchdog alarms during the run: none " in report
    assert "| bear |" in report and "| rabbit |" in report and "| no (" not in report
