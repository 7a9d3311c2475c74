"""Every symbolic identity of the two notes holds; every erratum's printed form fails."""

import os
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from projective_camera import derivations as d

ROOT = Path(__file__).resolve().parent.parent
# The two lecture notes the course is built from, kept verbatim as test data so that every
# erratum's quote is checked against the text it quotes (COURSE_NOTES points elsewhere).
NOTES = Path(os.environ.get("COURSE_NOTES", ROOT / "tests" / "data" / "notes"))

IDENTITIES = d.all_identities()
ERRATA = d.errata()


def test_names_are_unique():
    names = [ident.name for ident in IDENTITIES]
    assert len(names) == len(set(names))


def test_enough_identities():
    # about fifty displayed equations in the two notes, several identities each
    assert len(IDENTITIES) >= 50


@pytest.mark.parametrize("ident", IDENTITIES, ids=lambda i: i.name)
def test_identity_holds(ident):
    assert ident.holds(), ident.latex()


@pytest.mark.parametrize("ident", IDENTITIES, ids=lambda i: i.name)
def test_identity_renders(ident):
    text = ident.latex()
    assert ("=" in text) or (r"\sim" in text)
    assert ident.note.startswith(("Note 1", "Note 2"))


@pytest.mark.parametrize("err", ERRATA, ids=lambda err: err.name)
def test_erratum_correction_holds(err):
    assert err.right.holds(), err.right.latex()


@pytest.mark.parametrize(
    "err", [err for err in ERRATA if err.wrong is not None], ids=lambda err: err.name
)
def test_erratum_as_printed_fails(err):
    assert not err.wrong.holds(), err.wrong.latex()


def test_both_notes_covered():
    notes = {ident.note.split(",")[0] for ident in IDENTITIES}
    assert notes == {"Note 1", "Note 2"}


def test_projective_equality_rejects_zero_and_shape():
    assert not d.projectively_equal(d.vector(0, 0, 0), d.vector(0, 0, 0))
    assert not d.projectively_equal(d.vector(1, 2, 3), d.vector(1, 2, 3, 1))
    assert d.projectively_equal(d.vector(1, 2, 3), d.vector(-2, -4, -6))


def test_e_rejects_point_at_infinity():
    with pytest.raises(ValueError, match="infinity"):
        d.e(d.vector("a", "b", 0))


def test_holds_rejects_unknown_relation():
    with pytest.raises(ValueError, match="relation"):
        d.Identity("bad", sp.Integer(1), sp.Integer(1), "Note 1", relation="<").holds()


def test_show_returns_math():
    math = d.show(*d.translation_3d())
    assert r"\begin{bmatrix}" in math.data


def test_show_states_the_assumptions_next_to_the_identity():
    ident = next(i for i in IDENTITIES if i.assumptions and "_" in i.assumptions)
    text = d.show(ident).data
    assert r"\text{assuming: " in text
    # undo the math-mode escapes of '_' and the assumptions read as written
    assert ident.assumptions in text.replace(r"}\_\text{", "_"), (ident.assumptions, text)
    plain = next(i for i in IDENTITIES if not i.assumptions)
    assert "assuming" not in d.show(plain).data


def test_show_raises_on_false_identity():
    bad = d.Identity("bad", sp.Integer(1), sp.Integer(2), "Note 1")
    with pytest.raises(AssertionError, match="bad"):
        d.show(bad)


def test_every_displayed_equation_is_checked():
    names = {ident.name for ident in IDENTITIES}
    for note, section, equation, ids in d.NOTE_EQUATIONS:
        assert ids, (note, section, equation)
        missing = [name for name in ids if name not in names]
        assert not missing, (note, section, equation, missing)


def test_every_identity_belongs_to_an_equation():
    used = {name for *_, ids in d.NOTE_EQUATIONS for name in ids}
    assert {ident.name for ident in IDENTITIES} <= used


def test_display_latex_has_statement_or_sides():
    for ident in IDENTITIES:
        text = d.display_latex(ident)
        assert text and (not ident.statement or text.startswith(ident.statement))


def test_erratum_kinds_and_lines():
    for err in ERRATA:
        assert err.kind in ("error", "remark"), err.name
        assert err.lines.startswith(("note 1", "note 2")), err.name
        assert err.lines.count("note") == len(err.quotes), err.name
    assert len({err.name for err in ERRATA}) == len(ERRATA)


def _note_lines(note: int) -> list[str]:
    path = NOTES / d.NOTE_FILES[note]
    if not path.is_file():
        pytest.fail(f"note {note} is missing: {path} (set COURSE_NOTES to its directory)")
    return path.read_text(encoding="utf-8").splitlines()


@pytest.mark.parametrize("err", ERRATA, ids=lambda err: err.name)
def test_erratum_quotes_the_note_verbatim_at_its_lines(err):
    notes = {1: _note_lines(1), 2: _note_lines(2)}
    for quote in err.quotes:
        assert quote.found_in(notes[quote.note]), (err.name, quote.where(), quote.text)
        assert quote.where() in err.stated, err.name


