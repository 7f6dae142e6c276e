"""The NumPy baseline of `dlomimic bench core`: the haptic primitive step (sample, eqs. 1-4) written
in plain NumPy, one call per step.

A benchmark input, not a test oracle: it gives the speed of the same maths without the C++ core,
so its quaternion helpers are its own NumPy (calling dlomimic.so3 would time the core). It mirrors
the C++ scheme (linearly implicit Euler, see variable_admittance.hpp) and is checked against it
in tests/python/test_bench.py, so the benchmark compares like with like.
"""
from __future__ import annotations

import numpy as np


def _qmul(a, b):
    """Hamilton product of quaternions [w x y z]."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def _qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _log(q):
    """Rotation vector (shortest arc) of a unit quaternion [w x y z]."""
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return 2.0 * q[1:] / q[0]
    return q[1:] * (2.0 * np.arctan2(s, q[0]) / s)


def _exp(r):
    angle = np.linalg.norm(r)
    if angle < 1e-12:
        q = np.concatenate([[1.0], 0.5 * r])
        return q / np.linalg.norm(q)
    return np.concatenate([[np.cos(0.5 * angle)], r * (np.sin(0.5 * angle) / angle)])


class NumpyHapticPrimitive:
    """HapticPrimitive (form "paper") in NumPy: poses (T, 7), wrenches (T, 6), gains as floats."""

    def __init__(self, poses, wrenches, params, delta_tau=1.2, delta_tau_min=0.2, p_tau=10.0):
        self.poses = np.asarray(poses, float)
        self.wrenches = np.asarray(wrenches, float)
        self.p = params
        self.M_o, self.D_o, self.K_o = (np.asarray(v, float) for v in (params.M_o, params.D_o, params.K_o))
        self.warp = (delta_tau, delta_tau_min, p_tau)
        self.reset(self.poses[0])

    def reset(self, pose):
        self.x = np.array(pose[:3], float)
        self.q = np.array(pose[3:], float) / np.linalg.norm(pose[3:])
        self.u = np.zeros(3)
        self.w = np.zeros(3)
        self.tau = 0.0

    def sample(self, tau):
        T = len(self.poses)
        tau = min(max(tau, 0.0), T - 1)
        i = min(int(tau), T - 1)
        j = min(i + 1, T - 1)
        s = tau - i
        p0, p1 = self.poses[i], self.poses[j]
        q = _qmul(_exp(s * _log(_qmul(p1[3:], _qconj(p0[3:])))), p0[3:])
        return ((1 - s) * p0[:3] + s * p1[:3], q / np.linalg.norm(q),
                (1 - s) * self.wrenches[i] + s * self.wrenches[j])

    def step(self, wrench, dt):
        p = self.p
        x_d, q_d, wrench_d = self.sample(self.tau)
        e = self.x - x_d
        e_r = _log(_qmul(self.q, _qconj(q_d)))
        n = np.linalg.norm(e)
        r = e / n if n > 0 else np.array([1.0, 0.0, 0.0])
        m_e = p.m + p.p_m * n
        d_e = max(p.d_min, p.d - p.p_d * n)
        k_e = max(p.k_min, p.k - p.p_k * n)
        e_f = wrench - wrench_d
        rhs = p.m * self.u + (m_e - p.m) * (r @ self.u) * r + dt * (e_f[:3] - k_e * e)
        a_across = p.m + dt * p.d + dt * dt * p.k
        a_along = m_e + dt * d_e + dt * dt * k_e
        self.u = rhs / a_across + (1.0 / a_along - 1.0 / a_across) * (r @ rhs) * r
        self.x = self.x + dt * self.u
        self.w = (self.M_o * self.w + dt * (e_f[3:] - self.K_o * e_r)) / (
            self.M_o + dt * self.D_o + dt * dt * self.K_o)
        q = _qmul(_exp(dt * self.w), self.q)
        self.q = q / np.linalg.norm(q)
        delta_tau, delta_tau_min, p_tau = self.warp
        self.tau += max(delta_tau_min, delta_tau - p_tau * n)
        return np.concatenate([self.x, self.q])
