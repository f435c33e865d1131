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
