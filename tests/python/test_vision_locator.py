"""VisionLocator's options against the simulator's true tube centreline: the tube-refined axis
from one noisy frame, the half-hidden end markers at the arms' home pose, the axis covariance,
averaging frames, and the looks: a hidden marker is looked at again, then fails with a reason."""
import math
import re

import numpy as np
import pytest

import dlomimic
from dlomimic import RunReason
from dlomimic.simulation import simulator as sim
from dlomimic.simulation.operator import demo_scene
from dlomimic.perception import GRASP_OFFSET, MarkerNotFound, VisionLocator, true_tube_axis
from dlomimic.perception.locators import _average_depth
from dlomimic.so3 import pose_matrix

Q_DOWN = [0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0]  # fingers down


@pytest.fixture(scope="module")
def simulator():
    """The demonstration scene (markers at 0.225, 0.625, 0.715, 1.025 m) at the home pose: the head
    camera sees the two middle markers whole and one half of each end marker (the other half is
    behind a hand)."""
    s = sim.Simulator(demo_scene())
    s.reset()
    return s


def truth(simulator, arc):
    """The tube axis point and unit tangent at arc length `arc` in the base frame (the true centreline)."""
    return true_tube_axis(simulator, arc)


def spec(simulator, k):
    arc = simulator.params.markers[k].arc_length
    p, _ = truth(simulator, arc)
    return dlomimic.core.GraspSpec(grasp_pose=np.r_[p + [0.0, 0.0, GRASP_OFFSET], Q_DOWN], arc_length=arc)


def angle_deg(a, b):
    return math.degrees(math.acos(min(1.0, abs(float(np.dot(a, b))))))


def locator(simulator, camera, **options):
    return VisionLocator(camera, simulator.params.markers, tube_radius=simulator.params.tube_radius, **options)


def test_tube_axis_from_one_frame_at_2mm_within_half_a_degree(simulator):
    """The issue's target: one frame at 2 mm depth noise, the axis within 0.5 deg (max over seeds),
    the marker position within 3 mm; the marker-only axis of the same frames is several times worse."""
    errors = {"tube": [], "marker": []}
    for seed in range(6):
        camera = sim.SimCamera(simulator, depth_noise=0.002, seed=seed)
        tube = locator(simulator, camera, axis="tube")
        frame = tube.capture()
        for k in (1, 2):
            position, axis = truth(simulator, simulator.params.markers[k].arc_length)
            near = spec(simulator, k).grasp_pose[:3]
            found = tube.detect(frame, k, near)
            assert found.halves == "ab" and found.tube_points > 100
            assert np.linalg.norm(found.position - position) < 0.003
            assert found.axis @ axis > 0  # the sign: from colour a towards increasing arc length
            errors["tube"].append(angle_deg(found.axis, axis))
            errors["marker"].append(angle_deg(locator(simulator, camera, axis="marker").detect(frame, k, near).axis, axis))
    assert max(errors["tube"]) <= 0.5, errors["tube"]
    assert np.mean(errors["marker"]) > 3 * np.mean(errors["tube"]), errors


def test_axis_sigma_follows_the_spread_of_the_axis(simulator):
    """The covariance's 1-sigma angle says how far off the axis is: the marker-only fit (a 30 mm
    baseline) reports several times the sigma of the tube-refined fit, and its RMS error over
    seeds is within a factor 2 of the sigma it reports."""
    k = 1
    position, axis = truth(simulator, simulator.params.markers[k].arc_length)
    rows = {"tube": [], "marker": []}
    for seed in range(6):
        camera = sim.SimCamera(simulator, depth_noise=0.002, seed=10 + seed)
        frame = locator(simulator, camera).capture()
        for estimator in rows:
            found = locator(simulator, camera, axis=estimator).detect(frame, k, spec(simulator, k).grasp_pose[:3])
            rows[estimator].append((angle_deg(found.axis, axis), found.axis_sigma_deg))
            cov = found.axis_covariance
            assert cov.shape == (3, 3) and abs(cov @ found.axis).max() < 1e-9 * abs(cov).max()  # normal to the axis
            assert math.degrees(math.sqrt(np.linalg.eigvalsh(cov).max())) == pytest.approx(found.axis_sigma_deg)
    marker, tube = np.array(rows["marker"]), np.array(rows["tube"])
    assert marker[:, 1].mean() > 5 * tube[:, 1].mean()
    rms = math.sqrt(np.mean(marker[:, 0] ** 2))
    assert 0.5 < rms / marker[:, 1].mean() < 2.0, marker


