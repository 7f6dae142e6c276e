"""The scene parameters and the generated MJCF (dlomimic.simulation.SceneParams, generate_mjcf)."""
import json
import math
import subprocess
import sys

import pytest

import dlomimic
from dlomimic.simulation import simulator as sim


def test_scene_params_keywords_and_dict_round_trip_through_json():
    p = sim.SceneParams(tube_segments=30, wall_gap=0.06, markers=[{"arc_length": 0.4}],
                        constraints=[{"x": 0.05, "y": -0.2}, sim.ConstraintPlacement(0.0, 0.3, 0.1)])
    assert p.tube_segments == 30 and p.wall_gap == 0.06
    assert [m.arc_length for m in p.markers] == [0.4]
    d = json.loads(json.dumps(p.to_dict()))
    q = sim.SceneParams.from_dict(d)
    assert q == p
    assert q.constraints[1].yaw == 0.1
    assert sim.SceneParams() != p


def test_defaults_are_the_papers_setup():
    p = sim.SceneParams()
    assert (p.tube_length, p.tube_radius, p.tube_mass) == (1.25, 0.02, 1.25)
    assert (p.wall_length, p.wall_height, p.wall_gap) == (0.12, 0.10, 0.05)
    assert p.timestep == 0.001 and p.tube_segments >= 20
    assert len(p.constraints) == 2


def test_the_default_layout_offsets_constraint_2_across_the_tube():
    p = sim.SceneParams()
    assert sim.CONSTRAINT_LAYOUTS == ("offset", "inline")
    assert [(c.x, c.y, c.yaw) for c in p.constraints] == [(0.0, -0.25, 0.0), (-0.10, 0.25, 0.0)]
    assert [(c.x, c.y, c.yaw) for c in sim.constraint_layout("offset")] == [(c.x, c.y, c.yaw) for c in p.constraints]
    c1, c2 = p.constraints
    # Across the tube's direction (walls along y) by twice the gap: more than one slot's width.
    assert abs(c2.x - c1.x) == pytest.approx(2 * p.wall_gap)
    inline = sim.constraint_layout("inline")
    assert [(c.x, c.y, c.yaw) for c in inline] == [(0.0, -0.25, 0.0), (0.0, 0.25, 0.0)]
    from dlomimic.simulation.scene import LAYOUTS

    assert LAYOUTS == sim.CONSTRAINT_LAYOUTS
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^unknown constraint layout 'straight'; valid layouts are 'offset', 'inline'$"):
        sim.constraint_layout("straight")


def test_a_recording_of_the_inline_layout_keeps_it():
    # A scene JSON as recordings before issue 14 stored it (every field, the constraints inline).
    old = sim.SceneParams().to_dict()
    old["constraints"] = [{"x": 0.0, "y": -0.25, "yaw": 0.0}, {"x": 0.0, "y": 0.25, "yaw": 0.0}]
    scene = sim.SceneParams.from_dict(json.loads(json.dumps(old)))
    assert scene == sim.SceneParams(constraints=sim.constraint_layout("inline"))
    s = sim.Simulator(scene)
    assert s.constraint_pose(1, "world")[:2] == pytest.approx([0.0, 0.25], abs=1e-12)


def test_unknown_field_lists_the_valid_ones():
    with pytest.raises(dlomimic.ParameterError, match=r"^unknown SceneParams field 'tube_len'; valid fields are timestep, "):
        sim.SceneParams(tube_len=1.0)
    with pytest.raises(dlomimic.ParameterError, match=r"^unknown TubeMarker field 'arc'; valid fields are arc_length, color_a, color_b$"):
        sim.SceneParams(markers=[{"arc": 0.3}])


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("tube_segments", 19, "SceneParams.tube_segments must be in [20, 200], got 19"),
        ("tube_mass", -1.0, "SceneParams.tube_mass must be > 0 kg, got -1"),
        ("timestep", 0.0, "SceneParams.timestep must be in (0, 0.01] s, got 0"),
        ("camera_fovy", 180.0, "SceneParams.camera_fovy must be in (1, 170) deg, got 180"),
    ],
)
def test_out_of_range_parameters_name_the_field(field, value, message):
    p = sim.SceneParams(**{field: value})
    with pytest.raises(dlomimic.ParameterError) as err:
        sim.generate_mjcf(p)
    assert str(err.value) == message
    with pytest.raises(dlomimic.ParameterError):
        sim.Simulator(p)


