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

from __future__ import annotations

import json
import os
from typing import Optional, Union

from ._errors import OutputIsInputError, StarhorizonError, StarhorizonMemoryError, whole_number
from . import _core
from ._core import ExitStatus
from ._records import Record, ResidualTable, Solution
from ._montecarlo import MonteCarloResult, monte_carlo

__all__ = [
    "Deck",
    "ExitStatus",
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
    "StarhorizonMemoryError",
    "data_dir",
    "monte_carlo",
    "plan",
    "process",
    "read_deck",
    "read_scenario",
    "simulate",
    "__version__",
]

__version__: str = _core.version()

PathLike = Union[str, "os.PathLike[str]"]


def data_dir() -> str:
    """The folder of the bundled data the library reads (star catalog, ephemeris, decks).

    ``STARHORIZON_DATA_DIR``, when set, comes first, as for the CLI.
    """
    return os.path.dirname(os.path.dirname(_core.data_file("stars/apollo-navigation-stars.tsv")))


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

    Picklable (its JSON text travels), so that a Dask cluster's workers can run it.
    """

    def __init__(self, text: str, source: str) -> None:
        self._text = text
        self._source = source
        self._core = _core.read_scenario_text(text, source)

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


def read_deck(path: PathLike) -> Deck:
    """Reads and checks a deck file.

    Raises
    ------
    StarhorizonError
        ``bad_input`` naming every bad card and field, ``io`` when the file cannot be read.
    """
    return Deck(_core.read_deck_file(os.fspath(path)))


def read_scenario(path: PathLike) -> Scenario:
    """Reads and checks a scenario file (JSON, docs/scenario-format.md), as the CLI reads it (the
    library's reader: its size limit, its messages). The file must be a regular file: it is read
    again for the scenario's ``text``, which travels to a Dask cluster's workers.

    Raises
    ------
    StarhorizonError
        ``bad_input`` naming every bad key, ``io`` when the file cannot be read.
    """
    core, text = _core.read_scenario_file(os.fspath(path))
    return Scenario._from_core(core, text)


def _deck(deck: Union[PathLike, Deck]) -> Deck:
    return deck if isinstance(deck, Deck) else read_deck(deck)


def _scenario(scenario: Union[PathLike, Scenario]) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else read_scenario(scenario)


def process(deck: Union[PathLike, Deck]) -> ProcessResult:
    """Processes a deck (a path or a :class:`Deck`), as ``starhorizon process`` does.

    Returns a :class:`ProcessResult` whose ``to_dict()`` equals the CLI's ``--json`` output for
    the same deck. A batch that cannot be solved, or a suspect solution, is a result, not an
    error: read ``exit_status``, ``ok`` and each solution's ``status`` and ``suspect``.
    """
    text, report, status = _core.process(_deck(deck)._core)
    return ProcessResult(json.loads(text), report, status)


def simulate(
    scenario: Union[PathLike, Scenario], seed: int = 1, deck_name: Optional[str] = None
) -> Simulation:
    """The deck a scenario's sightings give with a noise seed (``starhorizon simulate``).

    The same seed gives the same deck on every machine. ``deck_name`` is the deck's source
    name (the CLI uses the --deck file's name).
    """
    seed = whole_number("seed", seed, 0, 2**64 - 1)
    deck_text, truth, source = _core.simulate(_scenario(scenario)._core, seed, deck_name or "")
    return Simulation(deck_text, json.loads(truth), source)


def plan(source: Union[PathLike, Deck, Scenario]) -> Plan:
    """The covariance a set of planned marks would give, and each mark's share of the
    information (``starhorizon plan``): of a scenario (a :class:`Scenario`, or a path whose first
    byte that is not white space is ``{``) or of a deck (a :class:`Deck` or a path; its measured
    angles are not used)."""
    if isinstance(source, Scenario):
        text, report = _core.plan_scenario(source._core)
    elif isinstance(source, Deck):
        text, report = _core.plan_deck(source._core)
    else:
        path = os.fspath(source)
        if _core.input_kind(path) == "scenario":  # as the CLI tells them apart
            text, report = _core.plan_scenario(read_scenario(path)._core)
        else:
            text, report = _core.plan_deck(read_deck(path)._core)
    return Plan(json.loads(text), report)
