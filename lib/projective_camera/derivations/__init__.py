"""Symbolic derivations of every displayed equation of the two lecture notes.

The course follows two lecture notes: *note 1* ("Homogeneous coordinates", the
course's first note, on homogeneous coordinates, transformations, points at
infinity, rotations, extrinsics, the projection matrix and the intrinsic
parameters) and *note 2* (Carlo Tomasi, "Perspective Projection in Homogeneous
Coordinates", on two cameras, the rigid transformation G, the canonical
projection and the canonical camera).

Every derivation function returns a tuple of :class:`Identity` objects, one per
displayed equation (or per claim of the surrounding prose), with the two sides
built in sympy and, where those are long, the note's own form of the statement.
``Identity.holds()`` decides the identity symbolically; ``tests/test_derivations.py``
asserts it for every identity, and the book displays the same objects, so a wrong
formula fails a test and the build rather than a reader.  :func:`errata` collects
the places where the notes are wrong or ambiguous.

The package is course material, not part of the numerical library: importing
``projective_camera`` does not import it (nor sympy).

Modules
-------
core
    ``Identity``, ``Erratum``, the symbolic building blocks (``h``, ``e``, ...) and
    the display helpers (``show``, ``display_latex``).
common
    Symbols, section labels and block matrices shared by the notes' modules.
note1_coordinates, note1_camera, note2
    The derivations, in the order of the notes.
registry
    ``DERIVATIONS`` and the registry of identities, built once per process.
beyond
    Facts the notes do not state (anatomy of P, back-projection, conventions, lines
    and vanishing points, affine cameras, RQ, the DLT), for the book's added chapters.
index
    ``NOTE_EQUATIONS``: each displayed equation of the notes -> its identities.
notes_errata
    ``errata()``, one function per erratum.
"""

from .core import (
    DISPLAY_LIMIT,
    KINDS,
    NOTE_FILES,
    Erratum,
    Identity,
    Quote,
    display_latex,
    e,
    general_matrix,
    h,
    product,
    projectively_equal,
    rotation_from_quaternion,
    show,
    vector,
)
from .index import NOTE_EQUATIONS
from .note1_camera import (
    camera_axes_handedness,
    extrinsics,
    finite_projective_camera,
    intrinsics,
    perspective_projection,
    projection_rank_nullspace,
    rotation_handedness,
    rotation_orthogonality,
    rotation_rows,
)
from .note1_coordinates import (
    approach_infinity,
    homogeneous_line,
    infinity_2d,
    rotation_block_3d,
    scale_commutes_with_matrix,
    scaling_3d,
    transformations_2d,
    transformations_at_infinity,
    translation_3d,
)
from .note2 import (
    canonical_camera,
    canonical_projection,
    canonical_statement,
    note2_cameras,
    note2_homogeneous,
    note2_intro,
    note2_rigid,
)
from .notes_errata import errata
from .registry import (
    DERIVATIONS,
    all_identities,
    beyond_identities,
    find_identity,
    identities_by_name,
)

__all__ = [
    "Identity",
    "Erratum",
    "Quote",
    "NOTE_FILES",
    "h",
    "e",
    "vector",
    "projectively_equal",
    "general_matrix",
    "rotation_from_quaternion",
    "DERIVATIONS",
    "all_identities",
    "identities_by_name",
    "beyond_identities",
    "find_identity",
    "errata",
    "NOTE_EQUATIONS",
    "DISPLAY_LIMIT",
    "KINDS",
    "display_latex",
    "product",
    "show",
    # the derivations, in the order of DERIVATIONS
    "translation_3d",
    "rotation_block_3d",
    "scaling_3d",
    "homogeneous_line",
    "scale_commutes_with_matrix",
    "approach_infinity",
    "transformations_at_infinity",
    "transformations_2d",
    "infinity_2d",
    "rotation_rows",
    "rotation_orthogonality",
    "rotation_handedness",
    "camera_axes_handedness",
    "extrinsics",
    "perspective_projection",
    "projection_rank_nullspace",
    "intrinsics",
    "finite_projective_camera",
    "note2_intro",
    "note2_homogeneous",
    "note2_rigid",
    "note2_cameras",
    "canonical_projection",
    "canonical_camera",
    "canonical_statement",
]