def test_mjcf_uses_the_naming_conventions():
    xml = sim.generate_mjcf()
    for name in ["left/joint1", "right/joint7", "left/finger_a", "right/finger_b", "left/gripper",
                 "left/ee", "left/ft", "left/ft_force", "right/ft_torque", 'camera name="head"',
                 "tube/seg0", "tube/seg24", "tube/marker0_a", "tube/marker2_b", "testbed/table",
                 "testbed/c1_wall_a", "testbed/c2_wall_b", 'body name="base"']:
        assert name in xml, name


def test_camera_intrinsics_from_fovy():
    k = sim.camera_intrinsics(640, 480, 43.0)
    assert k.fy == pytest.approx(240.0 / math.tan(math.radians(21.5)), rel=1e-12)
    assert k.fx == k.fy and (k.cx, k.cy) == (319.5, 239.5)  # pixel centres at integers


def test_cli_scene_json_prints_the_built_facts():
    out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "scene", "--json"], check=True,
                         capture_output=True, text=True).stdout
    facts = json.loads(out)
    assert facts["timestep"] == 0.001
    assert facts["tube"]["mass"] == pytest.approx(1.25, abs=1e-12)
    assert facts["tube"]["segments"] >= 20
    assert [c["wall_gap"] for c in facts["constraints"]] == pytest.approx([0.05, 0.05], abs=1e-12)
    assert facts["arms"] == {"left": {"dof": 7}, "right": {"dof": 7}}
    assert facts["camera"]["width"] == 640 and facts["camera"]["height"] == 480
    assert facts["tube"]["marker_arc_lengths"] == pytest.approx([m.arc_length for m in sim.SceneParams().markers])


def test_cli_scene_layout_option():
    def c2_world(*options):
        out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "scene", "--json", *options], check=True,
                             capture_output=True, text=True).stdout
        return json.loads(out)["constraints"][1]["pose_world"][:2]

    assert c2_world() == pytest.approx([-0.10, 0.25], abs=1e-12)
    assert c2_world("--layout", "inline") == pytest.approx([0.0, 0.25], abs=1e-12)
    assert c2_world("--layout", "offset") == pytest.approx([-0.10, 0.25], abs=1e-12)


def test_cli_scene_xml_prints_the_mjcf():
    out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "scene", "--xml", "--set", "tube_segments=24"],
                         check=True, capture_output=True, text=True).stdout
    assert out.strip() == sim.generate_mjcf(sim.SceneParams(tube_segments=24)).strip()


def test_the_field_table_drives_keywords_dict_and_docs():
    """SceneParams' scalar fields come from one C++ table: every field is a keyword, a to_dict key
    (in table order, then the two lists) and a row of docs/scene_params.md, which is current."""
    from pathlib import Path

    from dlomimic.simulation.scene import fields_markdown

    fields = sim.SceneParams.fields()
    names = [f["name"] for f in fields]
    assert list(sim.SceneParams().to_dict()) == names + ["markers", "constraints"]
    assert {f["name"]: f["default"] for f in fields} == {k: v for k, v in sim.SceneParams().to_dict().items()
                                                         if k in names}
    assert {f["type"] for f in fields} == {"float", "int"}
    assert fields[names.index("tube_segments")]["type"] == "int" and fields[0]["unit"] == "s"
    changed = sim.SceneParams(**{f["name"]: f["default"] + 1 for f in fields if f["name"] == "tube_segments"})
    assert changed.tube_segments == 26
    assert "[kg]" in type(sim.SceneParams()).tube_mass.__doc__
    docs = Path(__file__).parents[2] / "docs" / "scene_params.md"
    assert docs.read_text() == fields_markdown(), "regenerate docs/scene_params.md (see fields_markdown)"