@pytest.mark.parametrize("depth_noise", [0.0, 0.002])
def test_half_hidden_end_markers_are_found_from_their_visible_half(simulator, depth_noise):
    camera = sim.SimCamera(simulator, depth_noise=depth_noise, seed=1)
    # Without marker_width (the default) a half-hidden marker is not found, as before.
    with pytest.raises(MarkerNotFound, match=r"marker 'marker0' not visible: \d+ pixels of colour a and \d+ pixels "
                                             r"of colour b, no adjacent pair of blobs with at least 30 pixels each"):
        locator(simulator, camera).locate("left", spec(simulator, 0))
    for k, half in ((0, "a"), (3, "b")):  # markers 0 and 3 share their colours: `near` tells them apart
        found_by = locator(simulator, camera, marker_width=simulator.params.marker_width)
        found_by.locate("left", spec(simulator, k))
        found = found_by.last_detection
        position, axis = truth(simulator, simulator.params.markers[k].arc_length)
        assert found.halves == half
        assert (found.pixels_a > 0) == (half == "a") and (found.pixels_b > 0) == (half == "b")
        assert np.linalg.norm(found.position - position) < 0.003
        assert found.axis @ axis > 0 and angle_deg(found.axis, axis) < 1.0


def test_frames_average_the_depth_readings_leaving_holes_out(simulator):
    options = dict(depth_noise=0.003, hole_fraction=0.2, hole_value="nan", seed=4)
    frame = locator(simulator, sim.SimCamera(simulator, **options), frames=4).capture()
    twin = sim.SimCamera(simulator, **options)
    depths = np.stack([twin.capture()[1].astype(np.float64) for _ in range(4)])
    count = np.sum(~np.isnan(depths), axis=0)
    with np.errstate(invalid="ignore"):
        expected = np.where(count > 0, np.nansum(depths, axis=0) / np.maximum(count, 1), np.nan)
    np.testing.assert_allclose(frame.depth, expected, rtol=1e-6)
    assert np.isnan(frame.depth).mean() == pytest.approx(0.2 ** 4, abs=0.001)  # a hole in all 4
    # Zero is a hole too, and one frame passes through untouched.
    np.testing.assert_array_equal(_average_depth([np.array([[0.0, 1.0]]), np.array([[2.0, 3.0]])]), [[2.0, 2.0]])


class Occluded:
    """A Camera whose first `hidden` captures have a grey wall in front of everything."""

    def __init__(self, camera, hidden):
        self.camera, self.hidden, self.captures = camera, hidden, 0
        self.optical_frame = camera.optical_frame

    @property
    def intrinsics(self):
        return self.camera.intrinsics

    def capture(self):
        rgb, depth = self.camera.capture()
        self.captures += 1
        if self.captures <= self.hidden:
            return np.full_like(rgb, 128), np.full_like(depth, 0.5)
        return rgb, depth

    def pose(self):
        return self.camera.pose()


def test_a_hidden_marker_is_looked_at_again_then_fails_with_a_clear_reason(simulator):
    head = Occluded(sim.SimCamera(simulator), hidden=10)
    other = Occluded(sim.SimCamera(simulator), hidden=10)  # another view, hidden too
    moves = []
    vision = locator(simulator, head, looks=3, views=[other], between_looks=moves.append)
    with pytest.raises(MarkerNotFound) as error:
        vision.locate("left", spec(simulator, 1))
    assert (head.captures, other.captures, moves) == (2, 1, [1, 2])  # head, other view, head
    assert re.fullmatch(r"marker1 \(arc length 0\.625 m\) not found in 3 looks: "
                        r"look 1 \(view 0\): marker 'marker1' not visible: 0 pixels .*; "
                        r"look 2 \(view 1\): marker 'marker1' not visible: .*; "
                        r"look 3 \(view 0\): marker 'marker1' not visible: .*", str(error.value))
    assert [r["found"] for r in vision.last_looks] == [False] * 3 and vision.last_detection is None
    # Hidden for the first look only: the second look finds it.
    vision = locator(simulator, Occluded(sim.SimCamera(simulator), hidden=1), looks=2)
    pose = vision.locate("left", spec(simulator, 1))
    assert [r["found"] for r in vision.last_looks] == [False, True]
    R = pose_matrix(pose)[:3, :3]
    assert np.linalg.norm(pose[:3] + GRASP_OFFSET * R[:, 2] - truth(simulator, 0.625)[0]) < 0.003
    # An axis more uncertain than asked is a failed look too (the marker-only axis: ~1.4 deg 1-sigma).
    vision = locator(simulator, sim.SimCamera(simulator, depth_noise=0.002), looks=2, max_axis_sigma_deg=0.5,
                     axis="marker")
    with pytest.raises(MarkerNotFound, match=r"not found in 2 looks: look 1 \(view 0\): axis uncertain: 1-sigma "
                                             r"\d\.\d\d deg > 0\.5 deg; look 2"):
        vision.locate("left", spec(simulator, 1))


