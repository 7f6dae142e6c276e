"""The tube-axis fit (SciPy): a cylinder of known radius fitted to the surface points of a marker
and, optionally, of the bare tube beside it, and the covariance of its direction.

The fit is an M-estimator (least squares with the soft-L1 loss, re-gated at 3 robust sigmas); see
`dlomimic.perception.detection` for why not RANSAC.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

__all__ = ["fit_cylinder", "axis_covariance", "direction_uncertainty", "refine_with_tube", "start_behind", "unit"]


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def normal_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e1 = unit(np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0]))
    return e1, np.cross(direction, e1)


def cylinder_residuals(points, radius, point, direction, e1, e2, x):
    """Distances of the points from the axis (point + x2 e1 + x3 e2, unit(direction + x0 e1 + x1 e2))
    minus their radius."""
    d = unit(direction + x[0] * e1 + x[1] * e2)
    rel = points - (point + x[2] * e1 + x[3] * e2)
    return np.linalg.norm(rel - np.outer(rel @ d, d), axis=1) - radius


def fit_cylinder(points, direction, point, radius, f_scale):
    """Robust fit of an axis (point, direction) such that the points lie at ``radius`` (scalar or
    (N,)) from it; ``f_scale`` [m] is the residual beyond which a point counts as an outlier.

    The estimator is an M-estimator: least squares with the soft-L1 (pseudo-Huber) loss
    rho(z) = 2 (sqrt(1 + z) - 1), z = (r / f_scale)^2, quadratic for residuals below f_scale
    and linear beyond, so that the few gross outliers (mixed edge pixels, a finger or the table
    next to the tube, a misregistered depth) weigh like their distance, not its square."""
    # Parametrise the direction by two angles around the initial one and the point by two offsets
    # in the plane normal to it, so that the problem has exactly 4 unknowns.
    e1, e2 = normal_basis(direction)

    def residuals(x):
        return cylinder_residuals(points, radius, point, direction, e1, e2, x)

    result = least_squares(residuals, np.zeros(4), loss="soft_l1", f_scale=f_scale)
    d = unit(direction + result.x[0] * e1 + result.x[1] * e2)
    p = point + result.x[2] * e1 + result.x[3] * e2
    return p, d, float(np.sqrt(np.mean(residuals(result.x) ** 2)))


def axis_covariance(points, radius, point, direction, f_scale) -> np.ndarray:
    """(4, 4) covariance of (two direction angles [rad], two offsets [m]) of the axis (point,
    direction) fitted to the points with the soft-L1 loss: sigma^2 (J^T W J)^-1, W the loss's IRLS
    weights 1 / sqrt(1 + (r / f_scale)^2), sigma^2 the weighted residual variance."""
    e1, e2 = normal_basis(direction)
    r0 = cylinder_residuals(points, radius, point, direction, e1, e2, np.zeros(4))
    step = 1e-6
    jacobian = np.empty((len(points), 4))
    for i in range(4):
        dx = np.zeros(4)
        dx[i] = step
        jacobian[:, i] = (cylinder_residuals(points, radius, point, direction, e1, e2, dx)
                          - cylinder_residuals(points, radius, point, direction, e1, e2, -dx)) / (2 * step)
    weights = 1.0 / np.sqrt(1.0 + (r0 / f_scale) ** 2)
    sigma2 = float(np.sum(weights * r0 ** 2) / max(np.sum(weights) - 4.0, 1.0))
    normal = (jacobian * weights[:, None]).T @ jacobian
    try:
        return sigma2 * np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        return np.full((4, 4), np.inf)


def direction_uncertainty(covariance: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, float]:
    """(3, 3) covariance of the unit axis vector and its largest 1-sigma angle [deg]."""
    if not np.all(np.isfinite(covariance)):
        return np.full((3, 3), np.inf), float("inf")
    e1, e2 = normal_basis(direction)
    basis = np.stack([e1, e2], axis=1)
    angles = covariance[:2, :2]
    largest = float(np.max(np.linalg.eigvalsh(0.5 * (angles + angles.T))))
    return basis @ angles @ basis.T, float(np.degrees(np.sqrt(max(largest, 0.0))))


def refine_with_tube(points, radius, around, axis_point, axis, residual_rms, tube_radius, tube_window,
                      min_pixels, f_scale):
    """The marker axis refined with the bare tube's surface points `around` (coarse-to-fine gates).
    Returns axis_point, axis, residual_rms, the tube points used, and the points, radii and f_scale
    of the last fit (for its covariance)."""
    # Coarse to fine: the marker-only axis is a few degrees off under depth noise (its 30 mm
    # are a short baseline), i.e. several mm off at the ends of the window. A tight gate around
    # it would keep only the tube points that agree with that wrong axis (a selection bias that
    # anchors the refit to the initial error), so the first gate is wide (half the tube radius),
    # and each refit re-gates around the new axis at 3 robust sigmas (MAD) of its own residuals
    # (the depth noise), never tighter than 10 % nor wider than 50 % of the radius.
    fitted, radii, tube = points, radius, around[:0]
    tolerance = 0.5 * tube_radius
    for _ in range(3):
        rel = around - axis_point
        along = rel @ axis
        residual = np.linalg.norm(rel - np.outer(along, axis), axis=1) - tube_radius
        selected = (np.abs(along) < tube_window) & (np.abs(residual) < tolerance)
        if selected.sum() < min_pixels:
            break
        tube = around[selected]
        sigma = 1.4826 * np.median(np.abs(residual[selected] - np.median(residual[selected])))
        fitted = np.vstack([points, tube])
        radii = np.concatenate([np.full(len(points), radius), np.full(len(tube), tube_radius)])
        f_scale = max(sigma, 0.05 * tube_radius)
        axis_point, axis, residual_rms = fit_cylinder(fitted, axis, axis_point, radii, f_scale)
        tolerance = float(np.clip(3.0 * sigma, 0.1 * tube_radius, 0.5 * tube_radius))
    return axis_point, axis, residual_rms, tube, fitted, radii, f_scale


def start_behind(points: np.ndarray, direction: np.ndarray, camera_position: np.ndarray, radius: float):
    """A start point for the axis: the visible surface's centroid is in front of the axis (towards
    the camera) by about 2 r / pi."""
    towards_camera = camera_position - points.mean(axis=0)
    towards_camera -= (towards_camera @ direction) * direction
    return points.mean(axis=0) - unit(towards_camera) * (2.0 / np.pi) * radius

