"""Orientation derivatives, frame conversion and the leg model against analytic results."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from srlvic.gait.signal.kinematics import (
    LegGeometry,
    euler_from_orientation,
    foot_forward,
    hip_height,
    leg_height,
    orientation_from_euler,
    quat_from_zyx,
    world_euler_from_opensim,
)


def _angles(t: np.ndarray) -> np.ndarray:
    return np.column_stack(
        [0.1 * np.sin(2 * t), 0.3 * np.sin(1.3 * t + 0.2), 0.5 * np.cos(0.7 * t)]
    )


def _rates(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.column_stack(
        [0.2 * np.cos(2 * t), 0.39 * np.cos(1.3 * t + 0.2), -0.35 * np.sin(0.7 * t)]
    )
    dd = np.column_stack(
        [-0.4 * np.sin(2 * t), -0.507 * np.sin(1.3 * t + 0.2), -0.245 * np.cos(0.7 * t)]
    )
    return d, dd


def _rot(ang: np.ndarray) -> Rotation:
    return Rotation.from_euler("ZYX", ang[:, ::-1])


def test_angular_velocity_and_acceleration_match_differentiated_rotations() -> None:
    t = np.linspace(0, 5, 51)
    d, dd = _rates(t)
    quat, omega, alpha = orientation_from_euler(_angles(t), d, dd)
    np.testing.assert_allclose(
        Rotation.from_quat(quat).as_matrix(), _rot(_angles(t)).as_matrix(), atol=1e-12
    )
    h = 1e-5
    # ω = vee(Ṙ Rᵀ) from central differences of the analytic rotation
    rp, rm = _rot(_angles(t + h)).as_matrix(), _rot(_angles(t - h)).as_matrix()
    r = _rot(_angles(t)).as_matrix()
    w_hat = np.einsum("nij,nkj->nik", (rp - rm) / (2 * h), r)
    w_fd = np.column_stack([w_hat[:, 2, 1], w_hat[:, 0, 2], w_hat[:, 1, 0]])
    np.testing.assert_allclose(omega, w_fd, atol=1e-8)
    # α = dω/dt, from ω at t ± h
    _, wp, _ = orientation_from_euler(_angles(t + h), *_rates(t + h))
    _, wm, _ = orientation_from_euler(_angles(t - h), *_rates(t - h))
    np.testing.assert_allclose(alpha, (wp - wm) / (2 * h), atol=1e-6)


def test_zyx_quaternion_is_the_rotation_rz_ry_rx() -> None:
    rng = np.random.default_rng(5)
    roll, pitch, yaw = (rng.uniform(-3.0, 3.0, 500) for _ in range(3))
    q = quat_from_zyx(roll, pitch, yaw)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-14)

    # the matrix product of the elementary rotations (independent of scipy's Euler code)
    def rx(a):
        return Rotation.from_rotvec(np.outer(a, [1.0, 0.0, 0.0])).as_matrix()

    def ry(a):
        return Rotation.from_rotvec(np.outer(a, [0.0, 1.0, 0.0])).as_matrix()

    def rz(a):
        return Rotation.from_rotvec(np.outer(a, [0.0, 0.0, 1.0])).as_matrix()

    want = rz(yaw) @ ry(pitch) @ rx(roll)
    np.testing.assert_allclose(Rotation.from_quat(q).as_matrix(), want, atol=1e-13)
    # the same quaternions (same sign) as scipy's intrinsic ZYX
    euler = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat()
    np.testing.assert_allclose(q, euler, atol=1e-13)


def test_euler_round_trip() -> None:
    t = np.linspace(0, 5, 40)
    d, dd = _rates(t)
    quat, omega, alpha = orientation_from_euler(_angles(t), d, dd)
    ang, rate, acc = euler_from_orientation(quat, omega, alpha)
    np.testing.assert_allclose(ang, _angles(t), atol=1e-10)
    np.testing.assert_allclose(rate, d, atol=1e-10)
    np.testing.assert_allclose(acc, dd, atol=1e-9)


def test_opensim_tilt_is_negative_pitch_and_axes_map() -> None:
    # OpenSim +pelvis_tilt turns about +z (to the right): in our frame (y left) a backward lean
    e = world_euler_from_opensim(np.radians([10.0]), np.zeros(1), np.zeros(1))
    np.testing.assert_allclose(e[0], [0.0, np.radians(-10.0), 0.0], atol=1e-12)
    # OpenSim pelvis_rotation (about +y up) is our yaw, list (about +x forward) our roll
    e = world_euler_from_opensim(np.zeros(1), np.zeros(1), np.radians([20.0]))
    np.testing.assert_allclose(e[0], [0.0, 0.0, np.radians(20.0)], atol=1e-12)
    e = world_euler_from_opensim(np.zeros(1), np.radians([5.0]), np.zeros(1))
    np.testing.assert_allclose(e[0], [np.radians(5.0), 0.0, 0.0], atol=1e-12)


def test_leg_model_standing_and_geometry() -> None:
    g = LegGeometry.from_leg_length(0.9)
    # standing straight with a level foot: the hip stands one leg length above the floor
    assert float(leg_height(g, np.zeros(1), np.zeros(1), np.zeros(1))[0]) == pytest.approx(
        0.9, abs=1e-12
    )
    assert g.thigh + g.shank + g.ankle_height == pytest.approx(0.9)
    # thigh 30° forward, straight knee, foot level with the shank (toe-up 30°): heel is lowest
    hip = np.radians([30.0])
    h = leg_height(g, hip, np.zeros(1), np.zeros(1))
    psi = np.radians(30.0)
    expect = (g.thigh + g.shank) * np.cos(psi) + g.heel * np.sin(psi) + g.ankle_height * np.cos(psi)
    assert float(h[0]) == pytest.approx(expect, abs=1e-12)
    ff = foot_forward(g, hip, np.zeros(1))
    assert float(ff[0]) == pytest.approx((g.thigh + g.shank) * 0.5, abs=1e-12)
    # the higher leg carries the body
    both = hip_height(g, (np.zeros(1), np.zeros(1), None), (hip, np.radians([40.0]), None))
    assert float(both[0]) == pytest.approx(0.9)


def test_leg_length_range() -> None:
    with pytest.raises(ValueError, match="leg_length"):
        LegGeometry.from_leg_length(2.0)