def test_run_plan_never_grasps_blind():
    """A session whose marker stays hidden stops at the Grasp with the locator's reason, the
    gripper never closed; hidden for one look only, the second look grasps."""
    outcomes = {}
    for hidden in (5, 1):
        simulator = sim.Simulator()
        simulator.reset()
        plan = sim.grasp_and_lift_plan(simulator)
        camera = Occluded(sim.SimCamera(simulator), hidden=hidden)
        vision = VisionLocator(camera, simulator.params.markers, tube_radius=simulator.params.tube_radius, looks=2)
        robot = sim.SimRobot(simulator, seed=0)
        outcomes[hidden] = dlomimic.run_plan(plan, robot, vision, options=dlomimic.SessionOptions(timeout=12.0),
                                             scene=simulator.params)
        if hidden == 5:
            assert robot.state("left").gripper_command == 0.0
    blind = outcomes[5]
    assert blind.reason == RunReason.marker_not_found
    assert re.fullmatch(r"left grasp at arc length 0\.625 m: marker1 \(arc length 0\.625 m\) not found in 2 looks: "
                        r"look 1 \(view 0\): .*; look 2 \(view 0\): .*", blind.message)
    assert blind.grasps == [] and blind.states_reached == 1
    assert outcomes[1].grasps and outcomes[1].grasps[0]["arc_length"] == pytest.approx(0.625)


def test_bad_options(simulator):
    camera = sim.SimCamera(simulator)
    for options, message in (({"axis": "svd"}, "axis must be one of tube, marker; got 'svd'"),
                             ({"frames": 0}, "frames must be an integer >= 1, got 0"),
                             ({"looks": 1.5}, "looks must be an integer >= 1, got 1.5"),
                             ({"marker_width": -0.03}, "marker_width must be finite and > 0 m, got -0.03"),
                             ({"max_axis_sigma_deg": 0}, "max_axis_sigma_deg must be finite and > 0 deg, got 0"),
                             ({"between_looks": 3}, "between_looks must be callable, got int"),
                             ({"views": [object()]}, r"views\[0\] must have a capture\(\) method")):
        with pytest.raises(dlomimic.ParameterError, match="VisionLocator: " + message):
            locator(simulator, camera, **options)


def test_survey_reports_which_markers_one_look_sees_and_how_well(simulator):
    near = {k: spec(simulator, k).grasp_pose[:3] for k in range(4)}
    camera = sim.SimCamera(simulator, depth_noise=0.002, seed=7)
    rows = locator(simulator, camera, axis="tube", marker_width=simulator.params.marker_width).survey(near)
    assert [(r["index"], r["found"], r["halves"]) for r in rows] == [(0, True, "a"), (1, True, "ab"),
                                                                      (2, True, "ab"), (3, True, "b")]
    for r in rows:
        position, _ = truth(simulator, r["arc_length"])
        assert np.linalg.norm(np.asarray(r["position"]) - position) < 0.003
        assert 0.0 < r["quality"] <= 1.0 and 0.0 < r["axis_sigma_deg"] < 1.0
    assert rows[1]["quality"] > rows[0]["quality"]  # one half seen: at most half the quality
    # The default locator (no marker_width) sees the middle two only, and says why not the others.
    rows = locator(simulator, camera).survey(near)
    assert [r["found"] for r in rows] == [False, True, True, False]
    assert rows[0]["reason"].startswith("marker 'marker0' not visible: ")


def test_a_marker_of_the_same_colours_elsewhere_is_not_taken_for_it(simulator):
    """Markers 0 and 3 share their colours. The overview camera (far: about 45 pixels per half)
    sees marker 0 whole and too little of marker 3: marker 3 must not be located at marker 0,
    0.8 m away along the tube, but fail; marker 0 is found (its halves paired as segmented, the
    erosion would leave too few pixels)."""
    overview = sim.SimCamera(simulator, camera="overview")
    vision = locator(simulator, overview, axis="tube", marker_width=simulator.params.marker_width)
    vision.locate("right", spec(simulator, 0))
    assert vision.last_detection.halves == "ab"
    assert np.linalg.norm(vision.last_detection.position - truth(simulator, 0.225)[0]) < 0.003
    with pytest.raises(MarkerNotFound, match=r"marker 'marker3' not visible: .* within 0\.40 m of the expected "
                                             r"position, nor one half with 30"):
        vision.locate("left", spec(simulator, 3))


def test_the_tube_fit_keeps_the_axis_under_misregistered_depth(simulator):
    """Depth 2 px off the colour image across the tube (`depth_shift`): the ring's silhouette pixels
    read the table behind it, outliers along the line of sight. The tube-refined fit keeps the axis
    within 0.5 deg (it starts from the principal direction along the halves, and the M-estimator
    weighs the outliers by their distance); the misregistration itself moves the measured surface,
    so the position is only within 8 mm."""
    errors = []
    for seed in range(3):
        camera = sim.SimCamera(simulator, depth_noise=0.002, seed=seed, depth_shift=(0, 2), hole_fraction=0.1)
        vision = locator(simulator, camera, axis="tube")
        frame = vision.capture()
        for k in (1, 2):
            position, axis = truth(simulator, simulator.params.markers[k].arc_length)
            found = vision.detect(frame, k, spec(simulator, k).grasp_pose[:3])
            errors.append(angle_deg(found.axis, axis))
            assert np.linalg.norm(found.position - position) < 0.008
    assert max(errors) <= 0.5, errors
