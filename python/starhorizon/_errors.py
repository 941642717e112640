"""The package's exceptions: every error of the C++ library, with the CLI's message, code and exit
status (the rules are the library's, ``starhorizon/frontend/``: the bindings raise these).

Each is a :class:`StarhorizonError` and also the built-in exception it is, so that Python's own
``except`` clauses catch it: bad input is a ``ValueError`` (:class:`StarhorizonValueError`), a
file that cannot be read an ``OSError`` (:class:`StarhorizonOSError`; one that does not exist a
``FileNotFoundError``, :class:`StarhorizonFileNotFoundError`), running out of memory a
``MemoryError``, a refused output a ``ValueError`` (:class:`OutputIsInputError`).
"""

from __future__ import annotations

import contextlib
import errno
import operator
import os
from typing import Iterator, Optional

# The codes of bad input: a value the library does not take (a deck's card, a scenario's key, an
# argument out of its domain, NaN where a number is needed).
_VALUE_CODES = frozenset({"bad_input", "non_finite_input", "invalid_argument"})
_NOT_FOUND = os.strerror(errno.ENOENT)  # "No such file or directory", as the library's messages quote it


def _exit_status(code: str) -> int:
    from . import _core  # not at import time: _core imports this module as it starts

    return _core.exit_status_for_code(code)


class StarhorizonError(Exception):
    """An error of the starhorizon library, with the CLI's message and code.

    Attributes
    ----------
    message : str
        What the CLI prints on standard error, e.g. ``"flight.deck: card 17, field 4 (trunnion
        angle): 'x12.5' is not a number"`` (one line an error for a deck with several).
    code : str
        The error code's name: ``"bad_input"``, ``"io"``, ``"invalid_argument"``,
        ``"non_finite_input"``, ``"vehicle_inside_body"``, ``"star_along_radius"``,
        ``"star_occulted"``, ``"degenerate_geometry"``, ``"trunnion_out_of_range"``,
        ``"gimbal_lock"``, ``"not_converged"`` or ``"singular_matrix"``; ``"usage"`` for an
        output the command refuses (:class:`OutputIsInputError`); ``"internal"`` for any other
        failure of the library (out of memory: :class:`StarhorizonMemoryError`).
    exit_status : int
        The CLI's exit status for it: 1 for ``usage``, 2 for ``bad_input`` and ``io``, 4
        otherwise.
    """

    def __init__(self, message: str, code: str) -> None:
        super().__init__(message)
        self.message = message
        self.code = code
        self.exit_status = _exit_status(code)

    def __str__(self) -> str:  # the message, also for the OSError subclasses (not "[Errno 2] ...")
        return self.message

    def __reduce__(self):  # picklable: errors cross Dask workers
        return (type(self), (self.message, self.code))


class StarhorizonValueError(StarhorizonError, ValueError):
    """Bad input (codes ``"bad_input"``, ``"non_finite_input"``, ``"invalid_argument"``): a deck's
    card, a scenario's key or an argument the library does not take; also a ``ValueError``."""


class StarhorizonOSError(StarhorizonError, OSError):
    """A file that cannot be read (code ``"io"``, exit status 2); also an ``OSError``.
    ``filename`` is the file's path when the call knows it (else None)."""

    def __init__(self, message: str, code: str = "io", filename: Optional[str] = None) -> None:
        super().__init__(message, code)
        self.filename = filename

    def __reduce__(self):
        return (type(self), (self.message, self.code, self.filename))


class StarhorizonFileNotFoundError(StarhorizonOSError, FileNotFoundError):
    """A file that does not exist (code ``"io"``, exit status 2); also a ``FileNotFoundError``
    (``errno`` ``ENOENT``, ``filename`` its path when the call knows it)."""

    def __init__(self, message: str, code: str = "io", filename: Optional[str] = None) -> None:
        super().__init__(message, code, filename)
        self.errno = errno.ENOENT
        self.strerror = _NOT_FOUND


class StarhorizonMemoryError(StarhorizonError, MemoryError):
    """The library ran out of memory (a C++ ``std::bad_alloc``): code ``"internal"``, exit status
    4, as the CLI's ``starhorizon: out of memory``; also a :class:`MemoryError`."""


class OutputIsInputError(StarhorizonError, ValueError):
    """An output the command refuses to write, before anything is computed (the CLI's exit
    status 1, code ``"usage"``): one of its inputs (the deck, its EPHEMERIS file, the bundled
    data, ...), another of its outputs, or a second output on standard output."""


def library_error(message: str, code: str, out_of_memory: bool = False) -> StarhorizonError:
    """The exception for an error of the library (the bindings' translator calls this): the
    class of its code, which is also the built-in it is."""
    if out_of_memory:
        return StarhorizonMemoryError(message, code)
    if code == "usage":
        return OutputIsInputError(message, code)
    if code in _VALUE_CODES:
        return StarhorizonValueError(message, code)
    if code == "io":
        if message.endswith(_NOT_FOUND):  # the library quotes strerror(ENOENT)
            return StarhorizonFileNotFoundError(message, code)
        return StarhorizonOSError(message, code)
    return StarhorizonError(message, code)


def bad_input(message: str) -> StarhorizonValueError:
    """A ``bad_input`` error raised by the package's own checks (as the library's)."""
    return StarhorizonValueError(message, "bad_input")


@contextlib.contextmanager
def reading(path: str) -> Iterator[None]:
    """Around a call that reads the file `path`: a file error names it (``filename``), and is a
    :class:`StarhorizonFileNotFoundError` when there is no such file (the library's message kept:
    not every reader of the library quotes the reason)."""
    try:
        yield
    except StarhorizonOSError as e:
        if not isinstance(e, StarhorizonFileNotFoundError) and not os.path.exists(path):
            raise StarhorizonFileNotFoundError(e.message, e.code, path) from None
        if e.filename is None:
            e.filename = path
        raise


def whole_number(name: str, value, low: int, high: int) -> int:
    """`value` as a Python int from `low` to `high`: a whole number (Python's or NumPy's, not a
    bool, a float or a string), else StarhorizonValueError ``bad_input`` naming the argument."""
    if not isinstance(value, bool):
        try:
            number = operator.index(value)
        except TypeError:
            number = None
        if number is not None and low <= number <= high:
            return number
    raise bad_input(f"{name} {value!r} is not a whole number from {low} to {high}")
