"""ps3_rotations_extrinsics: rotations, the extrinsic matrix and its inverse."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import world_to_camera

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.rotation_z, pc.rotation_from_axes, pc.rotation_about_axis, world_to_camera)


@NOTEBOOK.function
def is_rotation(R):
    return pc.is_rotation(R, atol=1e-6)


@NOTEBOOK.function
def opengl_view_matrix(R, C):
    # OpenGL's eye frame is the camera frame turned by pi about x: (x, -y, -z)
    return np.diag([1.0, -1.0, -1.0, 1.0]) @ world_to_camera(R, C)


@NOTEBOOK.function
def camera_to_world(R, C):
    # The notebook's solution builds [R^T C; 0 1] itself: it does not call world_to_camera.
    return pc.invert_rigid_transform(pc.world_to_camera(R, C))


@NOTEBOOK.function
def to_camera_coordinates(R, C, X):
    return pc.apply_transform(world_to_camera(R, C), X)


def _cases_theta(rng):
    return [{"args": [gen.angle(rng)]} for _ in range(4)]


def _cases_axes(rng):
    return [{"args": [row.tolist() for row in gen.rotation(rng)]} for _ in range(4)]


def _cases_is_rotation(rng):
    """Four rotations and four matrices that are not (balanced: guessing scores 0), shuffled.

    The non-rotations are the near misses a test of orthogonality alone or of the determinant
    alone lets through: a reflection, minus a rotation (det -1), a scaled and a sheared rotation.
    """
    rotations = [gen.rotation(rng) for _ in range(4)]
    shear = np.eye(3)
    shear[0, 1] = float(np.round(rng.uniform(0.3, 1.0), 2))
    reflect = np.diag([1.0, 1.0, -1.0])
    others = [gen.rotation(rng) @ reflect, -gen.rotation(rng),
              float(np.round(rng.uniform(1.5, 3.0), 2)) * gen.rotation(rng),
              gen.rotation(rng) @ shear]
    mats = rotations + others
    return [{"args": [mats[i].tolist()]} for i in rng.permutation(len(mats))]


def _cases_axis(rng):
    """Axes in general position and of any length (never a unit vector, never a world axis)."""
    cases = []
    for _ in range(4):
        axis = rng.normal(size=3)
        axis *= rng.uniform(0.3, 4.0) / np.linalg.norm(axis)
        cases.append({"args": [gen.rounded(axis), gen.angle(rng)]})
    return cases


def _cases_RC(rng):
    return [{"args": [gen.rotation(rng).tolist(), gen.center(rng).tolist()]} for _ in range(4)]


def _cases_to_camera(rng):
    return [{"args": [gen.rotation(rng).tolist(), gen.center(rng).tolist(),
                      gen.rounded(rng.uniform(-10, 10, (m, 3)), 2)]}
            for m in (3, 5, 4, 2)]


theta = sp.Symbol("theta")
t = sp.Matrix(sp.symbols("t1:4"))


def rotation_z_symbolic(angle):
    """The rotation about Z by ``angle``, as a sympy matrix."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


#: The symbols of the sympy part and where their sample points lie.
RANGES = {"theta": (-3.0, 3.0), "t1": (-5.0, 5.0), "t2": (-5.0, 5.0), "t3": (-5.0, 5.0)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


NOTEBOOK.part("ps3_rotation_z", "rotation_z", _cases_theta, Allclose(),
              book="rotations.html#orthogonality-and-the-determinant")
NOTEBOOK.part("ps3_rotation_from_axes", "rotation_from_axes", _cases_axes, Allclose(),
              book="rotations.html#a-rotation-from-three-axes")
NOTEBOOK.part("ps3_rotation_about_axis", "rotation_about_axis", _cases_axis, Allclose(),
              book="rotations.html#sec-axis-angle")
NOTEBOOK.part("ps3_is_rotation", "is_rotation", _cases_is_rotation, Allclose(),
              credit="balanced",
              book="rotations.html#sec-reflections")
NOTEBOOK.part("ps3_world_to_camera", "world_to_camera", _cases_RC, Projective(),
              book="extrinsics.html#subtract-the-centre-then-rotate")
NOTEBOOK.part("ps3_camera_to_world", "camera_to_world", _cases_RC, Projective(),
              book="extrinsics.html#inverting-it-camera-to-world")
NOTEBOOK.part("ps3_to_camera_coordinates", "to_camera_coordinates", _cases_to_camera,
              Allclose(),
              book="extrinsics.html#subtract-the-centre-then-rotate")
NOTEBOOK.part("ps3_opengl_view", "opengl_view_matrix", _cases_RC, Projective(),
              book="conventions.html#the-conventions-side-by-side")
NOTEBOOK.sympy_part("ps3_inverse_symbolic", "G_inverse",
                    sp.Matrix(sp.BlockMatrix([[rotation_z_symbolic(theta).T, t],
                                              [sp.zeros(1, 3), sp.ones(1, 1)]])),
                    _cases_symbolic, symbolic=RANGES,
                    book="extrinsics.html#inverting-it-camera-to-world")
