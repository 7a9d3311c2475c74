"""The ``Identity`` and ``Erratum`` types, the symbolic building blocks and the display helpers.

Points are column vectors here (sympy's natural layout); ``h`` appends a 1 and ``e``
divides by the last coordinate, as in the numerical library.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import sympy as sp


def vector(*entries) -> sp.Matrix:
    """Return a sympy column vector.

    Parameters
    ----------
    *entries : sympy expressions or str
        The entries; strings are turned into symbols.

    Returns
    -------
    v : sympy.Matrix, shape (len(entries), 1)

    Examples
    --------
    >>> vector("X", "Y", 1).T
    Matrix([[X, Y, 1]])

    """
    return sp.Matrix([sp.Symbol(x) if isinstance(x, str) else sp.sympify(x) for x in entries])


def h(v: sp.Matrix) -> sp.Matrix:
    """Return homogeneous coordinates of a Euclidean column vector (the notes' h).

    Parameters
    ----------
    v : sympy.Matrix, shape (n, 1)
        Euclidean coordinates.

    Returns
    -------
    hv : sympy.Matrix, shape (n + 1, 1)
        ``v`` with a 1 appended.

    Examples
    --------
    >>> h(vector("x", "y")).T
    Matrix([[x, y, 1]])

    """
    v = sp.Matrix(v)
    if v.shape[1] != 1:
        raise ValueError(f"h expects a column vector, got shape {v.shape}")
    return v.col_join(sp.Matrix([1]))


def e(v: sp.Matrix) -> sp.Matrix:
    """Return Euclidean coordinates of a homogeneous column vector (the notes' e).

    Parameters
    ----------
    v : sympy.Matrix, shape (n + 1, 1)
        Homogeneous coordinates whose last entry is not identically zero.

    Returns
    -------
    ev : sympy.Matrix, shape (n, 1)
        The first n entries divided by the last.

    Raises
    ------
    ValueError
        If the last entry is identically zero (a point at infinity has no
        Euclidean coordinates).

    Examples
    --------
    >>> e(vector("a", "b", "c")).T
    Matrix([[a/c, b/c]])

    """
    v = sp.Matrix(v)
    if v.shape[1] != 1 or v.shape[0] < 2:
        raise ValueError(f"e expects a column vector of length >= 2, got shape {v.shape}")
    last = v[-1]
    if sp.simplify(last) == 0:
        raise ValueError("e is undefined for a point at infinity (last coordinate 0)")
    return sp.Matrix([sp.cancel(x / last) for x in v[:-1]])


def general_matrix(name: str, rows: int, cols: int) -> sp.Matrix:
    """Return a matrix of independent symbols ``name_ij`` (1-based indices).

    Examples
    --------
    >>> general_matrix("m", 2, 2)
    Matrix([
    [m_11, m_12],
    [m_21, m_22]])

    """
    return sp.Matrix(rows, cols, lambda i, j: sp.Symbol(f"{name}_{i + 1}{j + 1}"))


def rotation_from_quaternion(a, b, c, d) -> sp.Matrix:
    """Return the rotation matrix of the (not necessarily unit) quaternion a + bi + cj + dk.

    Every rotation of 3D space arises this way, so an identity proved for this
    matrix with symbolic ``a, b, c, d`` holds for every rotation.  Dividing by
    ``a**2 + b**2 + c**2 + d**2`` makes the matrix orthonormal for every
    nonzero quaternion, which keeps the algebra rational (no trigonometry).

    Returns
    -------
    R : sympy.Matrix, shape (3, 3)

    Examples
    --------
    >>> rotation_from_quaternion(1, 0, 0, 0)
    Matrix([
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1]])

    """
    q2 = a**2 + b**2 + c**2 + d**2
    m = sp.Matrix(
        [
            [a**2 + b**2 - c**2 - d**2, 2 * (b * c - a * d), 2 * (b * d + a * c)],
            [2 * (b * c + a * d), a**2 - b**2 + c**2 - d**2, 2 * (c * d - a * b)],
            [2 * (b * d - a * c), 2 * (c * d + a * b), a**2 - b**2 - c**2 + d**2],
        ]
    )
    return m / q2


def product(*factors) -> sp.MatMul:
    """Return the unevaluated matrix product of ``factors`` (displayed as the notes write it).

    :meth:`Identity.holds` evaluates it with ``doit()``.

    Examples
    --------
    >>> product(sp.eye(2), vector("x", "y")).doit()
    Matrix([
    [x],
    [y]])

    """
    return sp.MatMul(
        *[sp.ImmutableMatrix(f) if isinstance(f, sp.MatrixBase) else f for f in factors],
        evaluate=False,
    )


def _evaluate(side):
    if isinstance(side, sp.MatrixExpr):
        return sp.Matrix(side.doit())
    return side


def _is_zero(expr) -> bool:
    expr = sp.sympify(expr)
    if expr == 0:
        return True
    if sp.cancel(sp.together(sp.expand(expr))) == 0:
        return True
    return sp.simplify(expr) == 0


def projectively_equal(a: sp.Matrix, b: sp.Matrix) -> bool:
    """Decide ``a ~ b``: both nonzero and ``a = alpha b`` for some ``alpha != 0``.

    Two column vectors are proportional exactly when every 2x2 minor of the
    matrix ``[a | b]`` vanishes; neither may be the zero vector.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> projectively_equal(vector(x, y, 1), vector(2 * x, 2 * y, 2))
    True
    >>> projectively_equal(vector(1, 0, 0), vector(0, 1, 0))
    False

    """
    a, b = sp.Matrix(a), sp.Matrix(b)
    if a.shape != b.shape or a.shape[1] != 1:
        return False
    if all(_is_zero(x) for x in a) or all(_is_zero(x) for x in b):
        return False
    n = a.shape[0]
    return all(_is_zero(a[i] * b[j] - a[j] * b[i]) for i in range(n) for j in range(i + 1, n))


def _latex(x) -> str:
    if isinstance(x, str):
        return x
    if isinstance(x, tuple):
        return r",\ ".join(_latex(v) for v in x)
    if isinstance(x, sp.MatMul):
        return " ".join(_latex(f) for f in x.args)
    return sp.latex(x, mat_delim="", mat_str="bmatrix")


#: The kinds of identity (see :class:`Identity`), in the order the book counts them.
KINDS = ("proof", "sample", "definition")


@dataclass(frozen=True)
class Identity:
    """One displayed equation (or claim) of a note, both sides in sympy.

    Parameters
    ----------
    name : str
        Unique identifier, ``n1_...`` for note 1 and ``n2_...`` for note 2.
    lhs, rhs : sympy expression, sympy.Matrix or sympy.Tuple
        The two sides.
    note : str
        Where the equation comes from and what it says.
    relation : {"=", "~"}, optional (default: "=")
        ``"="`` asks for equality (entrywise for matrices); ``"~"`` for
        projective equality of two column vectors (see
        :func:`projectively_equal`).
    assumptions : str, optional (default: "")
        Conditions under which the identity is claimed, for the reader.
    statement : str, optional (default: "")
        The identity as the note writes it, in LaTeX, shown by :func:`show` when the
        two computed sides are too long to be read (the sides are still what
        ``holds()`` compares).
    kind : {"proof", "sample", "definition"}, optional (default: "proof")
        What ``holds()`` establishes. ``"proof"``: the identity for all values of
        its symbols (every assumption encoded in the symbols' sympy assumptions or
        in a parametrisation that covers all cases, such as a symbolic quaternion
        for every rotation). ``"sample"``: a check on particular numbers only.
        ``"definition"``: a restatement of how a symbol or matrix is defined,
        which SymPy can only confirm, not derive.

    """

    name: str
    lhs: object
    rhs: object
    note: str
    relation: str = "="
    assumptions: str = field(default="")
    statement: str = field(default="")
    kind: str = field(default="proof")

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")

    def holds(self) -> bool:
        """Return True when the identity holds symbolically.

        Examples
        --------
        >>> x = sp.Symbol("x")
        >>> Identity("square", (x + 1) ** 2, x**2 + 2 * x + 1, "binomial").holds()
        True

        """
        lhs, rhs = _evaluate(self.lhs), _evaluate(self.rhs)
        if self.relation == "~":
            return projectively_equal(lhs, rhs)
        if self.relation != "=":
            raise ValueError(f"relation must be '=' or '~', got {self.relation!r}")
        if isinstance(lhs, sp.MatrixBase) or isinstance(rhs, sp.MatrixBase):
            if not (isinstance(lhs, sp.MatrixBase) and isinstance(rhs, sp.MatrixBase)):
                return False
            if lhs.shape != rhs.shape:
                return False
            return all(_is_zero(x) for x in (lhs - rhs))
        if isinstance(lhs, sp.Tuple) or isinstance(rhs, sp.Tuple):
            return sp.Tuple(*lhs) == sp.Tuple(*rhs)
        return _is_zero(sp.sympify(lhs) - sp.sympify(rhs))

    def latex(self) -> str:
        r"""Return LaTeX for ``lhs relation rhs``.

        Examples
        --------
        >>> x = sp.Symbol("x")
        >>> Identity("t", x, x, "trivial").latex()
        'x = x'

        """
        rel = r"\sim" if self.relation == "~" else "="
        return f"{_latex(self.lhs)} {rel} {_latex(self.rhs)}"

    def _repr_latex_(self) -> str:
        if not self.assumptions:
            return f"$\\displaystyle {self.latex()}$"
        body = self.latex() + _assuming(self)
        return f"$\\displaystyle \\begin{{gathered}} {body} \\end{{gathered}}$"


#: The notes' text files, as the course's seeds directory names them (note 1, note 2).
NOTE_FILES = {1: "000_d92ded87124238d5.txt", 2: "001_5341f5e5e620650b.txt"}


def _squeeze(text: str) -> str:
    # Compare quotes with the note modulo whitespace and math delimiters: the note writes
    # some formulas bare (\mathbf{x}) and displays others between $$, and a quote puts
    # every formula between single $ so that the book can typeset it.
    return re.sub(r"[\s$]+", "", text)


@dataclass(frozen=True)
class Quote:
    """A verbatim passage of a note, with the line(s) of the note's text it is on.

    Parameters
    ----------
    note : {1, 2}
        Which note.
    line : int
        The (1-based) line of the note's text where the passage is.
    text : str
        The passage, verbatim modulo whitespace and ``$`` math delimiters (a formula the
        note writes bare or between ``$$`` is put between ``$``); ``[...]`` marks an
        omission.
    last : int or None, optional (default: None)
        The last line, when the passage runs over several lines.

    Examples
    --------
    >>> Quote(1, 63, "scale").where()
    'note 1, line 63'
    >>> Quote(2, 141, "x", last=143).where()
    'note 2, lines 141-143'

    """

    note: int
    line: int
    text: str
    last: int | None = None

    def __post_init__(self):
        if self.note not in NOTE_FILES:
            raise ValueError(f"note must be 1 or 2, got {self.note!r}")
        if self.line < 1 or (self.last is not None and self.last < self.line):
            raise ValueError(f"bad line range {self.line}-{self.last}")

    def where(self) -> str:
        """Return ``"note N, line L"`` (or ``"lines L-M"``)."""
        if self.last is None or self.last == self.line:
            return f"note {self.note}, line {self.line}"
        return f"note {self.note}, lines {self.line}-{self.last}"

    def found_in(self, note_lines: list[str]) -> bool:
        """Return True when the passage is on its lines of the note.

        Parameters
        ----------
        note_lines : list of str
            The note's text split into lines (``note_lines[0]`` is line 1).

        Examples
        --------
        >>> Quote(1, 2, "the  $b$ [...] d").found_in(["a", "the b c d", "e"])
        True
        >>> Quote(1, 1, "the b").found_in(["a", "the b c d", "e"])
        False

        """
        last = self.line if self.last is None else self.last
        if last > len(note_lines):
            return False
        text = _squeeze("".join(note_lines[self.line - 1 : last]))
        start = 0
        for piece in self.text.split("[...]"):
            piece = _squeeze(piece)
            at = text.find(piece, start)
            if at < 0:
                return False
            start = at + len(piece)
        return True


@dataclass(frozen=True)
class Erratum:
    """A place where a note is wrong, inconsistent or ambiguous.

    Parameters
    ----------
    name : str
        Unique identifier.
    where : str
        Note and section.
    quotes : tuple of Quote
        What the note says, verbatim, each passage with its line in the note.
    correction : str
        What is true (LaTeX allowed between ``$``).
    right : Identity
        The corrected statement; ``right.holds()`` is True.
    wrong : Identity or None, optional (default: None)
        The claim the note makes, where it can be written as an identity;
        ``wrong.holds()`` is False.  None when the note's words cannot be written
        as one (an identity the note never states is not put in its mouth).
    kind : {"error", "remark"}, optional (default: "error")
        ``"error"``: the note says something false or inconsistent.
        ``"remark"``: the mathematics is right and only the wording or the notation
        can mislead (an overloaded symbol, words in an unusual order).

    """

    name: str
    where: str
    quotes: tuple[Quote, ...]
    correction: str
    right: Identity
    wrong: Identity | None = None
    kind: str = "error"

    def __post_init__(self):
        if self.kind not in ("error", "remark"):
            raise ValueError(f"kind must be 'error' or 'remark', got {self.kind!r}")
        if not self.quotes or not all(isinstance(q, Quote) for q in self.quotes):
            raise ValueError(f"{self.name}: an erratum quotes the note (a tuple of Quote)")

    @property
    def stated(self) -> str:
        """The quoted passages, each followed by its line: what the note says."""
        return "; ".join(f"\u201c{q.text}\u201d ({q.where()})" for q in self.quotes)

    @property
    def lines(self) -> str:
        """Where the quoted passages are, e.g. ``"note 1, line 63; note 2, line 111"``."""
        return "; ".join(q.where() for q in self.quotes)


#: Computed sides longer than this (characters of LaTeX) are not displayed by show().
DISPLAY_LIMIT = 700


def display_latex(ident: Identity, expanded: bool = True) -> str:
    r"""Return the LaTeX that :func:`show` displays for one identity.

    The two computed sides when there is no ``statement``; otherwise the note's
    form (``statement``) followed by the computed sides when they are short, or
    by a remark that SymPy compared the expanded sides.

    Parameters
    ----------
    ident : Identity
        The identity.
    expanded : bool, optional (default: True)
        Show short computed sides under the statement; ``False`` shows the remark
        instead, for identities whose expansion is short in characters but too wide
        for a page (long sums in every row of a matrix).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> display_latex(Identity("t", x, x, "trivial", statement="x = x"))
    'x = x \\\\ \\text{SymPy: }\\ x = x'
    >>> display_latex(Identity("t", x, x, "trivial", statement="x = x"), expanded=False)
    'x = x \\\\ \\small\\text{(both sides expanded and compared by SymPy)}'

    """
    computed = ident.latex()
    if not ident.statement:
        return computed
    if expanded and len(computed) <= DISPLAY_LIMIT:
        return ident.statement + r" \\ \text{SymPy: }\ " + computed
    return ident.statement + r" \\ \small\text{(both sides expanded and compared by SymPy)}"


def show(*identities: Identity, expanded: bool = True):
    """Assert that every identity holds and return them for display in a notebook.

    Returns an IPython ``Math`` object (imported lazily, so this module does
    not depend on IPython) showing the identities one per line, as given by
    :func:`display_latex` (with ``expanded``), each followed by its kind (proof,
    sample or definition) and, on the line below, by its ``assumptions`` when it has
    any.

    Raises
    ------
    AssertionError
        If an identity does not hold; the message names it.

    """
    from IPython.display import Math

    for ident in identities:
        assert ident.holds(), f"identity {ident.name!r} does not hold: {ident.latex()}"
    lines = r" \\[8pt] ".join(
        display_latex(i, expanded) + r" \quad {\small\textsf{[" + i.kind + "]}}" + _assuming(i)
        for i in identities
    )
    # "{}" first: a line that begins with "[" would be read as gathered's optional argument
    return Math(r"\begin{gathered} {}" + lines + r" \end{gathered}")


_TEXT_ESCAPES = {"\\": r"\backslash ", "{": r"\{", "}": r"\}", "#": r"\#", "%": r"\%",
                 "&": r"\&", "$": r"\$", "_": r"\_", "^": r"\hat{}", "~": r"\sim "}


def _assuming(ident: Identity) -> str:
    r"""Return the line under an identity that states its assumptions (or "").

    A proof holds only under its assumptions, so the reader sees them next to it.

    Examples
    --------
    >>> _assuming(Identity("t", 1, 1, "trivial", assumptions="w != 0, x_1 > 0"))
    ' \\\\ {\\small\\text{assuming: w != 0, x}\\_\\text{1 > 0}}'

    """
    if not ident.assumptions:
        return ""
    # characters that TeX's text mode (and MathJax's) does not take literally are set in
    # math mode between two pieces of text
    text = "".join(
        "}" + _TEXT_ESCAPES[c] + r"\text{" if c in _TEXT_ESCAPES else c
        for c in ident.assumptions
    )
    return r" \\ {\small\text{assuming: " + text + "}}"
