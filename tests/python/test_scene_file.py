"""Bring your own scene (docs/scene_names.md): `Simulator.from_mjcf_path` resolves <include> and
meshes relative to the file, checks every name the simulator needs at load (one error listing all
missing names), and a model written here, with another arm geometry, runs a grasp through
`run_plan`."""
import re
import struct

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic import RunReason
from dlomimic.simulation import simulator as sim
from dlomimic.perception import OracleLocator

# Another arm: the upper arm 3 cm longer, the forearm 2 cm shorter than the LWR-like default.
UPPER_ARM, FOREARM = 0.23, 0.17


def write_cube_stl(path, half=0.03):
    """A binary STL cube (12 triangles) of half-size `half` [m]."""
    v = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for a, b, c in faces:
            f.write(struct.pack("<12fH", 0, 0, 0, *v[a], *v[b], *v[c], 0))


def write_scene(directory, params, drop=()):
    """The generated scene with another arm geometry, split into a main file that <include>s the
    arms' parts and uses a mesh from meshes/ on each upper arm. Names in `drop` are renamed away."""
    xml = sim.generate_mjcf(params)
    for arm in ("left", "right"):
        xml = re.sub(rf'(<body name="{arm}/link4" pos="0 0 )[0-9.e-]+(")', rf"\g<1>{UPPER_ARM}\2", xml)
        xml = re.sub(rf'(<body name="{arm}/link5" pos="0 0 )[0-9.e-]+(")', rf"\g<1>{FOREARM}\2", xml)
        xml = xml.replace(f'<body name="{arm}/link4" pos="0 0 {UPPER_ARM}">',
                          f'<body name="{arm}/link4" pos="0 0 {UPPER_ARM}">\n<geom type="mesh" mesh="cover" '
                          'contype="0" conaffinity="0" mass="0" rgba="0.2 0.2 0.8 1"/>', 1)
    for name in drop:
        xml = xml.replace(f'name="{name}"', f'name="{name}_renamed"')
    (directory / "meshes").mkdir()
    write_cube_stl(directory / "meshes" / "cover.stl")
    (directory / "parts").mkdir()
    (directory / "parts" / "assets.xml").write_text('<mujoco><asset><mesh name="cover" file="meshes/cover.stl"/>'
                                                    "</asset></mujoco>")
    xml = xml.replace("<worldbody>", '<include file="parts/assets.xml"/>\n<worldbody>', 1)
    path = directory / "scene.xml"
    path.write_text(xml)
    return path


def test_a_scene_file_with_includes_meshes_and_another_arm_runs_a_grasp(tmp_path):
    params = sim.SceneParams()
    path = write_scene(tmp_path, params)
    simulator = sim.Simulator.from_mjcf_path(str(path), params)
    default = sim.Simulator(params)
    default.reset()
    simulator.reset()
    # The other geometry is in effect: the same home posture puts the hands elsewhere.
    assert np.linalg.norm(simulator.ee_pose("left")[:3] - default.ee_pose("left")[:3]) > 0.005
    # A grasp of the middle marker and a 6 cm haptic lift, with the true marker pose.
    plan = sim.grasp_and_lift_plan(simulator)
    arc = plan.steps[0].left.arc_length
    record = tmp_path / "grasp.h5"
    result = dlomimic.run_plan(plan, sim.SimRobot(simulator), OracleLocator(simulator),
                               options=dlomimic.SessionOptions(record=record, timeout=30.0), scene=simulator.params)
    assert result.reason == RunReason.done, result.message
    demo = dlomimic.Demonstration.load(record)
    with h5py.File(record) as f:
        step = f["execution/step"][:]
    held = demo.arm("left").grasp_point[step == 1]
    # Held at the marker during the lift (within one tube segment), and lifted (less than the 6 cm
    # of the reference: the admittance lags it and sags under the tube's weight, eq. 1).
    assert np.all(np.abs(held - arc) < params.tube_length / params.tube_segments)
    z = demo.arm("left").pose[step == 1, 2]
    assert z[-1] - z[0] > 0.01


def test_missing_names_are_listed_in_one_error(tmp_path):
    params = sim.SceneParams()
    path = write_scene(tmp_path, params, drop=("right/ft_torque", "head", "tube/marker1_b"))
    with pytest.raises(dlomimic.ParameterError) as error:
        sim.Simulator.from_mjcf_path(str(path), params)
    assert str(error.value) == (
        f"'{path}' lacks 3 of the names the simulator needs (docs/scene_names.md): "
        "sensor:right/ft_torque, geom:tube/marker1_b, camera:head")
    names = sim.Simulator.required_names(params)
    assert len(names) == 2 * 23 + 1 + params.tube_segments + 2 * len(params.markers) + 1 + 3 * len(params.constraints) + 1
    with pytest.raises(dlomimic.ParameterError, match="Simulator.from_mjcf_path: cannot read '/nonexistent.xml'"):
        sim.Simulator.from_mjcf_path("/nonexistent.xml", params)
