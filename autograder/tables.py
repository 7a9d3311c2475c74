"""The one fixed-width table printer behind the command line's tables.

``autograder grade``, ``status``, ``collect`` and ``db copy`` print their tables through
`format_rows`: columns two spaces apart, every column but the last padded to its width.
"""

from __future__ import annotations

from dataclasses import dataclass

GAP = "  "


@dataclass(frozen=True)
class Column:
    """One column of a table printed by `format_rows`.

    Parameters
    ----------
    header : str
        The column's title, aligned like its cells.
    align : {"<", ">"}
        Left or right alignment, as in a format specification.
    width : int, optional
        A fixed width: a longer cell overflows it and shifts only the rest of its own line.
        By default the column is as wide as the longest of its header and its cells.
    limit : int, optional
        A cell longer than this is cut to ``limit - 3`` characters followed by ``more``.
    more : str
        What follows a cut cell.

    """

    header: str = ""
    align: str = "<"
    width: int | None = None
    limit: int | None = None
    more: str = "..."

    def cut(self, cell) -> str:
        """Return the cell as text, cut as ``limit`` says.

        Parameters
        ----------
        cell : object
            The cell's value (written with ``str``).

        Returns
        -------
        str
            The text printed in the column (before padding).

        """
        text = str(cell)
        if self.limit is not None and len(text) > self.limit:
            return text[:self.limit - 3] + self.more
        return text


def format_rows(columns, rows, *, header: bool = True, rule: int = 0) -> str:
    """Format rows under their headers, one line per row.

    Parameters
    ----------
    columns : list of Column
        The columns, left to right.
    rows : iterable of sequence
        One sequence of cells per line, in the order of ``columns``.
    header : bool
        Whether the first line holds the headers.
    rule : int
        If not 0, a line of dashes follows the header, as long as the first column plus
        ``rule`` characters.

    Returns
    -------
    str
        The lines joined by newlines (no newline at the end). The last column is not
        padded; the others are, even when the last cell is empty.

    """
    cells = [[column.cut(cell) for column, cell in zip(columns, row, strict=True)]
             for row in rows]
    titles = [column.header if header else "" for column in columns]
    widths = [column.width if column.width is not None
              else max([len(title)] + [len(line[i]) for line in cells])
              for i, (column, title) in enumerate(zip(columns, titles, strict=True))]

    def line(texts):
        padded = [f"{text:{column.align}{width}}"
                  for text, column, width in zip(texts, columns, widths, strict=True)]
        return GAP.join(padded[:-1] + [texts[-1]])

    lines = [line(titles)] if header else []
    if rule:
        lines.append("-" * (widths[0] + rule))
    lines += [line(texts) for texts in cells]
    return "\n".join(lines)
