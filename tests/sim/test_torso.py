"""The torso trajectory's orientation resampling (srlvic.sim.torso): spherical linear
interpolation against scipy's Slerp and against a rotation at a constant rate."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from srlvic.sim.torso import _interp_quat


def test_orientation_resampling_is_scipy_slerp():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.005, 0.02, 200))
    quat = Rotation.random(200, random_state=1).as_quat()
    quat[::3] *= -1.0  # the same rotations with the other sign: the shorter arc all the same
    quat[1::4] *= 2.0  # not normalised
    tg = np.linspace(t[0] - 0.1, t[-1] + 0.1, 20001)
    want = Slerp(t, Rotation.from_quat(quat))(np.clip(tg, t[0], t[-1]))
    got = _interp_quat(t, quat, tg)
    assert np.allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-12)
    # the same rotations (and the same sign: each segment's from its first sample)
    assert np.abs(got - want.as_quat()).max() < 1e-12


def test_a_constant_rate_pitch_is_linear_in_time():
    # samples 50 ms apart of a pitch at 2 rad/s: in between, the angle is exactly linear
    t = np.arange(0.0, 1.0001, 0.05)
    quat = Rotation.from_rotvec(np.column_stack([0 * t, 2.0 * t, 0 * t])).as_quat()
    tg = np.linspace(0.0, 1.0, 1001)
    angle = Rotation.from_quat(_interp_quat(t, quat, tg)).as_rotvec()[:, 1]
    assert np.abs(angle - 2.0 * tg).max() < 1e-12


def test_from_motion_is_cubic_splines_slerp_and_the_local_frame():
    """`TorsoTrajectory.from_motion` against scipy: a CubicSpline per quantity, Slerp, and the
    free-flyer velocity (Rᵀv, Rᵀω) with its derivative (Rᵀa − Rᵀω × Rᵀv, Rᵀα) by matrices."""
    from scipy.interpolate import CubicSpline

    from srlvic.gait.recording import TorsoMotion
    from srlvic.sim.torso import TorsoTrajectory

    rng = np.random.default_rng(4)
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    k = np.arange(1, 4)[:, None]

    def smooth() -> np.ndarray:
        return np.column_stack(
            [
                (rng.normal(size=(3, 1)) * np.sin(k * t + rng.uniform(0, 6, (3, 1)))).sum(0)
                for _ in range(3)
            ]
        )

    quat = Rotation.from_rotvec(0.3 * smooth()).as_quat()
    m = TorsoMotion(p=smooth(), quat=quat, v=smooth(), omega=smooth(), a=smooth(), alpha=smooth())
    dt = 0.0013
    traj = TorsoTrajectory.from_motion(t, m, dt)
    tg = dt * np.arange(traj.q_b.shape[0])
    assert tg[-1] <= t[-1] < tg[-1] + dt

    def at(x: np.ndarray) -> np.ndarray:
        return CubicSpline(t, x, axis=0)(tg)

    r = Slerp(t, Rotation.from_quat(quat))(tg)
    rt = np.transpose(r.as_matrix(), (0, 2, 1))
    v, w = np.einsum("nij,nj->ni", rt, at(m.v)), np.einsum("nij,nj->ni", rt, at(m.omega))
    a = np.einsum("nij,nj->ni", rt, at(m.a)) - np.cross(w, v)
    al = np.einsum("nij,nj->ni", rt, at(m.alpha))
    np.testing.assert_allclose(traj.q_b[:, :3], at(m.p), atol=1e-12)
    np.testing.assert_allclose(traj.q_b[:, 3:], r.as_quat(), atol=1e-12)
    np.testing.assert_allclose(traj.v_b, np.hstack([v, w]), atol=1e-11)
    np.testing.assert_allclose(traj.a_b, np.hstack([a, al]), atol=1e-11)
