"""The one base class of the errors a user's input causes.

Every error tfgyro raises for bad input (a file, a column, a row, a parameter, a coefficient) is a
`TfgyroError`. Its message names what is wrong and the fix in the library's own words; its fields say
where (``file``, ``row``, ``column``, ``term``) and which argument of the call would mend it
(``parameter``). A front end (the command line) adds its own hint from ``parameter``; the library
never names a command-line flag. Any other exception is a bug in tfgyro.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["TfgyroError"]


class TfgyroError(Exception):
    """An error caused by the user's input, with where it is and what would mend it.

    Parameters
    ----------
    message : str
        What is wrong and the fix, one sentence; the file, when known, is prefixed by `__str__`.
    file : str or pathlib.Path, optional
        The file that holds the problem.
    row : int, optional
        The 1-based data row (the header is not counted).
    column : str, optional
        The column of a log.
    term : str, optional
        The error-model term (a key of `tfgyro.errormodel.TERMS`).
    parameter : str, optional
        The argument of the library call that would mend it (``"units"``, ``"mapping"``, ``"fs"`` …).
    suggestion : str, optional
        A value of ``parameter`` that would mend it (``"gyro=deg/h"``).

    Examples
    --------
    >>> err = TfgyroError("column 'gyro_dps' is missing", file="a.csv", column="gyro_dps")
    >>> str(err)
    "a.csv: column 'gyro_dps' is missing"
    """

    def __init__(self, message: str, *, file: str | Path | None = None, row: int | None = None,
                 column: str | None = None, term: str | None = None, parameter: str | None = None,
                 suggestion: str | None = None):
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.row, self.column, self.term, self.parameter = row, column, term, parameter
        self.suggestion = suggestion

    def __str__(self) -> str:
        """Return the message, prefixed by the file when there is one."""
        if self.file and not self.message.startswith(self.file):
            return f"{self.file}: {self.message}"
        return self.message
