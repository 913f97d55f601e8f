import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gesticulate.motion import rotations as r

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


@pytest.fixture
def quats() -> np.ndarray:
    return Rotation.random(500, random_state=1).as_quat()


def test_quat_matrix_agree_with_scipy(quats):
    m = r.quat_to_matrix(quats)
    np.testing.assert_allclose(m, Rotation.from_quat(quats).as_matrix(), atol=1e-12)
    back = r.matrix_to_quat(m)
    np.testing.assert_allclose(np.abs(np.sum(back * quats, -1)), 1.0, atol=1e-12)


def test_axis_angle_round_trip_and_scipy(quats):
    aa = r.quat_to_axis_angle(quats)
    np.testing.assert_allclose(r.axis_angle_to_matrix(aa), Rotation.from_rotvec(aa).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(aa, axis=-1) <= np.pi + 1e-9, True)
    tiny = np.array([[1e-10, 0.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(r.axis_angle_to_quat(tiny)[:, 3], 1.0)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_matches_scipy_intrinsic(order, quats):
    angles = r.quat_to_euler(quats, order)
    # R = R_a0 @ R_a1 @ R_a2 is scipy's intrinsic (upper-case) sequence.
    expected = Rotation.from_euler(order, angles).as_matrix()
    np.testing.assert_allclose(r.euler_to_matrix(angles, order), expected, atol=1e-10)
    np.testing.assert_allclose(r.euler_to_matrix(angles, order), r.quat_to_matrix(quats), atol=1e-10)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_gimbal_lock_still_round_trips(order):
    angles = np.array([[0.3, np.pi / 2, -0.2], [0.1, -np.pi / 2, 0.4]])
    m = r.euler_to_matrix(angles, order)
    np.testing.assert_allclose(r.euler_to_matrix(r.matrix_to_euler(m, order), order), m, atol=1e-7)


def test_bad_euler_order_is_rejected():
    with pytest.raises(ValueError):
        r.euler_to_matrix(np.zeros(3), "XXY")


def test_6d_round_trip_and_gram_schmidt(quats):
    d6 = r.quat_to_6d(quats)
    assert d6.shape == (500, 6)
    np.testing.assert_allclose(r.sixd_to_matrix(d6), r.quat_to_matrix(quats), atol=1e-12)
    noisy = d6 + np.random.default_rng(0).normal(0, 0.05, d6.shape)
    m = r.sixd_to_matrix(noisy)
    np.testing.assert_allclose(m @ np.swapaxes(m, -1, -2), np.broadcast_to(np.eye(3), m.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-12)


def test_multiply_and_rotate_match_matrices(quats):
    a, b = quats[:250], quats[250:]
    np.testing.assert_allclose(
        r.quat_to_matrix(r.quat_multiply(a, b)), r.quat_to_matrix(a) @ r.quat_to_matrix(b), atol=1e-12
    )
    v = np.random.default_rng(2).normal(size=(250, 3))
    np.testing.assert_allclose(r.quat_rotate(a, v), np.einsum("nij,nj->ni", r.quat_to_matrix(a), v), atol=1e-12)


def test_slerp_matches_scipy(quats):
    from scipy.spatial.transform import Slerp

    a, b = quats[0], quats[1]
    ts = np.linspace(0, 1, 11)
    expected = Slerp([0, 1], Rotation.from_quat([a, b]))(ts).as_matrix()
    got = r.quat_to_matrix(r.quat_slerp(np.tile(a, (11, 1)), np.tile(b, (11, 1)), ts))
    np.testing.assert_allclose(got, expected, atol=1e-10)


def test_between_takes_u_to_v_including_opposite():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(100, 3))
    v = rng.normal(size=(100, 3))
    v[0] = -u[0]
    q = r.quat_between(u, v)
    out = r.quat_rotate(q, u / np.linalg.norm(u, axis=-1, keepdims=True))
    np.testing.assert_allclose(out, v / np.linalg.norm(v, axis=-1, keepdims=True), atol=1e-9)


def test_continuous_removes_sign_flips(quats):
    seq = r.quat_slerp(np.tile(quats[0], (50, 1)), np.tile(quats[1], (50, 1)), np.linspace(0, 1, 50))
    flipped = seq * np.where(np.arange(50) % 3 == 0, -1.0, 1.0)[:, None]
    fixed = r.quat_continuous(flipped)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], -1) > 0)
    np.testing.assert_allclose(r.quat_to_matrix(fixed), r.quat_to_matrix(seq), atol=1e-12)


def test_heading_is_the_twist_about_the_vertical() -> None:
    yaw = r.axis_angle_to_quat(np.array([0.0, 0.7, 0.0]))
    tilt = r.axis_angle_to_quat(np.array([0.3, 0.0, 0.0]))
    np.testing.assert_allclose(r.quat_heading(r.quat_multiply(yaw, tilt)), yaw, atol=1e-9)
    np.testing.assert_allclose(r.quat_heading(tilt), [0.0, 0.0, 0.0, 1.0], atol=1e-9)
