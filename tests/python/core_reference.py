"""NumPy re-implementation of the paper's control core (eqs. 1-4, Sec. III-A), written from the
paper independently of the C++ code, for the tests: the gains via the paper's R(e) construction
(with r_y normalised), full 3x3 matrices and np.linalg.solve, rotations via scipy."""
import numpy as np
from scipy.spatial.transform import Rotation

PAPER = dict(m=8.0, d=600.0, k=400.0, M_o=0.3, D_o=40.0, K_o=40.0)
TABLE_I = {"zero": (0.0, 0.0, 0.0), "normal": (100.0, 500.0, 1000.0), "high": (500.0, 2500.0, 5000.0)}


def paper_R(e):
    """R(e) of eq. (2): r_x = e/|e|, r_y = x cross r_x (normalised), r_z = r_x cross r_y; footnote:
    identity for e = 0 or e along the x axis."""
    n = np.linalg.norm(e)
    if n == 0.0:
        return np.eye(3)
    r_x = e / n
    r_y = np.cross([1.0, 0.0, 0.0], r_x)
    if np.linalg.norm(r_y) < 1e-12:
        return np.eye(3)
    r_y /= np.linalg.norm(r_y)
    return np.column_stack([r_x, r_y, np.cross(r_x, r_y)])


def paper_gains(p, e):
    """(M, D, K) of eqs. (2)-(3) with the saturation of the paper, as R diag(...) R^-1."""
    n = np.linalg.norm(e)
    R = paper_R(e)
    M = R @ np.diag([p.m + p.p_m * n, p.m, p.m]) @ R.T
    D = R @ np.diag([max(p.d_min, p.d - p.p_d * n), p.d, p.d]) @ R.T
    K = R @ np.diag([max(p.k_min, p.k - p.p_k * n), p.k, p.k]) @ R.T
    return M, D, K


def rot(pose):
    """scipy Rotation of a dlomimic pose [x y z qw qx qy qz]."""
    qw, qx, qy, qz = pose[3:7]
    return Rotation.from_quat([qx, qy, qz, qw])


def quat_wxyz(r):
    x, y, z, w = r.as_quat()
    return np.array([w, x, y, z])


class NumpyAdmittance:
    """Eq. (1) integrated with the documented linearly implicit Euler step."""

    def __init__(self, p):
        self.p = p
        self.tracking = p.form == "tracking"

    def reset(self, pose, twist=np.zeros(6)):
        self.x = np.array(pose[:3], float)
        self.q = rot(pose)
        self.u = np.array(twist[:3], float)
        self.w = np.array(twist[3:], float)
        self.prev = None

    def step(self, pose_d, wrench_d, wrench, dt):
        p = self.p
        e = self.x - pose_d[:3]
        q_d = rot(pose_d)
        e_r = (self.q * q_d.inv()).as_rotvec()
        M, D, K = paper_gains(p, e)
        e_f = np.asarray(wrench) - np.asarray(wrench_d)
        v_d = np.zeros(3)
        w_d = np.zeros(3)
        if self.tracking and self.prev is not None:
            v_d = (pose_d[:3] - self.prev[0]) / dt
            w_d = (q_d * self.prev[1].inv()).as_rotvec() / dt
        self.u = np.linalg.solve(M + dt * D + dt * dt * K, M @ self.u + dt * (e_f[:3] - K @ e))
        self.x = self.x + dt * (self.u + v_d)
        M_o, D_o, K_o = (np.diag(np.asarray(v, float)) for v in (p.M_o, p.D_o, p.K_o))
        self.w = np.linalg.solve(M_o + dt * D_o + dt * dt * K_o,
                                 M_o @ self.w + dt * (e_f[3:] - K_o @ e_r))
        self.q = Rotation.from_rotvec(dt * (self.w + w_d)) * self.q
        self.prev = (np.array(pose_d[:3], float), q_d)
        self.error = np.concatenate([e, e_r])
        self.gains = (M, D, K)
        self.twist = np.concatenate([self.u + v_d, self.w + w_d])
        return np.concatenate([self.x, quat_wxyz(self.q)])


def time_warp_increment(e_norm, delta_tau=1.2, delta_tau_min=0.2, p_tau=10.0):
    """Eq. (4)."""
    return max(delta_tau_min, delta_tau - p_tau * e_norm)


def sample(poses, wrenches, tau):
    """Linear / slerp interpolation at a fractional index, clamped."""
    T = len(poses)
    tau = min(max(tau, 0.0), T - 1)
    i = min(int(np.floor(tau)), T - 1)
    j = min(i + 1, T - 1)
    s = tau - i
    r0, r1 = rot(poses[i]), rot(poses[j])
    r = Rotation.from_rotvec(s * (r1 * r0.inv()).as_rotvec()) * r0
    pose = np.concatenate([(1 - s) * poses[i, :3] + s * poses[j, :3], quat_wxyz(r)])
    return pose, (1 - s) * wrenches[i] + s * wrenches[j]


def same_rotation(q1, q2, atol=1e-9):
    """Quaternions (w first) equal up to sign."""
    return np.allclose(q1, q2, atol=atol) or np.allclose(q1, -np.asarray(q2), atol=atol)