def test_quote_is_not_found_elsewhere_or_paraphrased():
    lines = _note_lines(2)
    quote = next(q for q in d.errata()[1].quotes)  # n2_shapes, line 113
    assert quote.found_in(lines)
    assert not d.Quote(2, quote.line + 1, quote.text).found_in(lines)
    assert not d.Quote(2, quote.line, quote.text.replace("3\u00d74", "3x4")).found_in(lines)


def test_erratum_kind_and_quotes_are_checked():
    quote = (d.Quote(1, 1, "Last class"),)
    with pytest.raises(ValueError, match="kind"):
        d.Erratum("bad", "Note 1", quote, "", IDENTITIES[0], kind="typo")
    with pytest.raises(ValueError, match="quotes"):
        d.Erratum("bad", "Note 1", (), "", IDENTITIES[0])
    with pytest.raises(ValueError, match="note"):
        d.Quote(3, 1, "x")


def test_registry_is_built_once():
    first = d.find_identity("n2_canonical_Pi_h_e")
    assert d.find_identity("n2_canonical_Pi_h_e") is first
    assert d.identities_by_name()["n2_canonical_Pi_h_e"] is first
    # callers get their own containers, so mutating one cannot corrupt the registry
    d.all_identities().clear()
    assert len(d.all_identities()) == len(IDENTITIES)


def test_a_name_used_twice_is_refused():
    from projective_camera.derivations.registry import _by_name

    def chapter():
        return (d.Identity("twice", sp.Integer(1), sp.Integer(1), "Note 1"),)

    assert list(_by_name((chapter,))) == ["twice"]
    with pytest.raises(ValueError, match="two identities are called 'twice'"):
        _by_name((chapter, chapter))


def test_find_identity_knows_false_statements_and_rejects_unknown():
    assert not d.find_identity("n1_reflection_det_as_rotation").holds()
    with pytest.raises(KeyError):
        d.find_identity("no_such_identity")


def test_statements_live_with_their_identities():
    # every long identity carries the note's form itself (no side table)
    long = [i for i in IDENTITIES if len(i.latex()) > d.DISPLAY_LIMIT]
    assert all(i.statement for i in long), [i.name for i in long if not i.statement]


BEYOND = list(d.beyond_identities().values())


@pytest.mark.parametrize("ident", BEYOND, ids=lambda i: i.name)
def test_beyond_identity_holds(ident):
    assert ident.holds(), ident.latex()
    assert ident.note.startswith("Beyond the notes")
    assert ident.kind in d.KINDS


def test_identity_kinds():
    assert {i.kind for i in IDENTITIES} <= set(d.KINDS)
    with pytest.raises(ValueError, match="kind"):
        d.Identity("bad", sp.Integer(1), sp.Integer(1), "Note 1", kind="guess")


# The proofs a review found proving nothing (K^-1 (K x) = x, a value divided by itself, a
# number typed twice, an angle defined from the conclusion) or a special case only (one
# pose, a pixel with third coordinate 1, a sufficient condition read as an iff), each with
# the symbols its general statement is about. A statement that does not contain them is
# not general in them; one that survives changing one of them on one side only holds
# whatever that quantity is, so it says nothing about it.
GENERAL_IN = {
    "b_field_of_view": ("theta", "p_x", "alpha_x"),
    "n2_canonical_on_unit_plane": ("X_1", "X_3"),
    "n2_canonical_from_pixels": ("xi_1", "c_{01}", "s_1", "f"),
    "erratum_sensor_centre": ("W",),
    "b_affine_limit": ("t", "d_0", "C_x", "a"),       # a, b, c, d: any rotation
    "b_dlt_third_row_dependent": ("x_1", "x_3", "p_11", "X"),
    "b_principal_axis_sign": ("lambda", "alpha_x", "a"),
    "b_affine_rank_3": ("m_11", "m_13", "m_23"),
}
ONE_SIDED = {
    "b_field_of_view": "theta",
    "n2_canonical_on_unit_plane": "X_3",
    "n2_canonical_from_pixels": "c_{01}",
    "erratum_sensor_centre": "W",
    "b_affine_limit": "C_x",
    "b_principal_axis_sign": "alpha_x",
    "b_affine_rank_3": "m_13",
}


def _identity(name):
    rights = {err.right.name: err.right for err in ERRATA}
    return {**d.identities_by_name(), **d.beyond_identities(), **rights}[name]


def _symbols(ident):
    return {str(s): s for side in (ident.lhs, ident.rhs) for s in sp.sympify(side).free_symbols}


@pytest.mark.parametrize("name", sorted(GENERAL_IN))
def test_reviewed_proofs_are_general(name):
    ident = _identity(name)
    assert ident.kind == "proof" and ident.holds(), name
    missing = set(GENERAL_IN[name]) - set(_symbols(ident))
    assert not missing, f"{name} is not a statement about {sorted(missing)}"


