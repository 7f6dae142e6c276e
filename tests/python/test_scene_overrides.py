"""Scene overrides of an execution (`dlomimic.simulation.scene.execution_scene`, a trial's `scene`,
`execute --set`, `experiment table2 --set`): the demonstration stays the nominal one, the override
reaches the simulator and the key (only when set), and a tube that no longer fits is refused."""
from __future__ import annotations

import json

import h5py
import pytest

import dlomimic
from dlomimic.cli import main
from dlomimic.cli.text import scene_overrides
from dlomimic.experiments.trials import TrialSpec
from dlomimic.simulation.scene import execution_scene
from dlomimic.experiments.trials import TrialOptions

SHA = "0" * 64


def test_an_override_changes_only_its_field_and_keeps_the_bounds():
    demo_scene = dlomimic.simulation.SceneParams().to_dict()
    scene = execution_scene(demo_scene, {"wall_gap": 0.045, "tube_mass": 2 * demo_scene["tube_mass"]})
    assert scene.wall_gap == 0.045 and scene.tube_mass == 2 * demo_scene["tube_mass"]
    assert {k: v for k, v in scene.to_dict().items() if k not in ("wall_gap", "tube_mass")} == \
           {k: v for k, v in demo_scene.items() if k not in ("wall_gap", "tube_mass")}
    with pytest.raises(dlomimic.ParameterError, match=r"^the tube no longer fits the gripper: diameter 0\.074 m"):
        execution_scene(demo_scene, {"tube_radius": 0.035})
    with pytest.raises(dlomimic.ParameterError, match=r"^SceneParams\.wall_gap 0\.04 m must exceed the tube's diameter"):
        execution_scene(demo_scene, {"wall_gap": 0.04})
    with pytest.raises(dlomimic.ParameterError, match=r"^unknown SceneParams field 'tube_colour'"):
        execution_scene(demo_scene, {"tube_colour": 1.0})


def test_the_command_line_reads_factors_of_the_demonstrations_value():
    demo_scene = dlomimic.simulation.SceneParams().to_dict()
    assert scene_overrides(["tube_bending_stiffness=x4", "wall_gap=0.045"], demo_scene) == {
        "tube_bending_stiffness": 4 * demo_scene["tube_bending_stiffness"], "wall_gap": 0.045}
    with pytest.raises(dlomimic.ParameterError, match=r"^--set expects FIELD=VALUE"):
        scene_overrides(["wall_gap"], demo_scene)
    with pytest.raises(dlomimic.ParameterError, match=r"^--set markers: not a numeric field"):
        scene_overrides(["markers=1"], demo_scene)


def test_the_key_has_the_scene_only_when_set():
    plain = TrialSpec(demo="d.h5", condition="normal", seed=1, demo_sha256=SHA)
    assert "scene" not in json.loads(plain.key)
    assert TrialSpec(demo="d.h5", condition="normal", seed=1, demo_sha256=SHA, options=TrialOptions(scene={})).key == plain.key
    gap = TrialSpec(demo="d.h5", condition="normal", seed=1, demo_sha256=SHA, options=TrialOptions(scene={"wall_gap": 0.045}))
    assert json.loads(gap.key) == json.loads(plain.key) | {"scene": {"wall_gap": 0.045}}
    with pytest.raises(dlomimic.ParameterError, match=r"^TrialOptions.scene: unknown SceneParams field 'gap'"):
        TrialSpec(demo="d.h5", condition="normal", seed=1, options=TrialOptions(scene={"gap": 0.045}))


def test_execute_set_reaches_the_simulator_and_the_recording(demo_path, tmp_path, capsys):
    """A short run (5 s) with the clip's gap narrowed: the recording's scene holds the override, the
    demonstration file is untouched."""
    out = tmp_path / "gap.h5"
    assert main(["execute", str(demo_path), "--set", "wall_gap=0.045", "--set", "tube_mass=x2", "--timeout", "5",
                 "--record", str(out), "--json"]) == 0
    demo_scene = dlomimic.Demonstration.load(demo_path).scene
    recorded = dlomimic.Demonstration.load(out).scene
    assert recorded["wall_gap"] == 0.045 and recorded["tube_mass"] == 2 * demo_scene["tube_mass"]
    assert {k: v for k, v in recorded.items() if k not in ("wall_gap", "tube_mass")} == \
           {k: v for k, v in demo_scene.items() if k not in ("wall_gap", "tube_mass")}
    with h5py.File(demo_path) as f:
        assert json.loads(f.attrs["scene"])["wall_gap"] == demo_scene["wall_gap"] != 0.045
    assert main(["execute", str(demo_path), "--set", "tube_radius=0.035"]) == 2
    assert "the tube no longer fits the gripper" in capsys.readouterr().err
