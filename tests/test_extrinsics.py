import numpy as np
import pytest
from hypothesis import given, settings
from projective_camera import (
    apply_transform,
    center_in_second_frame,
    check_rigid_transform,
    compose,
    extrinsic_factors,
    invert_rigid_transform,
    rigid_transform,
    rotation_z,
    world_to_camera,
)
from strategies import rotations, seeded_camera, vectors3


@settings(deadline=None, max_examples=40)
@given(rotations(), vectors3(), vectors3())
def test_world_to_camera_is_R_times_X_minus_C(R, C, X):
    E = world_to_camera(R, C)
    np.testing.assert_allclose(E[:3, :3], R)
    np.testing.assert_allclose(E[:3, 3], -R @ C, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(E[3], [0, 0, 0, 1])
    np.testing.assert_allclose(
        apply_transform(E, X[None])[0], R @ (X - C), rtol=1e-12, atol=1e-11
    )
    np.testing.assert_allclose(apply_transform(E, C), [0.0, 0.0, 0.0], atol=1e-12)


@settings(deadline=None, max_examples=40)
@given(rotations(), vectors3())
def test_factorization_rotation_times_translation(R, C):
    Rot, T = extrinsic_factors(R, C)
    np.testing.assert_allclose(Rot @ T, world_to_camera(R, C), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(Rot[:3, 3], 0.0)
    np.testing.assert_array_equal(T[:3, :3], np.eye(3))
    np.testing.assert_array_equal(T[:3, 3], -C)
    # The other order rotates first: it is a different matrix for generic R, C.
    assert not np.allclose(T @ Rot, world_to_camera(R, C)) or np.allclose(R @ C, C)


@settings(deadline=None, max_examples=40)
@given(rotations(), vectors3())
def test_inversion_round_trip(R, t):
    G = rigid_transform(R, t)
    G_inv = invert_rigid_transform(G)
    np.testing.assert_allclose(G @ G_inv, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(G_inv @ G, np.eye(4), atol=1e-12)
    # The inverse of the world-to-camera matrix has the camera centre as its last column.
    np.testing.assert_allclose(G_inv[:3, 3], t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(G_inv[:3, :3], R.T)


def test_second_note_G_and_s_prime():
    rng = np.random.default_rng(7)
    for _ in range(20):
        _, R, t = seeded_camera(rng)
        G = rigid_transform(R, t)
        np.testing.assert_array_equal(G, world_to_camera(R, t))
        s = center_in_second_frame(R, t)
        np.testing.assert_allclose(s, -R @ t)
        np.testing.assert_allclose(G[:3, 3], s)
        # The first camera's centre (world origin) seen from the second camera is s'.
        np.testing.assert_allclose(apply_transform(G, [0.0, 0.0, 0.0]), s, atol=1e-12)
        # And the second camera's centre t maps to its own origin.
        np.testing.assert_allclose(apply_transform(G, t), 0.0, atol=1e-12)


def test_worked_example_by_hand():
    # Camera at C = (0, 0, -5) looking along world +z, axes aligned: X_c = X_w - C.
    E = world_to_camera(np.eye(3), [0.0, 0.0, -5.0])
    np.testing.assert_array_equal(apply_transform(E, [1.0, 2.0, 0.0]), [1.0, 2.0, 5.0])
    # Camera axes u = (0, 1, 0), v = (-1, 0, 0), n = (0, 0, 1) as rows: the world y axis is
    # the camera's x axis.
    R = rotation_z(np.pi / 2).T
    E = world_to_camera(R, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(apply_transform(E, [0.0, 1.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-15)


def test_compose_of_two_rigid_transforms_is_rigid():
    G1 = rigid_transform(rotation_z(0.3), [1.0, 2.0, 3.0])
    G2 = rigid_transform(rotation_z(-1.1), [0.0, 5.0, -1.0])
    check_rigid_transform(compose(G1, G2))


def test_reflection_refused():
    with pytest.raises(ValueError, match=r"R is a reflection \(det R = -1\)"):
        world_to_camera(np.diag([1.0, 1.0, -1.0]), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"reflection \(det R = -1\)"):
        rigid_transform(-np.eye(3), [0.0, 0.0, 0.0])


def test_bad_shapes_and_values():
    with pytest.raises(ValueError, match=r"R must have shape \(3, 3\), got \(2, 2\)"):
        world_to_camera(np.eye(2), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"C must have shape \(3,\), got \(4,\)"):
        world_to_camera(np.eye(3), [0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="C must be finite"):
        world_to_camera(np.eye(3), [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="real numeric dtype"):
        world_to_camera(np.eye(3), ["a", "b", "c"])
    with pytest.raises(ValueError, match=r"bottom row \(0, 0, 0, 1\)"):
        invert_rigid_transform(2 * np.eye(4))
    with pytest.raises(ValueError, match="rotation block of G is not orthonormal"):
        invert_rigid_transform(np.diag([2.0, 1.0, 1.0, 1.0]))
