"""The package as pandas and Python users expect it (issue 19): the tables as DataFrames, each
value the CLI's JSON's; deck text or a path; errors that are also the built-ins they are; ISO-8601
and datetime epochs; each public module exporting only its API, as docs/python.md lists it."""

import copy
import datetime as dt
import errno
import json
import math
import pickle
import re
import sys

import numpy as np
import pytest

import starhorizon
from starhorizon import _core, _times, geometry, html_report, plot

from conftest import DECKS, REPO, SCENARIOS, cli_json, run_cli

pd = pytest.importorskip("pandas")

FRAME_DECKS = ["apollo8-translunar.deck", "apollo8-navigation.deck", "apollo8-uncertain-vector.deck"]


def _same(frame_value, json_value):
    """A frame's cell against the JSON's value: null is NaN (numbers) or None (text)."""
    if json_value is None:
        return frame_value is None or (isinstance(frame_value, float) and math.isnan(frame_value))
    if isinstance(json_value, bool):
        return bool(frame_value) is json_value
    if isinstance(json_value, (int, float)):
        return float(frame_value) == float(json_value)
    return frame_value == json_value


def _utc(text):
    """The JSON's time_utc ("1968-12-21 16:21:00.000 UTC") as a pandas Timestamp."""
    assert text.endswith(" UTC")
    return pd.Timestamp(text[:-4], tz="UTC")


def _check_residual_frame(frame, observations):
    assert len(frame) == len(observations)
    assert frame["card"].dtype == np.int64
    assert str(frame["time_utc"].dtype) == "datetime64[ns, UTC]"
    expected_columns = []
    for name in observations[0]:
        if name == "r_horizon_km":
            expected_columns += ["r_horizon_x_km", "r_horizon_y_km", "r_horizon_z_km"]
        else:
            expected_columns.append(name)
    assert list(frame.columns) == expected_columns
    for i, obs in enumerate(observations):
        row = frame.iloc[i]
        for name, value in obs.items():
            if name == "time_utc":
                # The instant of tt_s to the microsecond; the JSON's text has milliseconds.
                assert abs(row["time_utc"] - _utc(value)) <= pd.Timedelta(microseconds=500), (i, value)
            elif name == "r_horizon_km":
                for k, axis in enumerate("xyz"):
                    assert _same(row[f"r_horizon_{axis}_km"], None if value is None else value[k])
            else:
                assert _same(row[name], value), (i, name, row[name], value)
    for name in ("used", "nrot_flag"):
        if name in frame:
            assert frame[name].dtype == bool


@pytest.mark.parametrize("name", FRAME_DECKS)
def test_the_residual_frames_are_the_cli_json(name):
    result = starhorizon.process(DECKS / name)
    reference = cli_json("process", str(DECKS / name))
    checked = 0
    for b, batch in enumerate(reference["batches"]):
        for k, solution in enumerate(batch["solutions"]):
            frame = result.batches[b].solutions[k].residuals.to_pandas()
            _check_residual_frame(frame, solution["observations"])
            checked += len(frame)
    assert checked >= 30


def test_the_residual_frame_of_edited_and_rejected_marks(edited_deck):
    """Nulls (a mark K = 0, a blunder the EDIT rule left out): NaN and None, as the JSON's."""
    result = starhorizon.process(edited_deck)
    solution = cli_json("process", str(edited_deck))["batches"][0]["solutions"][0]
    frame = result.batches[0].solutions[0].residuals.to_pandas()
    _check_residual_frame(frame, solution["observations"])
    edited = frame[frame["edit"].notna()]
    assert edited["card"].tolist() == [28] and not edited["used"].any()
    assert frame.loc[frame["card"] == 36, "weight_k"].tolist() == [0.0]


@pytest.mark.parametrize("name", FRAME_DECKS)
def test_the_iteration_frames_are_the_cli_json(name):
    result = starhorizon.process(DECKS / name)
    reference = cli_json("process", str(DECKS / name))
    for b, batch in enumerate(reference["batches"]):
        for k, solution in enumerate(batch["solutions"]):
            iterations = result.batches[b].solutions[k].iterations
            assert iterations[-1].h_km == solution["iterations"][-1]["h_km"]  # still Records
            frame = iterations.to_pandas()
            assert len(frame) == len(solution["iterations"])
            assert frame["iteration"].dtype == np.int64 and frame["used"].dtype == np.int64
            assert frame["iteration"].tolist() == list(range(len(frame)))
            for i, it in enumerate(solution["iterations"]):
                row = frame.iloc[i]
                for key, value in it.items():
                    if key == "covariance":
                        assert value[0][1] == value[1][0]
                        assert row["covariance_h_h_km2"] == value[0][0]
                        assert row["covariance_h_bias_km_mrad"] == value[0][1]
                        assert row["covariance_bias_bias_mrad2"] == value[1][1]
                    else:
                        assert _same(row[key], value), (i, key)
            assert "covariance" not in frame


