"""Two-coloured ring marker detection in an RGB-D frame (OpenCV), for the vision-guided grasp.

A ring marker is two coloured rings side by side around the tube: colour ``a`` on the half towards
arc length 0 and colour ``b`` on the half towards increasing arc length. The detector

1. segments each colour in HSV (hue window around the marker colour's hue, a saturation floor and a
   value floor, so that shading, which mostly changes the value, keeps the hue), removes speckle
   with a morphological opening and a one-pixel erosion (edge pixels mix colour and background
   depth), and takes the connected components of each colour;
2. back-projects every pixel of a component pair with its depth into the target frame (the world by
   default, or the robot base frame when the caller gives the camera pose in that frame);
3. fits the marker axis: the SVD line fit of the points of both halves gives the initial direction
   (the vector between the two halves' centroids when the SVD is ill-conditioned, i.e. the visible
   marker is about as wide as long); the camera only sees the surface, whose centroid lies about
   ``2 r / pi`` in front of the axis, so the line is then refined as a cylinder of the known marker
   radius ``r`` (robust least squares on the distance of every point to the axis); with
   ``tube_radius`` given, the bare tube's surface points next to the marker (a longer straight
   baseline than the 30 mm marker) join that fit at their own radius. Those are the unsaturated
   pixels (the tube is white; every marker colour is saturated, and the table is too, so its
   points next to the tube, a few mm beyond its surface, cannot pull the axis down towards it),
   gated in 3D coarse to fine: a wide first gate (the marker-only axis is a few degrees off under
   depth noise), then 3 robust sigmas of the refit's own residuals (a tight gate around a wrong
   first axis keeps only the points that agree with it and anchors the refit to its error);
4. the position is the point of the axis between the two halves (the mid-point of the two halves'
   projections on the axis), the sign of the axis makes it point from colour a to colour b;
5. the axis covariance: the weighted Gauss-Newton approximation sigma^2 (J^T W J)^-1 of the last
   fit, reported as the 1-sigma angle ``axis_sigma_deg`` (the figure that says when to look again).

The fit is an M-estimator (least squares with the soft-L1 loss, re-gated at 3 robust sigmas), not
RANSAC: the outliers here are few and structured (mixed edge pixels, a finger or the table beside
the tube, a misregistered depth edge), the start from the marker is within a few degrees, so a
local robust fit converges to the same axis as a consensus search would, from all the inliers at
once, without the random minimal samples (5 points for a cylinder) RANSAC would draw and refit.
Pixels without a depth reading (0 or NaN: a sensor's holes) are left out.

With ``marker_width`` given, a marker of which only one half is in view (the other behind a hand,
say) is located from that half: the axis from the bare tube on its visible side, the position
half a marker width inwards of the half's outer edge. Otherwise, a marker with fewer than
``min_pixels`` pixels in either colour raises :class:`MarkerNotFound` naming the marker and the
pixel counts: a grasp never proceeds on a guess.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import cv2
import numpy as np

from .. import so3
from ..so3 import pose_matrix
from .axis_fit import axis_covariance, direction_uncertainty, fit_cylinder, refine_with_tube, start_behind, unit
from .camera import MarkerNotFound

__all__ = [
    "MarkerNotFound",
    "MarkerDetection",
    "color_mask",
    "detect_marker",
    "pose_in_frame",
]


@dataclass(frozen=True)
class MarkerDetection:
    """A detected ring marker, in the frame of the camera pose given to :func:`detect_marker`."""

    name: str  #: marker name given by the caller
    position: np.ndarray  #: (3,) point on the tube axis between the two halves [m]
    axis: np.ndarray  #: (3,) unit tube axis, pointing from colour a to colour b (increasing arc length)
    pixels_a: int  #: pixels of colour a used [-]
    pixels_b: int  #: pixels of colour b used [-]
    residual_rms: float  #: RMS distance of the points from the fitted cylinder surface [m]
    quality: float  #: in [0, 1]: pixel balance min/max of the halves times (1 - residual_rms / radius)
    #: 1-sigma angular uncertainty of `axis` [deg]: the largest of the two standard deviations of
    #: the direction in the Gauss-Newton covariance of the robust cylinder fit (see `axis_covariance`)
    axis_sigma_deg: float = float("nan")
    #: (3, 3) covariance of the unit axis vector [rad^2] (rank 2: normal to the axis), from the
    #: weighted Gauss-Newton approximation sigma^2 (J^T W J)^-1 at the solution, sigma^2 the
    #: weighted residual variance: a figure that says when to look again
    axis_covariance: Optional[np.ndarray] = None
    halves: str = "ab"  #: the halves seen: "ab" both, "a" or "b" one (the other hidden)
    tube_points: int = 0  #: bare-tube surface points that joined the axis fit


def pose_in_frame(pose: Sequence[float], frame_pose: Sequence[float]) -> np.ndarray:
    """``pose`` (7,) given in the world, expressed in the frame whose world pose is ``frame_pose``
    (7,): ``frame^-1 * pose``. E.g. the camera pose in the robot base frame from both world poses."""
    relative = np.linalg.inv(pose_matrix(frame_pose)) @ pose_matrix(pose)
    q = so3.from_matrix(relative[:3, :3])
    return np.concatenate([relative[:3, 3], q if q[0] >= 0 else -q])


def _hsv_of(color: Sequence[float]) -> np.ndarray:
    rgb = np.asarray(color, dtype=float)[:3]
    if rgb.shape != (3,) or np.any(rgb < 0) or np.any(rgb > 1):
        raise ValueError(f"a marker colour is RGB(A) in [0, 1], got {list(np.asarray(color))}")
    pixel = np.round(rgb * 255).astype(np.uint8).reshape(1, 1, 3)
    return cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0].astype(int)


def color_mask(
    rgb: np.ndarray,
    color: Sequence[float],
    hue_tolerance: int = 7,
    min_saturation: int = 80,
    min_value: int = 40,
) -> np.ndarray:
    """Boolean (H, W) mask of the pixels of ``rgb`` (H, W, 3) uint8 that have the hue of ``color``.

    ``color`` is the marker's RGB(A) in [0, 1] (as in the MJCF). Hue is OpenCV's (0..179, so
    ``hue_tolerance`` is in units of 2 degrees), saturation and value are in 0..255; the saturation
    floor is ``min(min_saturation, 0.6 * the colour's own saturation)``.
    """
    target = _hsv_of(color)
    if target[1] < 60:
        raise ValueError(
            f"marker colour {list(np.asarray(color)[:3])} is too unsaturated to segment by hue "
            f"(saturation {target[1]}/255)"
        )
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV).astype(np.int16)
    hue_distance = np.abs(hsv[..., 0] - target[0])
    hue_distance = np.minimum(hue_distance, 180 - hue_distance)  # hue is circular
    saturation_floor = min(min_saturation, int(0.6 * target[1]))
    return (hue_distance <= hue_tolerance) & (hsv[..., 1] >= saturation_floor) & (hsv[..., 2] >= min_value)


def _components(mask: np.ndarray, min_pixels: int, erode: bool = True) -> list[np.ndarray]:
    kernel = np.ones((3, 3), np.uint8)
    cleaned = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, kernel)
    if erode:
        cleaned = cv2.erode(cleaned, kernel)
    count, labels = cv2.connectedComponents(cleaned, connectivity=8)
    out = []
    for label in range(1, count):
        rows, cols = np.nonzero(labels == label)
        if rows.size >= min_pixels:
            out.append(np.stack([cols, rows], axis=1))  # (N, 2) pixel (u, v)
    return out


def _points(frame, pixels: np.ndarray, transform: np.ndarray, optical_frame: str = "opengl") -> np.ndarray:
    """(N, 3) points in the target frame of the pixels (N, 2) [u, v] that have a depth reading
    (pixels whose depth is 0 or not finite, a sensor's holes, are left out)."""
    fx, fy, cx, cy = (frame.intrinsics.fx, frame.intrinsics.fy, frame.intrinsics.cx, frame.intrinsics.cy)
    depth = np.asarray(frame.depth)[pixels[:, 1], pixels[:, 0]].astype(float)
    valid = np.isfinite(depth) & (depth > 0.0)
    if not valid.all():
        pixels, depth = pixels[valid], depth[valid]
    if optical_frame == "opencv":  # x right, y down, looking along +z (ROS / OpenCV drivers)
        camera_points = np.stack(
            [(pixels[:, 0] - cx) / fx * depth, (pixels[:, 1] - cy) / fy * depth, depth], axis=1
        )
    else:  # MuJoCo / OpenGL camera: x right, y up, looking along -z; depth along the optical axis
        camera_points = np.stack(
            [(pixels[:, 0] - cx) / fx * depth, -(pixels[:, 1] - cy) / fy * depth, -depth], axis=1
        )
    return camera_points @ transform[:3, :3].T + transform[:3, 3]


def _reject_depth_outliers(points: np.ndarray, camera_position: np.ndarray, radius: float) -> np.ndarray:
    if len(points) == 0:
        return points
    distance = np.linalg.norm(points - camera_position, axis=1)
    return points[np.abs(distance - np.median(distance)) <= 3.0 * radius]


def _tube_candidates(frame, rgb, masks, window_pixels, margin, transform, optical_frame, tube_max_saturation):
    """Points of the unsaturated, non-marker pixels (bare-tube candidates) within `margin` px of the
    bounding box of `window_pixels` (N, 2)."""
    (u0, v0), (u1, v1) = window_pixels.min(axis=0), window_pixels.max(axis=0)
    height, width = np.asarray(frame.depth).shape
    us, vs = np.meshgrid(np.arange(max(0, u0 - margin), min(width, u1 + margin + 1)),
                         np.arange(max(0, v0 - margin), min(height, v1 + margin + 1)))
    window = np.stack([us.ravel(), vs.ravel()], axis=1)
    marker_pixel = masks[window[:, 1], window[:, 0]]
    if tube_max_saturation is not None:
        saturation = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)[..., 1]
        marker_pixel |= saturation[window[:, 1], window[:, 0]] > tube_max_saturation
    return _points(frame, window[~marker_pixel], transform, optical_frame)



def detect_marker(
    frame,
    color_a: Sequence[float],
    color_b: Sequence[float],
    radius: float,
    *,
    name: str = "marker",
    camera_pose: Optional[Sequence[float]] = None,
    near: Optional[Sequence[float]] = None,
    min_pixels: int = 30,
    hue_tolerance: int = 7,
    tube_radius: Optional[float] = None,
    tube_window: float = 0.08,
    tube_max_saturation: Optional[int] = 60,
    optical_frame: str = "opengl",
    marker_width: Optional[float] = None,
    tube_refinement: bool = True,
    max_distance: Optional[float] = None,
) -> MarkerDetection:
    """Detects a two-coloured ring marker in an RGB-D ``frame``.

    frame: an RGB-D frame as returned by ``render_rgbd`` (``rgb`` (H, W, 3) uint8, ``depth`` (H, W)
        metres along the optical axis, 0 or NaN where there is no reading, ``intrinsics`` with fx,
        fy, cx, cy [px], ``camera_pose`` (7,)).
    color_a, color_b: the marker's RGB(A) in [0, 1]; a is the half towards arc length 0.
    radius: the marker's outer radius [m] (the visible surface is fitted as a cylinder of it).
    camera_pose: the camera pose ``(7,)`` in the frame the result should be in (e.g. the robot base
        frame); default: ``frame.camera_pose`` (the world frame).
    near: optional (3,) point in that frame; when several marker-coloured pairs are visible, the one
        closest to it is taken (default: the pair with the most pixels).
    min_pixels: fewer pixels of either colour raise :class:`MarkerNotFound`.
    tube_radius: the tube's radius [m]; when given, the tube surface within ``tube_window`` [m] of
        the marker along its axis refines the axis direction (recommended: the marker alone is short).
    tube_max_saturation: HSV saturation (0..255) above which a pixel is not bare tube (the tube is
        white/grey; marker colours need >= 60, see :func:`color_mask`); None: no colour test.
    optical_frame: the convention of the camera pose: "opengl" (x right, y up, looking along -z:
        MuJoCo's cameras, ``render_rgbd``, the default) or "opencv" (x right, y down, z forward).
    marker_width: the marker's axial length [m] (both halves; ``SceneParams.marker_width``). When
        given (with ``tube_radius``), a marker of which only one half is in view (the other hidden
        by a finger, an arm or a wall) is still located when that half has ``min_pixels`` pixels:
        the axis from the bare tube on the visible side, the position half a marker width inwards
        of the half's outer edge (the edge next to the visible bare tube), ``halves`` "a" or "b".
    tube_refinement: False: the axis of a marker seen whole comes from its own points alone even
        when ``tube_radius`` is given (which then serves the one-half detection only).
    max_distance: with ``near``, candidates farther than this from it [m] are not this marker (e.g.
        another marker of the same colours elsewhere on the tube); None: no limit.
    """
    if optical_frame not in ("opengl", "opencv"):
        raise ValueError(f"optical_frame must be 'opengl' or 'opencv', got {optical_frame!r}")
    if not radius > 0:
        raise ValueError(f"marker radius must be > 0 m, got {radius}")
    if marker_width is not None and not (np.isfinite(marker_width) and marker_width > 0):
        raise ValueError(f"marker_width must be finite and > 0 m, got {marker_width!r}")
    if max_distance is not None and (near is None or not (np.isfinite(max_distance) and max_distance > 0)):
        raise ValueError(f"max_distance must be finite and > 0 m, and needs near; got {max_distance!r}")
    if marker_width is not None and tube_radius is None:
        raise ValueError("marker_width (one-half detection) needs tube_radius: the axis of a half-hidden "
                         "marker comes from the bare tube beside it")
    transform = pose_matrix(frame.camera_pose if camera_pose is None else camera_pose)
    rgb = np.asarray(frame.rgb)
    mask_a = color_mask(rgb, color_a, hue_tolerance)
    mask_b = color_mask(rgb, color_b, hue_tolerance)
    camera_position = transform[:3, 3]

    def clouds_of(blobs):
        clouds = [_reject_depth_outliers(_points(frame, b, transform, optical_frame), camera_position, radius)
                  for b in blobs]
        keep = [i for i, c in enumerate(clouds) if len(c) >= 3]  # blobs seen (almost) only through holes
        return [blobs[i] for i in keep], [clouds[i] for i in keep]

    def paired(erode):
        blobs_a, clouds_a = clouds_of(_components(mask_a, min_pixels, erode))
        blobs_b, clouds_b = clouds_of(_components(mask_b, min_pixels, erode))
        # Pair the halves: adjacent rings have centroids a few radii apart at most.
        pairs = []
        for ia, pa in enumerate(clouds_a):
            for ib, pb in enumerate(clouds_b):
                gap = np.linalg.norm(pa.mean(axis=0) - pb.mean(axis=0))
                if gap < 6.0 * radius and (max_distance is None or np.linalg.norm(
                        np.vstack([pa, pb]).mean(axis=0) - near) <= max_distance):
                    pairs.append((ia, ib))
        return blobs_a, clouds_a, blobs_b, clouds_b, pairs

    near = None if near is None else np.asarray(near, dtype=float)
    blobs_a, clouds_a, blobs_b, clouds_b, pairs = paired(erode=True)
    if not pairs and marker_width is not None:
        # A marker seen small (far away, or mostly hidden) loses a third of its pixels or more to
        # the one-pixel erosion: pair the halves as segmented before the one-half detection.
        blobs_a, clouds_a, blobs_b, clouds_b, pairs = paired(erode=False)
    if not pairs:
        message = (f"marker '{name}' not visible: {int(mask_a.sum())} pixels of colour a and {int(mask_b.sum())} "
                   f"pixels of colour b, no adjacent pair of blobs with at least {min_pixels} pixels each"
                   + ("" if max_distance is None else f" within {max_distance:.2f} m of the expected position"))
        if marker_width is None:
            raise MarkerNotFound(message)
        return _detect_half(frame, rgb, mask_a, mask_b, radius, name, near, min_pixels, tube_radius, tube_window,
                            tube_max_saturation, optical_frame, marker_width, transform, message, max_distance)
    if near is not None:
        key = lambda p: np.linalg.norm(np.vstack([clouds_a[p[0]], clouds_b[p[1]]]).mean(axis=0) - near)
    else:
        key = lambda p: -(len(clouds_a[p[0]]) + len(clouds_b[p[1]]))
    ia, ib = min(pairs, key=key)
    points_a, points_b = clouds_a[ia], clouds_b[ib]
    points = np.vstack([points_a, points_b])

    centroid_a, centroid_b = points_a.mean(axis=0), points_b.mean(axis=0)
    a_to_b = unit(centroid_b - centroid_a)
    centred = points - points.mean(axis=0)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    refine = tube_radius is not None and tube_refinement
    if refine:
        # Of the principal directions, the one along the halves' centroids: depth outliers (a
        # misregistered depth image gives the ring's silhouette the table's depth behind it) can
        # spread the points along the line of sight more than along the 30 mm marker, and a fit
        # started across the tube does not come back.
        direction = vt[int(np.argmax(np.abs(vt @ a_to_b)))]
    else:
        direction = vt[0] if singular[0] > 1.5 * singular[1] else a_to_b
    direction = direction if direction @ a_to_b >= 0 else -direction
    start = start_behind(points, direction, camera_position, radius)
    f_scale = 0.3 * radius
    axis_point, axis, residual_rms = fit_cylinder(points, direction, start, radius, f_scale)
    fitted, radii, tube = points, radius, points[:0]
    if refine:
        # The marker is short (about as long as wide); the bare tube next to it continues the same
        # axis over a longer baseline. Its surface points (within tube_window of the marker along the
        # axis, at tube_radius from it) join the fit for a better direction. Only unsaturated pixels
        # count as tube: the table is saturated (orange-brown), and its points in front of the tube,
        # 3-10 mm beyond the surface, blur into any gate wide enough for 2 mm depth noise; they pulled
        # the axis 1-3 mm towards the camera and the table.
        pixels = np.vstack([blobs_a[ia], blobs_b[ib]])
        (u0, v0), (u1, v1) = pixels.min(axis=0), pixels.max(axis=0)
        around = _tube_candidates(frame, rgb, mask_a | mask_b, pixels, 2 * max(u1 - u0, v1 - v0), transform,
                                  optical_frame, tube_max_saturation)
        axis_point, axis, _, tube, fitted, radii, f_scale = refine_with_tube(
            points, radius, around, axis_point, axis, residual_rms, tube_radius, tube_window, min_pixels, f_scale)
    if axis @ a_to_b < 0:
        axis = -axis
    # Position: between the two halves along the axis.
    s_a = np.median((points_a - axis_point) @ axis)
    s_b = np.median((points_b - axis_point) @ axis)
    position = axis_point + 0.5 * (s_a + s_b) * axis
    balance = min(len(points_a), len(points_b)) / max(len(points_a), len(points_b))
    quality = float(balance * max(0.0, 1.0 - residual_rms / radius))
    covariance, sigma_deg = direction_uncertainty(axis_covariance(fitted, radii, axis_point, axis, f_scale), axis)
    return MarkerDetection(
        name=name,
        position=position,
        axis=axis,
        pixels_a=len(points_a),
        pixels_b=len(points_b),
        residual_rms=residual_rms,
        quality=quality,
        axis_sigma_deg=sigma_deg,
        axis_covariance=covariance,
        halves="ab",
        tube_points=len(tube),
    )


def _detect_half(frame, rgb, mask_a, mask_b, radius, name, near, min_pixels, tube_radius, tube_window,
                 tube_max_saturation, optical_frame, marker_width, transform, message,
                 max_distance=None) -> MarkerDetection:
    """One half of the marker in view (the other hidden): its visible part, not eroded (a half
    hidden but for a sliver a few pixels wide would vanish in the one-pixel erosion), the axis
    from the bare tube next to it, the position from the half's outer edge."""
    camera_position = transform[:3, 3]
    candidates = []
    for half, mask in (("a", mask_a), ("b", mask_b)):
        for blob in _components(mask, min_pixels, erode=False):
            cloud = _reject_depth_outliers(_points(frame, blob, transform, optical_frame), camera_position, radius)
            if len(cloud) >= min_pixels and (max_distance is None
                                             or np.linalg.norm(cloud.mean(axis=0) - near) <= max_distance):
                candidates.append((half, blob, cloud))
    if not candidates:
        raise MarkerNotFound(f"{message}, nor one half with {min_pixels}")
    if near is not None:
        half, blob, points = min(candidates, key=lambda c: np.linalg.norm(c[2].mean(axis=0) - near))
    else:
        half, blob, points = max(candidates, key=lambda c: len(c[2]))
    centroid = points.mean(axis=0)
    depth = float(np.median(np.linalg.norm(points - camera_position, axis=1)))
    margin = int(np.ceil(tube_window * frame.intrinsics.fx / depth)) + 2
    around = _tube_candidates(frame, rgb, mask_a | mask_b, blob, margin, transform, optical_frame,
                              tube_max_saturation)
    # The bare tube's surface within tube_window of the half and at about the camera's distance of it:
    # its principal direction is the first axis (the half alone is a ring a few pixels wide).
    near_half = around[(np.linalg.norm(around - centroid, axis=1) < tube_window)
                       & (np.abs(np.linalg.norm(around - camera_position, axis=1) - depth) < 2.0 * tube_radius)]
    if len(near_half) < min_pixels:
        raise MarkerNotFound(f"{message}; colour {half} alone is in view ({len(points)} pixels) but only "
                             f"{len(near_half)} bare-tube pixels beside it, too few for its axis")
    _, _, vt = np.linalg.svd(near_half - near_half.mean(axis=0), full_matrices=False)
    direction = vt[0]
    start = start_behind(points, direction, camera_position, radius)
    f_scale = 0.3 * radius
    axis_point, axis, residual_rms, tube, fitted, radii, f_scale = refine_with_tube(
        points, radius, near_half, start, direction, float("nan"), tube_radius, tube_window, min_pixels, f_scale)
    if len(tube) < min_pixels:
        raise MarkerNotFound(f"{message}; colour {half} alone is in view ({len(points)} pixels) but its axis "
                             f"does not fit the tube beside it")
    # Which side of the half the bare tube is on: its outer side (the other half, hidden, is on the
    # inner side; next to it the tube is hidden as well).
    s_half = (points - axis_point) @ axis
    s_tube = (tube - axis_point) @ axis - np.median(s_half)
    plus = int(np.sum((s_tube > 0) & (s_tube < marker_width)))
    minus = int(np.sum((s_tube < 0) & (s_tube > -marker_width)))
    if max(plus, minus) < min_pixels or min(plus, minus) > 0.25 * max(plus, minus):
        raise MarkerNotFound(f"{message}; colour {half} alone is in view ({len(points)} pixels) with bare tube "
                             f"on both sides ({minus} and {plus} pixels): which half it is is ambiguous")
    outer = -1.0 if minus > plus else 1.0  # along `axis`, the side of the visible bare tube
    edge = np.percentile(s_half, 5.0) if outer < 0 else np.percentile(s_half, 95.0)
    position = axis_point + (edge - outer * 0.5 * marker_width) * axis
    # a -> b: from the outer side of a inwards; from the inner side of b outwards.
    a_to_b = -outer * axis if half == "a" else outer * axis
    covariance, sigma_deg = direction_uncertainty(axis_covariance(fitted, radii, axis_point, axis, f_scale), axis)
    return MarkerDetection(
        name=name,
        position=position,
        axis=a_to_b,
        pixels_a=len(points) if half == "a" else 0,
        pixels_b=len(points) if half == "b" else 0,
        residual_rms=residual_rms,
        quality=float(0.5 * max(0.0, 1.0 - residual_rms / radius)),
        axis_sigma_deg=sigma_deg,
        axis_covariance=covariance,
        halves=half,
        tube_points=len(tube),
    )
