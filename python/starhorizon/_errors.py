"""The package's one exception type (the C++ library's ``starhorizon::Error``)."""

from __future__ import annotations

import operator

# The CLI's exit status for each error code (apps/starhorizon.cpp): bad input and unreadable or
# unwritable files are 2, anything else the library raises is an internal error, 4.
_EXIT_STATUS = {"bad_input": 2, "io": 2}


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
        ``"gimbal_lock"``, ``"not_converged"`` or ``"singular_matrix"``.
    exit_status : int
        The CLI's exit status for it: 2 for ``bad_input`` and ``io``, 4 otherwise.
    """

    def __init__(self, message: str, code: str) -> None:
        super().__init__(message)
        self.message = message
        self.code = code
        self.exit_status = _EXIT_STATUS.get(code, 4)

    def __reduce__(self):  # picklable: errors cross Dask workers
        return (type(self), (self.message, self.code))


def whole_number(name: str, value, low: int, high: int) -> int:
    """`value` as a Python int from `low` to `high`: a whole number (Python's or NumPy's, not a
    bool or a float), else StarhorizonError ``bad_input`` naming the argument."""
    if not isinstance(value, bool):
        try:
            number = operator.index(value)
        except TypeError:
            number = None
        if number is not None and low <= number <= high:
            return number
    raise StarhorizonError(f"{name} {value!r} is not a whole number from {low} to {high}", "bad_input")
