"""starhorizon: the spacecraft sextant star-horizon sighting processor, from Python.

The Apollo RTCC H-2 star-horizon observation processor rebuilt: from a batch of sextant
star-horizon sightings, a CSM state vector and an a priori guess, it estimates the altitude of
the horizon the crew sighted (h, km) and the sextant's trunnion bias (bT, mrad) -- and, with a
``SOLVE ... VECTOR`` card, the CSM vector -- and gives the verdicts an analyst reads.

The package is the C++ library's own code (the same numbers as the ``starhorizon`` CLI) in the
library's terms and units; the results are the CLI's JSON (docs/json-schema.md) as attribute
objects and NumPy arrays::

    import starhorizon
    result = starhorizon.process("data/decks/apollo8-translunar.deck")
    s = result.batches[0].solutions[0]
    print(s.status, s.h_km, s.sigma_h_km, s.bias_mrad, s.suspect)
    table = s.residuals            # the final residual table, a NumPy array a column
    print(table.residual_mrad, table.range_km)
    assert result.to_dict() == json.load(open("the CLI's --json output"))

Functions: :func:`read_deck`, :func:`read_scenario`, :func:`process`, :func:`simulate`,
:func:`plan`, :func:`monte_carlo`; :mod:`starhorizon.geometry` (the geometry core vectorised over
NumPy arrays), :mod:`starhorizon.plot` (matplotlib figures), :mod:`starhorizon.html_report` (the
self-contained HTML page; ``python -m starhorizon report DECK --html FILE``). Every error is a
:class:`StarhorizonError` with the CLI's message, code and exit status (:class:`ExitStatus`): the
rules (exit statuses, telling a scenario from a deck, the scenario reader's size limit, the safe
writer of outputs) are the C++ library's, the CLI's own.
"""

from __future__ import annotations as _annotations

import json as _json
import os as _os
import typing as _typing

from ._errors import (OutputIsInputError, StarhorizonError, StarhorizonFileNotFoundError,
                      StarhorizonMemoryError, StarhorizonOSError, StarhorizonValueError)
from . import _core
from ._core import ExitStatus
from ._errors import bad_input as _bad_input, reading as _reading, whole_number as _whole_number
from ._records import Iterations, Record, ResidualTable, Solution
from ._montecarlo import MonteCarloResult, monte_carlo
from . import _times

if _typing.TYPE_CHECKING:  # pragma: no cover
    from typing import Optional, Union

    _PathLike = Union[str, "_os.PathLike[str]"]

__all__ = [
    "Deck",
    "ExitStatus",
    "Iterations",
    "MonteCarloResult",
    "OutputIsInputError",
    "Plan",
    "ProcessResult",
    "Record",
    "ResidualTable",
    "Scenario",
    "Simulation",
    "Solution",
    "StarhorizonError",
    "StarhorizonFileNotFoundError",
    "StarhorizonMemoryError",
    "StarhorizonOSError",
    "StarhorizonValueError",
    "data_dir",
    "monte_carlo",
    "plan",
    "process",
    "read_deck",
    "read_scenario",
    "simulate",
    "__version__",
]

# The public submodules, which dir() shows beside __all__ (each imported on its own:
# ``from starhorizon import plot``).
_SUBMODULES = ("geometry", "html_report", "plot")


def __dir__() -> list[str]:
    return sorted(set(__all__) | set(_SUBMODULES))


__version__: str = _core.version()


def data_dir() -> str:
    """The folder of the bundled data the library reads (star catalog, ephemeris, decks).

    ``STARHORIZON_DATA_DIR``, when set, comes first, as for the CLI.
    """
    return _os.path.dirname(_os.path.dirname(_core.data_file("stars/apollo-navigation-stars.tsv")))


class Deck:
    """A deck of card images as read and checked (docs/deck-format.md).

    Read one with :func:`read_deck` (a file) or :meth:`Deck.from_text`. Attributes: ``source``
    (the file name, as reports name it), ``title``, ``batch_names``, ``ephemeris_path``;
    :meth:`text` gives the deck
    as card images that read back to the same deck.
    """

    def __init__(self, core: "_core.Deck") -> None:
        self._core = core

    @classmethod
    def from_text(cls, text: str, source: str = "deck", folder: str = "") -> "Deck":
        """Reads card images from a string; ``source`` names it in messages, ``folder`` is where
        a relative EPHEMERIS path is resolved."""
        return cls(_core.read_deck_text(text, source, folder))

    @property
    def source(self) -> str:
        return self._core.source

    @property
    def title(self) -> str:
        return self._core.title

    @property
    def batch_names(self) -> list[str]:
        return list(self._core.batch_names)

    @property
    def ephemeris_path(self) -> Optional[str]:
        """The SPK file the deck's EPHEMERIS card names (resolved against the deck's folder),
        or None: the bundled DE440 excerpt."""
        return self._core.ephemeris_path

    def text(self) -> str:
        """The deck as card images (what ``starhorizon simulate`` writes)."""
        return self._core.text()

    def __repr__(self) -> str:
        return f"Deck(source={self.source!r}, title={self.title!r}, batches={self.batch_names!r})"