def test_the_monte_carlo_frame_is_what_the_cli_statistics_are_made_of():
    scenario = SCENARIOS / "apollo8-sequential.json"
    mc = starhorizon.monte_carlo(scenario, runs=40, seed=3, threads=2)
    reference = cli_json("montecarlo", str(scenario), "--runs", "40", "--seed", "3", "--threads", "2")
    frame = mc.to_pandas()
    assert frame["run"].dtype == np.int64 and frame["method"].dtype == np.int64
    assert list(frame.columns) == ["batch", "method", "run", "error_h_km", "error_bias_mrad"]
    assert len(reference["solutions"]) >= 2
    for k, s in enumerate(reference["solutions"]):
        rows = frame[(frame["batch"] == s["batch"]) & (frame["method"] == s["method"])]
        assert len(rows) == s["runs"] and len(mc.failed_runs[k]) == s["failed"]
        assert rows["run"].is_monotonic_increasing and rows["run"].between(0, 39).all()
        assert len(rows) + s["failed"] == reference["runs"]
        errors = rows[["error_h_km", "error_bias_mrad"]].to_numpy()
        np.testing.assert_array_equal(errors, mc.run_errors[k])
        np.testing.assert_allclose(errors.mean(axis=0), s["mean_error"], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(np.cov(errors.T), s["sample_covariance_state"], rtol=1e-10)
        np.testing.assert_allclose([s["mean_error_h_km"], s["mean_error_bias_mrad"]],
                                   errors.mean(axis=0), rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="keep_run_errors"):
        starhorizon.monte_carlo(scenario, runs=4, seed=3, keep_run_errors=False).to_pandas()


def test_the_monte_carlo_frame_of_a_vector_solution():
    scenario = SCENARIOS / "apollo8-onboard.json"
    mc = starhorizon.monte_carlo(scenario, runs=6, seed=2, threads=1)
    reference = cli_json("montecarlo", str(scenario), "--runs", "6", "--seed", "2", "--threads", "1")
    frame = mc.to_pandas()
    s = reference["solutions"][0]
    columns = {"h": "error_h_km", "bias": "error_bias_mrad", "x": "error_x_km", "y": "error_y_km",
               "z": "error_z_km", "vx": "error_vx_km_s", "vy": "error_vy_km_s", "vz": "error_vz_km_s"}
    rows = frame[frame["method"] == s["method"]]
    assert len(rows) == s["runs"]
    np.testing.assert_allclose(rows[[columns[p] for p in s["parameters"]]].mean().to_numpy(),
                               s["mean_error"], rtol=1e-12, atol=1e-15)


def test_without_pandas_the_error_names_the_extra(monkeypatch):
    table = starhorizon.process(DECKS / "apollo8-translunar.deck").batches[0].solutions[0].residuals
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas: ImportError
    with pytest.raises(ImportError, match=re.escape("pip install 'starhorizon[pandas]'")):
        table.to_pandas()


def test_times_are_the_librarys_utc_with_its_leap_seconds():
    """utc_datetime64 against instants whose TT is known independently: J2000.0 is
    2000-01-01 11:58:55.816 UTC (TT - UTC = 32.184 + 32 s), and 1972-07-01 00:00:00 UTC is 61 s
    after 1972-06-30 23:59:00 (the first leap second)."""
    out = _times.utc_datetime64([0.0, np.nan])
    assert out[0] == np.datetime64("2000-01-01T11:58:55.816", "ns") and np.isnat(out[1])
    before = _core.tt_from_utc(1972, 6, 30, 86340.0)
    after = _core.tt_from_utc(1972, 7, 1, 0.0)
    assert after - before == pytest.approx(61.0, abs=1e-6)
    assert _times.utc_datetime64([after])[0] == np.datetime64("1972-07-01T00:00:00", "ns")


# --- deck text or a path ----------------------------------------------------------------------

def test_process_takes_deck_text_or_a_path(tmp_path, monkeypatch):
    path = DECKS / "apollo8-translunar.deck"
    text = path.read_text()
    reference = cli_json("process", str(path))
    by_path = starhorizon.process(str(path)).to_dict()
    assert by_path == reference
    for result in (starhorizon.process(text), starhorizon.process(text=text)):
        data = result.to_dict()
        assert data["deck"]["source"] == "deck"  # text is named "deck" in messages
        assert data["batches"] == reference["batches"]
    # A string with a line break that is also an existing file's name: ambiguous, and says how.
    monkeypatch.chdir(tmp_path)
    odd = "odd\nname.deck"
    (tmp_path / odd).write_text(text)
    with pytest.raises(ValueError, match=r"process\(pathlib.Path\(name\)\).*process\(text=\.\.\.\)") as info:
        starhorizon.process(odd)
    assert isinstance(info.value, starhorizon.StarhorizonValueError) and info.value.code == "bad_input"
    from pathlib import Path
    assert starhorizon.process(Path(odd)).to_dict()["batches"] == reference["batches"]
    with pytest.raises(TypeError, match="not both"):
        starhorizon.process(path, text=text)
    with pytest.raises(TypeError, match="needs a deck"):
        starhorizon.process()
    # Bad card images: the library's message, naming the text "deck" and the card.
    with pytest.raises(ValueError, match=r"^deck: ") as bad:
        starhorizon.process(text.replace("DATE 1968-12-21", "DATE 1968-13-21"))
    assert bad.value.code == "bad_input" and bad.value.exit_status == 2


# --- errors that are the built-ins they are ---------------------------------------------------

def test_a_missing_file_is_a_file_not_found_error(tmp_path):
    missing = tmp_path / "no-such.deck"
    calls = [
        ("process", lambda: starhorizon.process(missing)),
        ("read_deck", lambda: starhorizon.read_deck(str(missing))),
        ("read_scenario", lambda: starhorizon.read_scenario(missing)),
        ("simulate", lambda: starhorizon.simulate(missing)),
        ("plan", lambda: starhorizon.plan(missing)),
        ("monte_carlo", lambda: starhorizon.monte_carlo(missing, runs=2)),
    ]
    for name, call in calls:
        try:
            call()
        except FileNotFoundError as e:
            assert isinstance(e, starhorizon.StarhorizonFileNotFoundError), name
            assert e.code == "io" and e.exit_status == 2, name
            assert e.errno == errno.ENOENT and e.filename == str(missing), name
            assert str(e) == e.message and str(missing) in str(e), name
        else:
            pytest.fail(f"{name}: no FileNotFoundError")
    # The message is the CLI's.
    run = run_cli("process", str(missing))
    with pytest.raises(FileNotFoundError) as info:
        starhorizon.process(missing)
    assert run.returncode == info.value.exit_status == 2
    assert run.stderr.rstrip("\n") == str(info.value)
    again = pickle.loads(pickle.dumps(info.value))
    assert type(again) is type(info.value) and again.filename == str(missing)
    # A file that is there but cannot be read: an OSError, not a FileNotFoundError.
    with pytest.raises(OSError) as folder:
        starhorizon.read_deck(tmp_path)
    assert isinstance(folder.value, starhorizon.StarhorizonOSError)
    assert not isinstance(folder.value, FileNotFoundError) and "it is a folder" in str(folder.value)


def test_bad_input_is_a_value_error(tmp_path):
    bad = REPO / "tests" / "decks" / "bad" / "solve_onboard_errors.deck"
    try:
        starhorizon.process(bad)
    except ValueError as e:
        assert isinstance(e, starhorizon.StarhorizonValueError) and e.code == "bad_input"
        assert str(e) == run_cli("process", str(bad)).stderr.rstrip("\n")
    else:
        pytest.fail("no ValueError")
    scenario = tmp_path / "bad.json"
    scenario.write_text('{"date": "1968-12-21"}')
    for call in (starhorizon.read_scenario, starhorizon.simulate, starhorizon.plan):
        with pytest.raises(ValueError, match="bad.json"):
            call(scenario)
    # The package's own checks too.
    with pytest.raises(ValueError, match="seed"):
        starhorizon.simulate(SCENARIOS / "apollo8-translunar.json", seed=-1)
    with pytest.raises(ValueError, match="method must be 1 or 2"):
        geometry.observations([7000.0, 0, 0], [0, 7.5, 0], [0, 0, 1.0], method=3)
    # Other library errors stay StarhorizonErrors of their own code, not ValueErrors.
    with pytest.raises(starhorizon.StarhorizonError) as inside:
        geometry.observations([100.0, 0, 0], [0, 7.5, 0], [0, 0, 1.0])
    assert inside.value.code == "vehicle_inside_body" and not isinstance(inside.value, ValueError)


# --- ISO-8601 and datetime epochs ---------------------------------------------------------------

def _iso(tt_s):
    """The library's UTC of a TT instant as ISO-8601 with its microseconds."""
    year, month, day, sod = _core.utc_from_tt(tt_s)
    whole = int(sod)
    micro = round((sod - whole) * 1e6)
    return (f"{year:04d}-{month:02d}-{day:02d}T{whole // 3600:02d}:{whole // 60 % 60:02d}:"
            f"{whole % 60:02d}.{micro:06d}Z")


def _clock_s(text):
    h, m, s = text.split(":")
    return (-1 if h.startswith("-") else 1) * (abs(int(h)) * 3600 + int(m) * 60 + float(s))


def test_iso_epochs_simulate_as_the_scenarios_own_get_times(tmp_path):
    """apollo8-translunar (times GET) with its liftoff, vector epoch and plan start as ISO-8601
    UTC strings, then as datetimes: the same deck and truth as the CLI's simulate of the file."""
    path = SCENARIOS / "apollo8-translunar.json"
    original = json.loads(path.read_text())
    liftoff_tt = _core.tt_from_gmt_clock(1968, 12, 21, _clock_s(original["liftoff"]))
    iso = copy.deepcopy(original)
    iso["liftoff"] = "1968-12-21T12:51:00Z"
    iso["vector"]["time"] = _iso(liftoff_tt + _clock_s(original["vector"]["time"]))
    start = _iso(liftoff_tt + _clock_s(original["batches"][0]["plan"]["start"]))
    iso["batches"][0]["plan"]["start"] = start
    # The first mark's UTC is the CLI's, to its millisecond.
    deck_path = tmp_path / "sim.deck"
    run = run_cli("simulate", str(path), "--seed", "7", "--deck", str(deck_path))
    assert run.returncode == 0, run.stderr
    truth = json.loads((tmp_path / "sim.deck.truth.json").read_text())
    assert abs(pd.Timestamp(start) - _utc(truth["batches"][0]["marks"][0]["time_utc"])) \
        <= pd.Timedelta(microseconds=500)
    aware = copy.deepcopy(iso)
    aware["vector"]["time"] = pd.Timestamp(iso["vector"]["time"]).to_pydatetime()
    aware["batches"][0]["plan"]["start"] = dt.datetime.fromisoformat(start.replace("Z", "+00:00"))
    aware["date"] = dt.date(1968, 12, 21)
    for form in (iso, aware):
        scenario = starhorizon.Scenario.from_dict(form, "apollo8-translunar.json")
        sim = starhorizon.simulate(scenario, seed=7, deck_name="sim.deck")
        assert sim.deck_text == deck_path.read_text()
        assert sim.truth.to_dict() == truth
    converted = starhorizon.Scenario.from_dict(iso, "iso.json").to_dict()
    assert converted["batches"][0]["plan"]["start"] == "004:00:00.000"
    assert converted["liftoff"] == "012:51:00.000"


def test_get_from_iso_counts_the_rubber_seconds_of_1968():
    """Before 1972 UTC drifted from TAI: TAI - UTC = 6.1856820 s + (MJD - 39126) x 0.002592 s
    (USNO, 1968-02-01 to 1972-01-01), so 3.5 h of UTC clock after liftoff is 3.5 h + 0.378 ms of
    SI seconds, GET's."""
    data = json.loads((SCENARIOS / "apollo8-translunar.json").read_text())
    data["batches"][0]["plan"]["start"] = "1968-12-21T16:21:00Z"
    start = starhorizon.Scenario.from_dict(data).to_dict()["batches"][0]["plan"]["start"]
    drift_s = 0.002592 * 3.5 / 24
    assert start == f"003:30:{drift_s:09.6f}" == "003:30:00.000378"
    # An offset is converted to UTC: 17:21 at +01:00 is 16:21Z.
    data["batches"][0]["plan"]["start"] = "1968-12-21T17:21:00+01:00"
    assert starhorizon.Scenario.from_dict(data).to_dict()["batches"][0]["plan"]["start"] == start


def test_iso_epochs_in_a_gmt_scenario_are_exact_clock_readings():
    data = json.loads((SCENARIOS / "apollo8-translunar.json").read_text())
    gmt = copy.deepcopy(data)
    del gmt["liftoff"]
    gmt["times"] = "GMT"
    gmt["vector"]["time"] = "015:51:00.000"
    gmt["batches"][0]["plan"]["start"] = "016:51:00.250"
    iso = copy.deepcopy(gmt)
    iso["vector"]["time"] = dt.datetime(1968, 12, 21, 15, 51, tzinfo=dt.timezone.utc)
    iso["batches"][0]["plan"]["start"] = "1968-12-21T16:51:00.25Z"
    converted = starhorizon.Scenario.from_dict(iso).to_dict()
    assert converted["vector"]["time"] == "015:51:00.000"
    assert converted["batches"][0]["plan"]["start"] == "016:51:00.250"
    assert starhorizon.simulate(iso, seed=3).deck_text == starhorizon.simulate(gmt, seed=3).deck_text
    # A day later is 24 h more on the clock; before time zero is no GMT reading.
    iso["batches"][0]["plan"]["start"] = "1968-12-22T00:00:00Z"
    assert starhorizon.Scenario.from_dict(iso).to_dict()["batches"][0]["plan"]["start"] == "024:00:00.000"
    iso["batches"][0]["plan"]["start"] = "1968-12-20T23:00:00Z"
    with pytest.raises(ValueError, match=r"batches\[0\]\.plan\.start: 1968-12-20 is before time zero"):
        starhorizon.Scenario.from_dict(iso)


def test_an_epoch_without_its_zone_is_refused():
    data = json.loads((SCENARIOS / "apollo8-translunar.json").read_text())
    for value, words in [(dt.datetime(1968, 12, 21, 16, 21), "naive datetime"),
                         ("1968-12-21T16:21:00", "no time zone"),
                         ("1968-12-21T16:21:61Z", "outside 00:00:00 to 23:59:60"),
                         ("1968-12-21T16:21:60Z", "only at 23:59:60 UTC"),
                         ("1968-02-30T16:21:00Z", "day is out of range")]:
        data["batches"][0]["plan"]["start"] = value
        with pytest.raises(ValueError, match=re.escape(words)) as info:
            starhorizon.Scenario.from_dict(data)
        assert "batches[0].plan.start" in str(info.value) and info.value.code == "bad_input"


def test_a_leap_second_is_counted_in_get():
    """GET across the first leap second (1972-06-30 23:59:60): from liftoff at 23:59:00, 00:00:00
    is 61 s; 23:59:60 itself is 60 s."""
    data = {"date": "1972-06-30", "times": "GET", "liftoff": "023:59:00.000",
            "batches": [{"plan": {"start": "1972-07-01T00:00:00Z"}},
                        {"plan": {"start": "1972-06-30T23:59:60.5Z"}}]}
    out = _times.scenario_times_as_clocks(data)
    assert out["batches"][0]["plan"]["start"] == "000:01:01.000"
    assert out["batches"][1]["plan"]["start"] == "000:01:00.500"
    assert data["batches"][0]["plan"]["start"] == "1972-07-01T00:00:00Z"  # not changed in place


# --- the public modules' API ------------------------------------------------------------------

def _documented_exports():
    """docs/python.md, "What each module exports": {module: [names]}."""
    text = (REPO / "docs" / "python.md").read_text()
    section = text[text.index("## What each module exports"):]
    section = section[:section.index("\n## ", 1)] if "\n## " in section[1:] else section
    out = {}
    for line in section.splitlines():
        m = re.match(r"\| `([\w.]+)` \| (.*) \|$", line)
        if m:
            out[m.group(1)] = re.findall(r"`([\w]+)`", m.group(2))
    return out


@pytest.mark.parametrize("module", [starhorizon, geometry, plot, html_report], ids=lambda m: m.__name__)
def test_each_public_module_exports_only_its_documented_api(module):
    documented = _documented_exports()
    assert sorted(documented) == ["starhorizon", "starhorizon.geometry", "starhorizon.html_report",
                                  "starhorizon.plot"]
    assert sorted(module.__all__) == sorted(documented[module.__name__])
    for name in module.__all__:
        assert hasattr(module, name), name
    submodules = {"geometry", "html_report", "plot"} if module is starhorizon else set()
    assert dir(module) == sorted(set(module.__all__) | submodules)
    # No public-looking name that is not the API: every function and class defined here is in
    # __all__ or underscored.
    for name, value in vars(module).items():
        if name.startswith("_") or name in module.__all__:
            continue
        defined_here = getattr(value, "__module__", None) == module.__name__
        assert not (defined_here and callable(value)), f"{module.__name__}.{name} is not in __all__"
    assert "np" not in dir(module) and "json" not in dir(module) and "os" not in dir(module)
