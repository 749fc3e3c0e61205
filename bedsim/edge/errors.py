"""Errors that reach the user as a short message and exit status 2.

Everything the user can get wrong (a case file, a ``--set`` override, an input
NetCDF file) raises :class:`InputError`; the CLI prints ``str(err)`` (at most
three lines, no traceback) and exits with status 2. Nothing else in the
package should raise it for internal faults.
"""

from __future__ import annotations


class InputError(Exception):
    """A problem with user input, located by file and key.

    Parameters
    ----------
    file : str or None
        The file at fault (case file, bed file), or ``"--set"`` for an override.
    key : str or None
        Dotted key path (``grains.mean``) or a line/variable name.
    message : str
        One short sentence saying what is wrong and what is allowed.
    """

    def __init__(self, file: str | None, key: str | None, message: str):
        self.file = file
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ": ".join(p for p in (self.file, self.key) if p)
        text = f"{where}: {self.message}" if where else self.message
        # The CLI promises at most three lines.
        lines = text.splitlines() or [""]
        return "\n".join(lines[:3])
