"""The committed execution-against-camera table (docs/results/camera/camera_execution.md, drawn by
tools/camera_execution_curves.py) says what its trial lines hold: each cell's count is the count
of executions of seeds 0-9 that inserted both constraints, recounted here from the lines."""
from __future__ import annotations

import json

import pytest

from conftest import REPO_ROOT

RESULTS = REPO_ROOT / "docs" / "results"
FILES = {("0 mm", "marker"): "camera/noise0_marker/trials.jsonl", ("2 mm", "marker"): "table2_offset_trials.jsonl",
         ("2 mm", "tube"): "table2_tube/trials.jsonl", ("4 mm", "marker"): "camera/noise4_marker/trials.jsonl",
         ("4 mm", "tube"): "camera/noise4_tube/trials.jsonl", ("Kinect v1", "marker"): "camera/kinect_v1_marker/trials.jsonl",
         ("Kinect v1", "tube"): "camera/kinect_v1_tube/trials.jsonl"}


@pytest.mark.parametrize("camera, axis", sorted(FILES))
def test_each_cell_is_the_count_of_its_lines(camera, axis):
    lines = [json.loads(line) for line in (RESULTS / FILES[camera, axis]).read_text().splitlines() if line.strip()]
    table = (RESULTS / "camera" / "camera_execution.md").read_text()
    column = 2 if axis == "marker" else 3
    for condition in ("normal", "replay"):
        results = {line["seed"]: line["result"] for line in lines if line["condition"] == condition
                   and line["seed"] < 10 and json.loads(line["key"]).get("base_error") is None}
        assert sorted(results) == list(range(10))
        inserted = sum(bool(r["constraint_1"]) and bool(r["constraint_2"]) for r in results.values())
        row = next(r for r in table.splitlines() if r.startswith(f"| {camera} | {condition} |"))
        assert row.split("|")[column + 1].strip().startswith(f"{inserted}/10 ")
