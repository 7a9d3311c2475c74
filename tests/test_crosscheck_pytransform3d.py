"""Cross-checks against pytransform3d.

pytransform3d distinguishes active and passive rotation matrices; the library's
``rotation_x/y/z`` are the *active* ones (``active_matrix_from_angle``), the passive ones are
their transposes. ``transform_from(R, p)`` is ``[R p; 0 1]``, so the notes' world-to-camera
matrix ``[R -RC; 0 1]`` is ``transform_from(R, -R C)`` and pytransform3d's ``cam2world`` is its
inverse. ``camera.world2image`` is the zero-skew pinhole with ``m = image_size / sensor_size``
and principal point ``image_center``; unlike our ``project`` it returns NaN behind the camera.
"""

import numpy as np
import pytransform3d.camera as pt_camera
import pytransform3d.rotations as pt_rotations
import pytransform3d.transformations as pt_transformations
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    calibration_matrix,
    compose,
    homogeneous_from_linear,
    invert_rigid_transform,
    project,
    projection_matrix,
    rigid_transform,
    rotation_about_axis,
    rotation_x,
    rotation_y,
    rotation_z,
    translation_matrix,
    world_to_camera,
)
from strategies import (
    assert_pixels_close,
    points_in_front,
    rotations,
    seeded_camera,
    seeded_points_in_front,
    vectors3,
)

SETTINGS = settings(deadline=None, max_examples=30)


@SETTINGS
@given(st.floats(-np.pi, np.pi))
def test_axis_rotations_are_pytransform3d_active_matrices(theta):
    for basis, rotation in enumerate((rotation_x, rotation_y, rotation_z)):
        np.testing.assert_allclose(
            rotation(theta), pt_rotations.active_matrix_from_angle(basis, theta), atol=1e-12
        )
        np.testing.assert_allclose(
            rotation(theta).T, pt_rotations.passive_matrix_from_angle(basis, theta), atol=1e-12
        )


def test_active_and_passive_differ_for_generic_angles():
    assert not np.allclose(rotation_x(0.7), pt_rotations.passive_matrix_from_angle(0, 0.7))


@SETTINGS
@given(rotations(), vectors3())
def test_rigid_transforms_agree_with_transform_from(R, C):
    np.testing.assert_allclose(
        world_to_camera(R, C), pt_transformations.transform_from(R, -R @ C), atol=1e-12
    )
    np.testing.assert_allclose(
        compose(translation_matrix(C), homogeneous_from_linear(R)),
        pt_transformations.transform_from(R, C),
        atol=1e-12,
    )
    np.testing.assert_allclose(rigid_transform(R, C), world_to_camera(R, C))


@SETTINGS
@given(rotations(), vectors3())
def test_inversion_agrees_with_invert_transform(R, C):
    G = world_to_camera(R, C)
    np.testing.assert_allclose(
        invert_rigid_transform(G), pt_transformations.invert_transform(G), atol=1e-12
    )


@SETTINGS
@given(
    rotations(),
    vectors3(),
    st.floats(1.0, 50.0),
    st.tuples(st.floats(10.0, 40.0), st.floats(10.0, 40.0)),
    st.tuples(st.integers(320, 4000), st.integers(240, 3000)),
    st.data(),
)
def test_project_agrees_with_world2image(R, C, focal_length, sensor_size, image_size, data):
    X = data.draw(points_in_front(R, C))
    image_size = np.asarray(image_size, dtype=float)
    sensor_size = np.asarray(sensor_size)
    m_x, m_y = image_size / sensor_size
    K = calibration_matrix(focal_length, m_x, m_y, image_size[0] / 2, image_size[1] / 2)
    cam2world = invert_rigid_transform(world_to_camera(R, C))
    Xh = np.hstack([X, np.ones((len(X), 1))])
    theirs = pt_camera.world2image(Xh, cam2world, sensor_size, image_size, focal_length)
    assert_pixels_close(project(projection_matrix(K, R, C), X), theirs)


def test_behind_the_camera_pytransform3d_gives_nan_we_project():
    K, R, C = seeded_camera(np.random.default_rng(31), skew=False)
    X = 2 * C - seeded_points_in_front(np.random.default_rng(32), R, C, 5)
    sensor_size = np.array([36.0, 24.0])
    f = 10.0
    m = np.array([K[0, 0], K[1, 1]]) / f
    image_size = m * sensor_size
    cam2world = invert_rigid_transform(world_to_camera(R, C))
    theirs = pt_camera.world2image(
        np.hstack([X, np.ones((5, 1))]), cam2world, sensor_size, image_size, f, K[:2, 2]
    )
    assert np.isnan(theirs).all()
    assert np.isfinite(project(projection_matrix(K, R, C), X)).all()


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.floats(-np.pi, np.pi), st.floats(1e-2, 1e2))
def test_rotation_about_any_axis_is_pytransform3d_matrix_from_axis_angle(seed, theta, length):
    axis = np.random.default_rng(seed).normal(size=3) * length
    unit = axis / np.linalg.norm(axis)
    np.testing.assert_allclose(rotation_about_axis(axis, theta),
                               pt_rotations.matrix_from_axis_angle(np.r_[unit, theta]),
                               atol=1e-12)