class Scenario:
    """A scenario (docs/scenario-format.md): the deck to simulate, the truth, the dispersions.

    Read one with :func:`read_scenario` (a file), ``Scenario(text, source)`` (its JSON text) or
    :meth:`Scenario.from_dict` (a dict, whose times may be ISO-8601 strings and datetimes).
    Picklable (its JSON text travels), so that a Dask cluster's workers can run it.
    """

    def __init__(self, text: str, source: str) -> None:
        self._text = text
        self._source = source
        self._core = _core.read_scenario_text(text, source)

    @classmethod
    def from_dict(cls, data: dict, source: str = "scenario") -> "Scenario":
        """A scenario from its JSON as a dict (docs/scenario-format.md), whose times may also be
        ISO-8601 UTC strings (``"1968-12-21T12:51:00Z"``, with a zone: ``Z`` or an offset) or
        timezone-aware ``datetime`` objects (a naive one is an error: give ``tzinfo``), and
        whose ``date`` may be a ``datetime.date``. The times: ``liftoff``, the ``vector``'s
        ``time``, each batch's ``plan`` ``start`` and ``sightings``' ``time``. Each is written
        as the scenario's own clock reading before the library reads it (:attr:`text`): GMT
        from 0h of ``date``, exact, or GET, TT(time) - TT(liftoff) in SI seconds by the
        library's UTC (its leap seconds, and before 1972 its rubber seconds), to the
        microsecond. ``source`` names it in messages."""
        converted = _times.scenario_times_as_clocks(data)
        try:
            text = _json.dumps(converted, indent=1)
        except TypeError as e:  # a value JSON has no form for
            raise _bad_input(f"{source}: not a scenario's JSON: {e}") from None
        return cls(text, source)

    def to_dict(self) -> dict:
        """The scenario's JSON as a dict (its times as the scenario's clock readings)."""
        return _json.loads(self._text)

    @classmethod
    def _from_core(cls, core: "_core.Scenario", text: str) -> "Scenario":
        scenario = cls.__new__(cls)
        scenario._text, scenario._source, scenario._core = text, core.source, core
        return scenario

    @property
    def source(self) -> str:
        return self._source

    @property
    def text(self) -> str:
        """The scenario's JSON text, as read."""
        return self._text

    def __reduce__(self):
        return (Scenario, (self._text, self._source))

    def __repr__(self) -> str:
        return f"Scenario(source={self.source!r})"


class ProcessResult(Record):
    """A processed deck: the CLI's JSON (docs/json-schema.md) as attributes.

    ``result.batches[b].solutions[k]`` is a :class:`Solution` (``h_km``, ``sigma_h_km``,
    ``bias_mrad``, ``sigma_bias_mrad``, ``status``, ``suspect``, ``suspect_reasons``,
    ``iterations``, ``residuals`` ...). Beyond the JSON: ``report`` (the 132-column report the CLI
    prints) and ``exit_status`` (the CLI's, an int: 0 done, 3 a batch not solved, 5 a solution
    suspect; :class:`ExitStatus`).
    """

    __slots__ = ("report", "exit_status")

    def __init__(self, data: dict, report: str, exit_status: int) -> None:
        super().__init__(data)
        self.report = report
        self.exit_status = exit_status

    @property
    def suspect(self) -> bool:
        """Solved, but a solution is suspect (the report's quality checks say why)."""
        return self.exit_status == ExitStatus.suspect


class Plan(Record):
    """A plan (docs/json-schema.md, ``plan``): the covariance planned marks would give and each
    mark's share of the information; ``report`` is the text ``starhorizon plan`` prints."""

    __slots__ = ("report",)

    def __init__(self, data: dict, report: str) -> None:
        super().__init__(data)
        self.report = report


class Simulation:
    """A simulated deck (``starhorizon simulate``): ``deck`` (a :class:`Deck`, ready for
    :func:`process`), ``deck_text`` (its card images) and ``truth`` (the truth JSON,
    docs/scenario-format.md "Truth file", as a :class:`Record`)."""

    def __init__(self, deck_text: str, truth: dict, source: str) -> None:
        self.deck_text = deck_text
        self.truth = Record(truth)
        self.deck = Deck.from_text(deck_text, source)

    def __repr__(self) -> str:
        return f"Simulation(deck={self.deck!r})"


def read_deck(path: _PathLike) -> Deck:
    """Reads and checks a deck file.

    Raises
    ------
    StarhorizonValueError
        ``bad_input`` naming every bad card and field (also a ``ValueError``).
    StarhorizonFileNotFoundError
        No such file (also a ``FileNotFoundError``); another file that cannot be read is a
        :class:`StarhorizonOSError` (an ``OSError``), code ``io``.
    """
    path = _os.fspath(path)
    with _reading(path):
        return Deck(_core.read_deck_file(path))


