"""The vision's tube-axis estimate as an execution option (`RunOptions.vision_axis`, a trial's
`vision_axis`, `dlomimic experiment table2 --vision-axis`): it reaches the locator, and it enters a
trial's key only when it is not the default, so every committed trial line keeps its key."""
from __future__ import annotations

import json

import numpy as np
import pytest

import dlomimic
from dlomimic.execution.options import VISION_AXES
from dlomimic.experiments.trials import TrialSpec
from dlomimic.perception import AXIS_ESTIMATORS
from dlomimic.execution.options import RunOptions
from dlomimic.experiments.trials import TrialOptions

from conftest import REPO_ROOT

#: The names of a committed key's fields (TrialSpec.from_dict reads them back).
KEY_FIELDS = ("condition", "seed", "demo_sha256", "params", "time_warp", "base_error", "perception",
              "error_direction", "carry", "passivity", "grasp_retries", "grasp_contact_force",
              "internal_force_band", "register_references", "settle", "vision_axis", "depth_noise", "sensor", "scene")


def test_the_options_axes_are_the_locators():
    assert VISION_AXES == AXIS_ESTIMATORS and VISION_AXES[0] == "tube"
    assert dlomimic.RunOptions().vision_axis == "tube"
    with pytest.raises(dlomimic.ParameterError, match=r"^RunOptions.vision_axis must be one of tube, marker; got 'eye'$"):
        dlomimic.RunOptions(vision_axis="eye")


def test_a_key_without_the_axis_is_a_marker_only_trial():
    """The lines committed before the tube-refined fit became the default ran the marker-only
    estimate and their keys leave the axis out: a marker-only trial keeps that key, a default
    (tube-refined) one names its axis, and a key read back gives the same options."""
    plain = TrialSpec(demo="d.h5", condition="normal", seed=3, demo_sha256="0" * 64)
    marker = TrialSpec(demo="d.h5", condition="normal", seed=3, demo_sha256="0" * 64,
                       options=TrialOptions(run=RunOptions(vision_axis="marker")))
    assert plain.run_options().vision_axis == "tube" and marker.run_options().vision_axis == "marker"
    assert "vision_axis" not in json.loads(marker.key)
    assert json.loads(plain.key) == json.loads(marker.key) | {"vision_axis": "tube"}
    for spec in (plain, marker):
        again = TrialSpec.from_dict(dict(json.loads(spec.key), demo="d.h5"))
        assert again.key == spec.key and again.run_options().vision_axis == spec.run_options().vision_axis
    with pytest.raises(dlomimic.ParameterError, match=r"^RunOptions.vision_axis must be one of tube, marker; got 'eye'$"):
        TrialSpec(demo="d.h5", condition="normal", seed=3, options=TrialOptions(run=RunOptions(vision_axis="eye")))


@pytest.mark.parametrize("path", sorted((REPO_ROOT / "docs" / "results").rglob("*.jsonl")),
                         ids=lambda p: str(p.relative_to(REPO_ROOT / "docs" / "results")))
def test_every_committed_trial_file_keeps_its_keys(path):
    """The first and the last line of each committed file: the spec made from its fields has the
    committed key, to the character."""
    lines = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    assert lines, path
    for line in (lines[0], lines[-1]):
        fields = json.loads(line["key"])
        assert set(fields) <= set(KEY_FIELDS), sorted(set(fields) - set(KEY_FIELDS))
        spec = TrialSpec.from_dict({"demo": "any.h5", **fields})
        assert spec.key == line["key"]


def _first_grasp_axis(demo, **run) -> np.ndarray:
    result = dlomimic.execute(demo, "normal", seed=0, run=dlomimic.RunOptions(timeout=8.0, **run))
    assert result.grasps, result.message
    axis = np.asarray(result.grasps[0]["axis"], float)
    return axis / np.linalg.norm(axis)


def test_the_tube_estimate_reaches_the_locator_and_is_nearer_the_true_axis(demo_path):
    """Seed 0 (2 mm depth noise): the first look's axis with the tube-refined fit is nearer the
    simulator's true tube axis at the marker (the oracle's, the same state) than the marker-only one."""
    demo = dlomimic.Demonstration.load(demo_path)
    truth = _first_grasp_axis(demo, perception="oracle")
    marker = _first_grasp_axis(demo, vision_axis="marker")
    tube = _first_grasp_axis(demo, vision_axis="tube")

    def angle(a):
        return np.degrees(np.arccos(min(1.0, abs(float(a @ truth)))))

    assert not np.allclose(marker, tube)
    assert angle(tube) < angle(marker)
    assert angle(tube) <= 0.5
