import inspect
import zlib

import numpy as np
import projective_camera as pc
import pytest
from projective_camera.mistakes import MISTAKES, Mistake
from strategies import seeded_camera, seeded_points_in_front

REQUIRED = {
    "no_perspective_divide",
    "plus_RC",
    "R_instead_of_R_transpose",
    "row_vs_column",
    "swapped_principal_point",
    "skew_wrong_entry",
}


def generic_arguments(reference, rng):
    """Arguments in general position for each reference function."""
    K, R, C = seeded_camera(rng)
    if reference is pc.project:
        return (pc.projection_matrix(K, R, C), seeded_points_in_front(rng, R, C, 10))
    if reference in (pc.world_to_camera, pc.rigid_transform):
        return (R, C)
    if reference is pc.invert_rigid_transform:
        return (pc.world_to_camera(R, C),)
    if reference is pc.rotation_from_axes:
        return tuple(R)
    if reference is pc.apply_transform:
        M = pc.compose(pc.translation_matrix(C), pc.homogeneous_from_linear(R))
        return (M, rng.normal(size=(10, 3)))
    if reference is pc.calibration_matrix:
        return (2.0, 400.0, 390.0, 310.0, 250.0, 1.5)
    if reference is pc.projection_matrix:
        return (K, R, C)
    if reference is pc.canonical_image_coordinates:
        return (K, rng.uniform(0, 1000, (10, 2)))
    if reference is pc.from_homogeneous:
        return (rng.normal(size=(10, 4)),)
    raise AssertionError(f"no generic arguments for {reference.__name__}")


def test_required_mistakes_are_catalogued():
    assert REQUIRED <= set(MISTAKES)
    assert len(MISTAKES) >= len(REQUIRED) + 3


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_mistake_record(name):
    m = MISTAKES[name]
    assert isinstance(m, Mistake)
    assert m.name == name
    assert callable(m.function) and callable(m.reference)
    assert len(m.description.split()) >= 5
    assert inspect.signature(m.function).parameters.keys() == (
        inspect.signature(m.reference).parameters.keys()
    )


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_mistake_differs_from_reference_on_generic_input(name):
    m = MISTAKES[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    for _ in range(5):
        args = generic_arguments(m.reference, rng)
        expected = np.asarray(m.reference(*args))
        wrong = np.asarray(m.function(*args))
        differs = wrong.shape != expected.shape or not np.allclose(wrong, expected, rtol=1e-6)
        assert differs, f"{name} agrees with {m.reference.__name__} on generic input"


def test_specific_wrong_values_by_hand():
    R = pc.rotation_z(0.5)
    C = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(MISTAKES["plus_RC"].function(R, C)[:3, 3], R @ C)
    np.testing.assert_allclose(
        MISTAKES["translate_then_rotate_wrong_order"].function(R, C)[:3, 3], -C
    )
    K = MISTAKES["swapped_principal_point"].function(1.0, 100.0, 100.0, 10.0, 20.0)
    assert (K[0, 2], K[1, 2]) == (20.0, 10.0)
    K = MISTAKES["skew_wrong_entry"].function(1.0, 100.0, 100.0, 10.0, 20.0, 3.0)
    assert (K[0, 1], K[1, 0]) == (0.0, 3.0)
    np.testing.assert_array_equal(MISTAKES["axes_as_columns"].function(*R), R.T)
    np.testing.assert_array_equal(
        MISTAKES["drop_w_without_dividing"].function([2.0, 4.0, 2.0]), [2.0, 4.0]
    )


def test_no_perspective_divide_returns_undivided_coordinates():
    P = pc.projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    X = np.array([[2.0, 4.0, 2.0]])
    np.testing.assert_array_equal(MISTAKES["no_perspective_divide"].function(P, X), [[2.0, 4.0]])
    np.testing.assert_array_equal(pc.project(P, X), [[1.0, 2.0]])


def test_row_vs_column_uses_the_transpose():
    M = pc.translation_matrix([1.0, 2.0, 3.0])
    X = np.array([[1.0, 1.0, 1.0, 1.0]])
    np.testing.assert_array_equal(MISTAKES["row_vs_column"].function(M, X), X @ M)
    np.testing.assert_array_equal(pc.apply_transform(M, X), [[2.0, 3.0, 4.0, 1.0]])


def test_skew_mistake_is_invisible_without_skew():
    # Documented: it only shows when s != 0, so checkers must use skewed cases for it.
    args = (2.0, 400.0, 390.0, 310.0, 250.0, 0.0)
    np.testing.assert_array_equal(
        MISTAKES["skew_wrong_entry"].function(*args), pc.calibration_matrix(*args)
    )
