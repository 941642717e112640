"""The package's exceptions: every error of the C++ library, with the CLI's message, code and exit
status (the rules are the library's, ``starhorizon/frontend/``: the bindings raise these)."""

from __future__ import annotations

import operator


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

    def __reduce__(self):  # picklable: errors cross Dask workers
        return (type(self), (self.message, self.code))


class StarhorizonMemoryError(StarhorizonError, MemoryError):
    """The library ran out of memory (a C++ ``std::bad_alloc``): code ``"internal"``, exit status
    4, as the CLI's ``starhorizon: out of memory``; also a :class:`MemoryError`."""


class OutputIsInputError(StarhorizonError, ValueError):
    """An output the command refuses to write, before anything is computed (the CLI's exit
    status 1, code ``"usage"``): one of its inputs (the deck, its EPHEMERIS file, the bundled
    data, ...), another of its outputs, or a second output on standard output."""


def whole_number(name: str, value, low: int, high: int) -> int:
    """`value` as a Python int from `low` to `high`: a whole number (Python's or NumPy's, not a
    bool, a float or a string), else StarhorizonError ``bad_input`` naming the argument."""
    if not isinstance(value, bool):
        try:
            number = operator.index(value)
        except TypeError:
            number = None
        if number is not None and low <= number <= high:
            return number
    raise StarhorizonError(f"{name} {value!r} is not a whole number from {low} to {high}", "bad_input")