def read_scenario(path: _PathLike) -> Scenario:
    """Reads and checks a scenario file (JSON, docs/scenario-format.md), as the CLI reads it (the
    library's reader: its size limit, its messages). The file must be a regular file: it is read
    again for the scenario's ``text``, which travels to a Dask cluster's workers.

    Raises
    ------
    StarhorizonValueError
        ``bad_input`` naming every bad key (also a ``ValueError``).
    StarhorizonFileNotFoundError
        No such file (also a ``FileNotFoundError``); another file that cannot be read is a
        :class:`StarhorizonOSError` (an ``OSError``), code ``io``.
    """
    path = _os.fspath(path)
    with _reading(path):
        core, text = _core.read_scenario_file(path)
    return Scenario._from_core(core, text)


def _scenario(scenario: Union[_PathLike, Scenario, dict]) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return Scenario.from_dict(scenario)
    return read_scenario(scenario)


def _deck_of(deck: Union[_PathLike, Deck, None], text: Optional[str]) -> Deck:
    """The deck `process` was given: a Deck, a path, or deck text (see process)."""
    if text is not None:
        if deck is not None:
            raise TypeError("process() takes a deck or text=, not both")
        if not isinstance(text, str):
            raise TypeError(f"process(text=...) takes the deck's card images as a str, not "
                            f"{type(text).__name__}")
        return Deck.from_text(text)
    if deck is None:
        raise TypeError("process() needs a deck: a path, a Deck, or text=CARD_IMAGES")
    if isinstance(deck, Deck):
        return deck
    if isinstance(deck, str) and "\n" in deck:
        # Card images (a deck is many cards, a line each), unless a file has that very name.
        if _os.path.exists(deck):
            raise _bad_input(
                "process(): the string holds a line break and is also the name of an existing "
                "file: pass process(pathlib.Path(name)) for the file or process(text=...) for "
                "the card images")
        return Deck.from_text(deck)
    return read_deck(deck)


def process(deck: Union[_PathLike, Deck, None] = None, *, text: Optional[str] = None) -> ProcessResult:
    """Processes a deck, as ``starhorizon process`` does.

    ``deck`` is a :class:`Deck`, a path (a ``str`` or ``os.PathLike``), or the deck's card
    images as a ``str``: a ``str`` holding a line break is card images (a deck is a card a
    line), any other a path; one that holds a line break and is also an existing file's name is
    ambiguous, and an error. ``text=`` takes card images explicitly. Card images read as
    :meth:`Deck.from_text` reads them: named ``deck`` in messages, a relative EPHEMERIS path
    resolved against the current folder.

    Returns a :class:`ProcessResult` whose ``to_dict()`` equals the CLI's ``--json`` output for
    the same deck. A batch that cannot be solved, or a suspect solution, is a result, not an
    error: read ``exit_status``, ``ok`` and each solution's ``status`` and ``suspect``.

    Raises
    ------
    StarhorizonValueError
        A bad card (a ``ValueError``), or an ambiguous string.
    StarhorizonFileNotFoundError
        No deck file of that name (a ``FileNotFoundError``).
    TypeError
        Neither a deck nor ``text=``, or both.
    """
    d = _deck_of(deck, text)
    text_out, report, status = _core.process(d._core)
    return ProcessResult(_json.loads(text_out), report, status)


def simulate(
    scenario: Union[_PathLike, Scenario, dict], seed: int = 1, deck_name: Optional[str] = None
) -> Simulation:
    """The deck a scenario's sightings give with a noise seed (``starhorizon simulate``).

    ``scenario`` is a :class:`Scenario`, a scenario file's path, or its JSON as a dict
    (:meth:`Scenario.from_dict`: its times may be ISO-8601 UTC strings or aware datetimes). The
    same seed gives the same deck on every machine. ``deck_name`` is the deck's source name
    (the CLI uses the --deck file's name).
    """
    seed = _whole_number("seed", seed, 0, 2**64 - 1)
    deck_text, truth, source = _core.simulate(_scenario(scenario)._core, seed, deck_name or "")
    return Simulation(deck_text, _json.loads(truth), source)


def plan(source: Union[_PathLike, Deck, Scenario, dict]) -> Plan:
    """The covariance a set of planned marks would give, and each mark's share of the
    information (``starhorizon plan``): of a scenario (a :class:`Scenario`, a dict as
    :meth:`Scenario.from_dict` takes, or a path whose first byte that is not white space is
    ``{``) or of a deck (a :class:`Deck` or a path; its measured angles are not used)."""
    if isinstance(source, (Scenario, dict)):
        text, report = _core.plan_scenario(_scenario(source)._core)
    elif isinstance(source, Deck):
        text, report = _core.plan_deck(source._core)
    else:
        path = _os.fspath(source)
        with _reading(path):
            kind = _core.input_kind(path)  # as the CLI tells them apart
        if kind == "scenario":
            text, report = _core.plan_scenario(read_scenario(path)._core)
        else:
            text, report = _core.plan_deck(read_deck(path)._core)
    return Plan(_json.loads(text), report)
