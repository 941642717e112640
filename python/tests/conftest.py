"""Fixtures of the Python tests: the results of the bundled decks and scenarios.

``process_json``, ``plan_json`` and ``monte_carlo_json`` give the dicts of the package's results
(``starhorizon.process(...).to_dict()``, ...: the CLI's JSON, docs/json-schema.md).
``cli_json`` runs the built CLI (``STARHORIZON_CLI``, which ``make test`` sets to the build's
``bin/starhorizon``) for the tests that compare the two.
"""

import functools
import json
import os
from pathlib import Path
import subprocess

import pytest

import starhorizon

REPO = Path(__file__).resolve().parents[2]
DECKS = REPO / "data" / "decks"
SCENARIOS = REPO / "data" / "scenarios"
CLI = os.environ.get("STARHORIZON_CLI", str(REPO / "build" / "bin" / "starhorizon"))


def _bundled(folder, name, suffix):
    """A bundled file by name (with or without its suffix), or any path as given."""
    if isinstance(name, os.PathLike) or os.sep in str(name):
        return Path(name)
    name = str(name)
    return folder / (name if name.endswith(suffix) else name + suffix)


def run_cli(*args, env=None):
    """Runs the built CLI; skips when there is none."""
    if not Path(CLI).is_file():
        pytest.skip(f"no starhorizon CLI at {CLI} (set STARHORIZON_CLI to the built binary)")
    return subprocess.run([CLI, *args], capture_output=True, text=True, errors="replace", check=False, env=env)


def cli_json(*args):
    """The JSON a CLI command writes to standard output (``--json -``), with the CLI reading
    the package's data folder (so that the ``ephemeris`` path it names is the package's)."""
    env = dict(os.environ, STARHORIZON_DATA_DIR=starhorizon.data_dir())
    run = run_cli(*args, "--json", "-", env=env)
    if run.returncode not in (0, 3, 5):  # 3, 5: not solved / suspect, the JSON is written
        raise RuntimeError(f"{' '.join(args)}: exit status {run.returncode}: {run.stderr}")
    return json.loads(run.stdout)


@functools.lru_cache(maxsize=None)
def _process(path):
    return starhorizon.process(path).to_dict()


@functools.lru_cache(maxsize=None)
def _plan(path):
    return starhorizon.plan(path).to_dict()


@functools.lru_cache(maxsize=None)
def _monte_carlo(path, runs, seed):
    return starhorizon.monte_carlo(path, runs=runs, seed=seed).to_dict()


@pytest.fixture(scope="session")
def process_json():
    """``process_json(deck)``: the ``process`` result dict of a deck.

    ``deck`` is a bundled deck's name (``"apollo8-translunar"``, with or without ``.deck``)
    or a path. The same deck is processed once a session: do not change the returned dict
    (``copy.deepcopy`` it).
    """
    return lambda deck: _process(str(_bundled(DECKS, deck, ".deck")))


@pytest.fixture(scope="session")
def plan_json():
    """``plan_json(scenario)``: the ``plan`` result dict of a bundled scenario (or a path)."""
    return lambda scenario: _plan(str(_bundled(SCENARIOS, scenario, ".json")))


@pytest.fixture(scope="session")
def monte_carlo_json():
    """``monte_carlo_json(scenario, runs, seed=1)``: the ``montecarlo`` result dict."""
    return lambda scenario, runs, seed=1: _monte_carlo(
        str(_bundled(SCENARIOS, scenario, ".json")), runs, seed)


@pytest.fixture(scope="session")
def monte_carlo_result():
    """``monte_carlo_result(scenario, runs)``: the package's Monte Carlo object, which has
    ``to_dict()`` (the CLI's JSON) and ``run_errors`` (one (runs, d) array a solution).

    """
    return lambda scenario, runs: starhorizon.monte_carlo(str(_bundled(SCENARIOS, scenario, ".json")),
                                              runs=runs)


def _variant(source, path, change):
    """Write the bundled deck ``source`` to ``path`` with ``change(fields)`` applied to each
    OBS card's fields (a list of strings, fields[1] the time); returns ``path``."""
    lines = []
    for line in (DECKS / source).read_text().splitlines():
        if line.startswith("OBS "):
            fields = line.split()
            change(fields)
            line = " ".join(fields)
        lines.append(line)
    path.write_text("\n".join(lines) + "\n")
    return path


def _blunder(time, deg=0.02):
    """A change that adds ``deg`` (0.02 deg: 0.35 mrad, 7 SC) to the trunnion angle of the mark
    at ``time``."""
    def change(fields):
        if fields[1] == time:
            fields[4] = f"{float(fields[4]) + deg:.9f}"
    return change


@pytest.fixture(scope="session")
def edited_deck(tmp_path_factory):
    """apollo8-uncertain-vector (EDIT 4) with a 35-SC blunder (0.1 deg) at GET 5:04 (card 28),
    which the EDIT rule leaves out, and K = 0 on the mark at GET 7:12 (card 36). (The EDIT rule
    judges a mark with the uncertain vector's scatter, 0.27 mrad at that mark: a 7-SC blunder is
    within it, and the verdict's leave-one-out check flags it instead.)"""
    blunder = _blunder("005:04:00", deg=0.1)

    def change(fields):
        blunder(fields)
        if fields[1] == "007:12:00":
            fields[5] = "0"

    return _variant("apollo8-uncertain-vector.deck",
                    tmp_path_factory.mktemp("decks") / "edited.deck", change)


@pytest.fixture(scope="session")
def suspect_deck(tmp_path_factory):
    """apollo8-translunar with a 7-sigma blunder at GET 5:04 and no EDIT card: solved, SUSPECT
    (residual scale and leave-one-out fail)."""
    return _variant("apollo8-translunar.deck",
                    tmp_path_factory.mktemp("decks") / "suspect.deck", _blunder("005:04:00"))


@pytest.fixture(scope="session")
def unsolved_deck(tmp_path_factory):
    """apollo8-translunar with K = 0 on every mark: NO MARKS USED, no solution."""
    def change(fields):
        fields[5] = "0"

    return _variant("apollo8-translunar.deck",
                    tmp_path_factory.mktemp("decks") / "unsolved.deck", change)


@pytest.fixture(scope="session")
def unprocessed_deck(tmp_path_factory):
    """apollo8-translunar dated 2041, after the bundled ephemeris ends: the batch is not
    processed (its ``error``)."""
    path = tmp_path_factory.mktemp("decks") / "unprocessed.deck"
    text = (DECKS / "apollo8-translunar.deck").read_text()
    path.write_text(text.replace("DATE 1968-12-21", "DATE 2041-06-01"))
    return path