@pytest.mark.parametrize("name", sorted(ONE_SIDED))
def test_reviewed_proofs_depend_on_what_they_are_about(name):
    ident = _identity(name)
    sym = _symbols(ident)[ONE_SIDED[name]]
    changed = d.Identity(name, sp.sympify(ident.lhs).subs(sym, sym + 1), ident.rhs, ident.note,
                         ident.relation)
    assert not changed.holds(), f"{name} holds whatever {sym} is: it assumes its conclusion"


def test_errata_are_fair_and_complete():
    errata = {err.name: err for err in ERRATA}
    # right under the note's own convention: remarks, with no false claim put in its mouth
    for name in ("n2_xi_equals_PX", "n1_extrinsic_words", "n1_extrinsic_order"):
        assert errata[name].kind == "remark" and errata[name].wrong is None, name
    # note 1 is careful about directions (its line 49); note 2's 'half-line' is the slip
    assert {q.note for q in errata["direction_sign"].quotes} == {2}
    # the slips a line-by-line reading found, each at its line, each corrected in code
    found = {"n1_line_without_origin": (1, 27), "n1_ray_of_the_limit": (1, 41),
             "n2_canonical_needs_X3": (2, 129), "n2_defined_up_to_scale": (2, 77),
             "n1_rank_needs_focal_length": (1, 133)}
    for name, (note, line) in found.items():
        err = errata[name]
        assert err.kind == "error" and err.right.holds(), name
        assert any(q.note == note and q.line == line for q in err.quotes), name
        assert err.wrong is None or not err.wrong.holds(), name


# The problem sets' model answers must teach the book's rules (camera_anatomy: a point is in
# front when sign(det M) w > 0; projection_matrix: affine = last row (0, 0, 0, 1), not just
# det M = 0). Their claims are read from the authoring files and checked here.
AUTHORING = ROOT / "exercises" / "authoring"


def _written_answer(assignment: str, grade_id: str) -> str:
    text = (AUTHORING / f"{assignment}.md").read_text(encoding="utf-8")
    start = text.index(f'"grade_id": "{grade_id}"')
    return text[start:text.index("=== END MARK SCHEME ===", start)]


def test_ps3_mirror_answer_follows_the_sign_det_M_w_rule():
    from projective_camera import camera as cam

    answer = _written_answer("ps3_rotations_extrinsics", "ps3_written_reflection")
    model, scheme = answer.split("=== BEGIN MARK SCHEME ===")
    P = np.diag([1.0, 1.0, -1.0]) @ np.eye(3, 4)
    X = np.array([0.0, 0.0, -5.0, 1.0])
    M = P[:, :3]
    w = (P @ X)[2]
    # the rule, the principal axis and the library agree: behind a camera looking along +Z
    assert np.sign(np.linalg.det(M)) * w < 0 and cam.point_depth(P, X) == -5.0
    assert np.allclose(np.linalg.det(M) * M[2], [0.0, 0.0, 1.0])
    assert "is behind it" in model and "in front of the mirrored camera" not in model
    assert "looks\nalong $+Z$" in model or "looks along $+Z$" in model
    # every argument the book teaches for front and back earns the point
    for argument in (r"\operatorname{sign}(\det\mathbf{M})\,w", r"\det(\mathbf{M})\,\mathbf{m}^3",
                     r"\mathbf{k}^T(\mathbf{X} - \mathbf{C})", r"\mu\det\mathbf{M}"):
        assert argument in scheme, argument


def test_ps4_affine_answer_says_why_it_is_affine():
    model = _written_answer("ps4_projection_matrix", "ps4_written_affine_camera")
    assert "$\\det\\mathbf{M} = 0$, so it is an affine camera" not in model
    assert "camera at infinity" in model and "last row is $(0, 0, 0, 1)$" in model


# --- Epipolar geometry (issue 20): registered with the added chapters' identities -------------

EPIPOLAR_NAMES = ["b_epipolar_constraint", "b_essential_constraint", "b_essential_gram",
                  "b_essential_eigenvalues", "b_pseudo_inverse_of_K_I_0",
                  "b_fundamental_from_projections"]


@pytest.mark.parametrize("name", EPIPOLAR_NAMES)
def test_epipolar_identities_are_registered_proofs_that_hold(name):
    ident = d.beyond_identities()[name]
    assert ident.kind == "proof" and ident.holds()


def test_epipolar_constraint_fails_with_the_wrong_transpose():
    # K2^-1 in place of K2^-T: the constraint no longer holds, so the proof has teeth.
    from projective_camera.derivations import epipolar as ep
    from projective_camera.derivations.core import general_matrix

    right = d.beyond_identities()["b_epipolar_constraint"]
    K1, K2 = ep._calibration(""), ep._calibration("'")
    R = general_matrix("r", 3, 3)
    t = ep._t()
    Xc = sp.Matrix(sp.symbols("X_1 X_2 X_3", real=True))
    wrong_F = K2.inv() * ep._cross_matrix(t) * R * K1.inv()
    wrong = (K2 * (R * Xc + t)).T * wrong_F * (K1 * Xc)
    assert right.holds()
    assert sp.cancel(wrong[0]) != 0
