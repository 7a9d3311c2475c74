"""Reference mathematics of the course: homogeneous coordinates and the projective camera.

One module per concept (``homogeneous``, ``transforms``, ``rotations``, ``extrinsics``,
``intrinsics``, ``camera``, ``canonical``); their public functions are
re-exported here. ``projective_camera.derivations`` (sympy) is not imported by this package so
that importing the numerical library stays fast: import it explicitly.
"""

from __future__ import annotations

from .camera import (
    PRINCIPAL_PLANE_RTOL,
    camera_center,
    camera_center_homogeneous,
    canonical_projection,
    decompose_projection,
    point_depth,
    project,
    project_homogeneous,
    projection_from_calibration,
    projection_matrix,
)
from .canonical import (
    canonical_image_coordinates,
    pixels_from_canonical,
)
from .extrinsics import (
    center_in_second_frame,
    check_rigid_transform,
    extrinsic_factors,
    invert_rigid_transform,
    rigid_transform,
    world_to_camera,
)
from .homogeneous import (
    from_homogeneous,
    is_at_infinity,
    normalize_homogeneous,
    projectively_equal,
    to_homogeneous,
)
from .intrinsics import (
    calibration_from_focal_pixels,
    calibration_matrix,
    check_calibration_matrix,
    focal_matrix,
    perspective_projection_matrix,
    pixel_scaling_matrix,
    principal_point_matrix,
    sensor_matrix,
)
from .rotations import (
    check_rotation,
    is_reflection,
    is_rotation,
    rotation_from_axes,
    rotation_x,
    rotation_y,
    rotation_z,
)
from .transforms import (
    apply_transform,
    compose,
    homogeneous_from_linear,
    rotation_matrix_2d,
    scaling_matrix,
    shear_matrix_2d,
    shear_matrix_3d,
    translation_matrix,
)

__all__ = [
    "homogeneous",
    "transforms",
    "rotations",
    "extrinsics",
    "intrinsics",
    "camera",
    "canonical",
    "to_homogeneous",
    "from_homogeneous",
    "is_at_infinity",
    "projectively_equal",
    "normalize_homogeneous",
    "translation_matrix",
    "scaling_matrix",
    "shear_matrix_2d",
    "shear_matrix_3d",
    "rotation_matrix_2d",
    "homogeneous_from_linear",
    "compose",
    "apply_transform",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "rotation_from_axes",
    "is_rotation",
    "is_reflection",
    "check_rotation",
    "world_to_camera",
    "extrinsic_factors",
    "rigid_transform",
    "center_in_second_frame",
    "invert_rigid_transform",
    "check_rigid_transform",
    "calibration_matrix",
    "calibration_from_focal_pixels",
    "perspective_projection_matrix",
    "pixel_scaling_matrix",
    "principal_point_matrix",
    "focal_matrix",
    "sensor_matrix",
    "check_calibration_matrix",
    "canonical_projection",
    "projection_matrix",
    "projection_from_calibration",
    "project_homogeneous",
    "project",
    "point_depth",
    "camera_center",
    "camera_center_homogeneous",
    "decompose_projection",
    "PRINCIPAL_PLANE_RTOL",
    "canonical_image_coordinates",
    "pixels_from_canonical",
]

from . import (  # the modules themselves, after their functions
    camera,
    canonical,
    extrinsics,
    homogeneous,
    intrinsics,
    rotations,
    transforms,
)
