"""Every derivation in the order of the notes, and the registry of identities built once."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from . import beyond, calibration_practice, epipolar, hierarchy
from . import note1_camera as n1c
from . import note1_coordinates as n1
from . import note2 as n2
from .core import Identity

DERIVATIONS: tuple[Callable[[], tuple[Identity, ...]], ...] = (
    n1.translation_3d,
    n1.rotation_block_3d,
    n1.scaling_3d,
    n1.homogeneous_line,
    n1.scale_commutes_with_matrix,
    n1.approach_infinity,
    n1.transformations_at_infinity,
    n1.transformations_2d,
    n1.infinity_2d,
    n1c.rotation_rows,
    n1c.rotation_orthogonality,
    n1c.rotation_handedness,
    n1c.camera_axes_handedness,
    n1c.extrinsics,
    n1c.perspective_projection,
    n1c.projection_rank_nullspace,
    n1c.intrinsics,
    n1c.finite_projective_camera,
    n2.note2_intro,
    n2.note2_homogeneous,
    n2.note2_rigid,
    n2.note2_cameras,
    n2.canonical_projection,
    n2.canonical_camera,
    n2.canonical_statement,
)
"""Every derivation function, in the order of the notes."""

FALSE_STATEMENTS: tuple[Callable[[], Identity], ...] = (n1c.n1_reflection_det_as_rotation,)
"""Functions returning a false identity that an erratum shows; each is named after it."""


def _by_name(functions) -> dict[str, Identity]:
    """Map each name to the identity that one of ``functions`` returns, in order.

    A name used twice is an error: the second would silently replace the first, and a
    chapter citing it would show the wrong identity.
    """
    registry: dict[str, Identity] = {}
    for fn in functions:
        for ident in fn():
            if ident.name in registry:
                raise ValueError(f"two identities are called {ident.name!r}")
            registry[ident.name] = ident
    return registry


@cache
def _registry() -> dict[str, Identity]:
    # Building every identity costs about half a second of sympy; the book asks for
    # the registry in every chapter and errata() asks for single identities, so it
    # is built once per process.  Identity is frozen, so sharing is safe.
    return _by_name(DERIVATIONS)


def all_identities() -> list[Identity]:
    """Return every identity of :data:`DERIVATIONS`, in order (a new list each call).

    Examples
    --------
    >>> len(all_identities()) > 50
    True

    """
    return list(_registry().values())


def identities_by_name() -> dict[str, Identity]:
    """Return a dict name -> Identity of all identities (a new dict each call).

    Examples
    --------
    >>> identities_by_name()["n2_rotation_det"].holds()
    True

    """
    return dict(_registry())


def find_identity(name: str) -> Identity:
    """Return the identity called ``name``.

    Also knows the false statements of :data:`FALSE_STATEMENTS` (used by the errata),
    which are not part of :data:`DERIVATIONS`.

    Raises
    ------
    KeyError
        If there is no identity of that name.

    Examples
    --------
    >>> find_identity("n1_translation_3d").name
    'n1_translation_3d'

    """
    registry = _registry()
    if name in registry:
        return registry[name]
    for fn in FALSE_STATEMENTS:
        if fn.__name__ == name:
            return fn()
    raise KeyError(name)


@cache
def _beyond() -> dict[str, Identity]:
    chapters = beyond.BEYOND + epipolar.EPIPOLAR + calibration_practice.CALIBRATION_PRACTICE
    chapters += hierarchy.HIERARCHY
    registry = _by_name(chapters)
    clash = registry.keys() & _registry().keys()
    if clash:
        raise ValueError(f"names used twice: {sorted(clash)}")
    return registry


def beyond_identities() -> dict[str, Identity]:
    """Return name -> Identity for the book's added chapters (not the notes' equations).

    Built once per process, like the notes' registry; a new dict each call.

    Examples
    --------
    >>> beyond_identities()["b_K_R_t"].holds()
    True

    """
    return dict(_beyond())
