"""Offscreen RGB-D rendering (dlomimic.simulation.Renderer, Simulator.render_rgbd) against geometry computed
here independently: ray-plane intersections with a NumPy pinhole model built from the MJCF fovy."""
import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim

# A camera 1.2 m above a floor, pitched 25 deg, and a box whose top is 0.2 m above the floor.
TILT = np.radians(25.0)
CAMERA_POS = np.array([0.1, 0.2, 1.2])
FOVY = 50.0
MJCF = f"""<mujoco>
  <visual><global offwidth="320" offheight="240"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.8 0.8 0.8 1"/>
    <geom name="box" type="box" pos="0.25 0.6 0.1" size="0.1 0.1 0.1" rgba="1 0 0 1"/>
    <camera name="tilted" pos="{CAMERA_POS[0]} {CAMERA_POS[1]} {CAMERA_POS[2]}"
            xyaxes="1 0 0 0 {np.cos(TILT)} {np.sin(TILT)}" fovy="{FOVY}"/>
    <camera name="down" pos="0 0 2" xyaxes="1 0 0 0 1 0"/>
    <body name="base"/>  <!-- the Simulator wants a robot base body -->
  </worldbody>
</mujoco>"""


@pytest.fixture(scope="module")
def tiny():
    return sim.Simulator.from_mjcf(MJCF)


@pytest.fixture(scope="module")
def tiny_frame(tiny):
    return tiny.render_rgbd("tilted")


def rays(width, height, fovy_deg, rotation):
    """World ray directions (H, W, 3) scaled to unit optical-axis depth, pixel centres at integers."""
    f = 0.5 * height / np.tan(np.radians(fovy_deg) / 2)
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    camera = np.stack([(u - (width - 1) / 2) / f, -(v - (height - 1) / 2) / f, -np.ones_like(u, float)], axis=-1)
    return camera @ rotation.T


def test_frame_shapes_and_types(tiny_frame):
    assert tiny_frame.rgb.shape == (240, 320, 3) and tiny_frame.rgb.dtype == np.uint8
    assert tiny_frame.depth.shape == (240, 320) and tiny_frame.depth.dtype == np.float32
    k = tiny_frame.intrinsics
    f = 0.5 * 240 / np.tan(np.radians(FOVY) / 2)
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == pytest.approx((f, f, 159.5, 119.5, 320, 240))


def test_camera_pose_is_the_mjcf_camera(tiny_frame):
    x = np.array([1.0, 0.0, 0.0])
    y = np.array([0.0, np.cos(TILT), np.sin(TILT)])
    rotation = np.stack([x, y, np.cross(x, y)], axis=1)
    np.testing.assert_allclose(tiny_frame.camera_position, CAMERA_POS, atol=1e-9)
    np.testing.assert_allclose(tiny_frame.camera_rotation, rotation, atol=1e-7)
    # The (7,) pose's quaternion is the same rotation (w first): rotation about x by TILT.
    pose = tiny_frame.camera_pose
    q = pose[3:] * np.sign(pose[3])
    np.testing.assert_allclose(q, [np.cos(TILT / 2), np.sin(TILT / 2), 0, 0], atol=1e-7)


def test_floor_and_box_depth_match_ray_plane_intersections(tiny_frame):
    ray = rays(320, 240, FOVY, tiny_frame.camera_rotation)
    floor_depth = -CAMERA_POS[2] / ray[..., 2]
    on_floor = CAMERA_POS + floor_depth[..., None] * ray
    behind_box = (on_floor[..., 0] > 0.1) & (on_floor[..., 0] < 0.6) & (on_floor[..., 1] > 0.4)
    floor = ~behind_box & (np.abs(on_floor[..., :2]) < 2.5).all(axis=-1)
    assert floor.sum() > 30000
    error = np.abs(tiny_frame.depth - floor_depth)[floor]
    assert np.median(error) < 1e-3 and error.max() < 3e-3
    top_depth = (0.2 - CAMERA_POS[2]) / ray[..., 2]
    on_top = CAMERA_POS + top_depth[..., None] * ray
    top = (np.abs(on_top[..., 0] - 0.25) < 0.09) & (np.abs(on_top[..., 1] - 0.6) < 0.09)
    assert top.sum() > 200
    assert np.abs(tiny_frame.depth - top_depth)[top].max() < 3e-3
    red = tiny_frame.rgb[top]
    assert (red[:, 0] > 100).all() and (red[:, 1] < 60).all()


def test_backproject_pixels_lands_on_the_floor(tiny_frame):
    v, u = np.nonzero(np.ones((240, 320), bool))
    uv = np.stack([u, v], axis=1).astype(float)
    depth = tiny_frame.depth[v, u].astype(float)
    points = tiny_frame.backproject_pixels(uv, depth)
    ray = rays(320, 240, FOVY, tiny_frame.camera_rotation).reshape(-1, 3)
    np.testing.assert_allclose(points, CAMERA_POS + depth[:, None] * ray, atol=1e-9)
    np.testing.assert_allclose(tiny_frame.backproject(200, 100, depth[100 * 320 + 200]), points[100 * 320 + 200], atol=1e-12)
    on_floor = np.abs(points[:, 0] - 0.25) > 0.4  # away from the box and its hidden area
    assert np.abs(points[on_floor, 2]).max() < 3e-3
    with pytest.raises(dlomimic.ParameterError, match="uv has 2 rows but depth has 3 values"):
        tiny_frame.backproject_pixels(uv[:2], depth[:3])


def test_unknown_camera_lists_the_valid_ones(tiny):
    with pytest.raises(dlomimic.ParameterError) as error:
        tiny.render_rgbd("head")
    assert str(error.value) == "unknown camera 'head'; valid cameras: 'tilted', 'down'"


def test_depth_noise_is_seeded_gaussian(tiny):
    clean = tiny.render_rgbd("down").depth.copy()
    a = tiny.render_rgbd("down", depth_noise=0.003, seed=5).depth
    b = tiny.render_rgbd("down", depth_noise=0.003, seed=5).depth
    c = tiny.render_rgbd("down", depth_noise=0.003, seed=6).depth
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    noise = (a - clean).astype(float)
    assert abs(noise.mean()) < 1e-4 and noise.std() == pytest.approx(0.003, rel=0.03)
    with pytest.raises(dlomimic.ParameterError, match="sigma must be finite and >= 0 m, got -1"):
        tiny.render_rgbd("down", depth_noise=-1.0)


def test_separate_renderers_agree_and_sizes_are_checked(tiny, tiny_frame):
    first = sim.Renderer(tiny, 320, 240)
    second = sim.Renderer(tiny, 320, 240)
    np.testing.assert_array_equal(second.render(tiny, "tilted").rgb, tiny_frame.rgb)
    np.testing.assert_array_equal(first.render(tiny, "tilted").depth, tiny_frame.depth)
    del first, second
    small = sim.Renderer(tiny, 160, 120).render(tiny, "tilted")
    assert small.rgb.shape == (120, 160, 3) and small.intrinsics.cx == 79.5
    with pytest.raises(dlomimic.ParameterError, match=r"exceeds the model's offscreen buffer 320x240"):
        sim.Renderer(tiny, 640, 480)
    with pytest.raises(dlomimic.ParameterError, match="the simulator is not the one this renderer"):
        sim.Renderer(tiny, 320, 240).render(sim.Simulator.from_mjcf(MJCF), "tilted")


def test_head_camera_sees_the_table_top_at_its_height():
    """The scene's head camera: the table-top pixels back-project onto the plane z = table_height."""
    simulator = sim.Simulator()
    frame = simulator.render_rgbd("head")
    params = simulator.params
    assert frame.rgb.shape == (params.camera_height, params.camera_width, 3)
    ray = rays(params.camera_width, params.camera_height, params.camera_fovy, frame.camera_rotation)
    table_depth = (params.table_height - frame.camera_position[2]) / ray[..., 2]
    hit = frame.camera_position + table_depth[..., None] * ray
    inside = (np.abs(hit[..., 0]) < params.table_length / 2 - 0.02) & (np.abs(hit[..., 1]) < params.table_width / 2 - 0.02)
    # Pixels that see the table (and not the tube, walls or arms above it) are exactly those whose
    # depth is the table's; they must be a large part of the image, and their error tiny.
    error = np.abs(frame.depth - table_depth)
    seen = inside & (error < 0.01)
    assert seen.sum() > 0.2 * frame.depth.size
    assert np.median(error[seen]) < 1e-3
    points = frame.backproject_pixels(np.argwhere(seen)[:, ::-1].astype(float), frame.depth[seen].astype(float))
    assert np.abs(points[:, 2] - params.table_height).max() < 0.01
    # And the camera looks down at the table from above.
    assert frame.camera_rotation[2, 2] > 0.3 and frame.camera_position[2] > params.table_height + 0.5
