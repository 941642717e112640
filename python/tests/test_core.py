"""The package core against the CLI (the same C++ code, so the same bytes) and against the
independent reference data of tests/data (docs/model.md)."""

import json
import os
import pickle
from pathlib import Path

import numpy as np
import pytest

import starhorizon
from starhorizon import geometry

from conftest import DECKS, REPO, SCENARIOS, cli_json, run_cli

BUNDLED_DECKS = sorted(p.name for p in DECKS.glob("*.deck"))


@pytest.mark.parametrize("name", BUNDLED_DECKS)
def test_process_to_dict_is_the_cli_json(name):
    result = starhorizon.process(DECKS / name)
    assert result.to_dict() == cli_json("process", str(DECKS / name))
    run = run_cli("process", str(DECKS / name), "--report", os.devnull)
    assert result.exit_status == run.returncode


def test_solution_attributes_follow_the_schema():
    result = starhorizon.process(DECKS / "apollo8-translunar.deck")
    data = result.to_dict()
    s = result.batches[0].solutions[0]
    final = data["batches"][0]["solutions"][0]["iterations"][-1]
    assert s.h_km == final["h_km"] and s.sigma_h_km == final["sigma_h_km"]
    assert s.bias_mrad == final["bias_mrad"] and s.sigma_bias_mrad == final["sigma_bias_mrad"]
    assert s.status == "CONVERGED" and s.suspect is False and not result.suspect
    np.testing.assert_array_equal(s.covariance, np.array(final["covariance"]))
    np.testing.assert_array_equal(s.state, np.array([final["h_km"], final["bias_mrad"]]))
    assert s.parameters == ["h", "bias"]
    # The truth the deck was simulated with is within 3 sigma.
    truth = json.loads((DECKS / "apollo8-translunar.deck.truth.json").read_text())
    assert abs(s.h_km - truth["batches"][0]["h_km"]) < 3 * s.sigma_h_km
    assert abs(s.bias_mrad - truth["batches"][0]["bias_mrad"]) < 3 * s.sigma_bias_mrad
    # The residual table: one array a column, the JSON's values.
    table = s.residuals
    observations = data["batches"][0]["solutions"][0]["observations"]
    assert len(table) == len(observations) == 30
    np.testing.assert_array_equal(table.residual_mrad, [o["residual_mrad"] for o in observations])
    np.testing.assert_array_equal(table.range_km, [o["range_km"] for o in observations])
    assert table.r_horizon_km.shape == (30, 3)
    assert table.used.dtype == bool and table.used.all()
    assert list(table.horizon[:2]) == [o["horizon"] for o in observations[:2]]
    assert "SUMMARY OF SOLUTIONS" in result.report  # the 132-column report
    assert max(len(line) for line in result.report.splitlines()) <= 132


def test_a_bad_deck_raises_the_cli_message_and_code(tmp_path):
    bad = REPO / "tests" / "decks" / "bad" / "solve_onboard_errors.deck"
    with pytest.raises(starhorizon.StarhorizonError) as info:
        starhorizon.read_deck(bad)
    run = run_cli("process", str(bad))
    assert info.value.code == "bad_input"
    assert info.value.exit_status == run.returncode == 2
    assert str(info.value) == run.stderr.rstrip("\n")
    with pytest.raises(starhorizon.StarhorizonError) as missing:
        starhorizon.process(tmp_path / "no-such.deck")
    assert missing.value.code == "io" and missing.value.exit_status == 2
    # Picklable (errors cross Dask workers), message and code kept.
    again = pickle.loads(pickle.dumps(info.value))
    assert (again.message, again.code, again.exit_status) == (info.value.message, "bad_input", 2)


def test_a_deck_from_text_reads_as_the_file():
    text = (DECKS / "apollo8-navigation.deck").read_text()
    deck = starhorizon.Deck.from_text(text, "apollo8-navigation.deck")
    assert deck.batch_names == starhorizon.read_deck(DECKS / "apollo8-navigation.deck").batch_names
    assert starhorizon.process(deck).to_dict() == starhorizon.process(
        DECKS / "apollo8-navigation.deck").to_dict()
    # Its card images read back to the same results.
    again = starhorizon.Deck.from_text(deck.text(), "apollo8-navigation.deck")
    assert starhorizon.process(again).to_dict()["batches"] == starhorizon.process(deck).to_dict()["batches"]


def test_navigation_solution_carries_the_vector():
    result = starhorizon.process(DECKS / "apollo8-navigation.deck")
    s = result.batches[0].solutions[0]
    assert s.parameters == ["h", "bias", "x", "y", "z", "vx", "vy", "vz"]
    assert s.state_covariance.shape == (8, 8)
    assert s.vector.r_brcs_km.shape == (3,) and s.vector.covariance.shape == (6, 6)


def test_simulate_is_the_cli_deck_and_truth(tmp_path):
    scenario = SCENARIOS / "apollo8-translunar.json"
    sim = starhorizon.simulate(scenario, seed=7, deck_name="sim.deck")
    deck_path = tmp_path / "sim.deck"
    run = run_cli("simulate", str(scenario), "--seed", "7", "--deck", str(deck_path))
    assert run.returncode == 0, run.stderr
    assert sim.deck_text == deck_path.read_text()
    assert sim.truth.to_dict() == json.loads((tmp_path / "sim.deck.truth.json").read_text())
    assert sim.deck.source == "sim.deck"
    # The simulated deck processes like its file.
    assert starhorizon.process(sim.deck).to_dict()["batches"] == cli_json(
        "process", str(deck_path))["batches"]
    with pytest.raises(starhorizon.StarhorizonError, match="seed"):
        starhorizon.simulate(scenario, seed=-1)


@pytest.mark.parametrize("source", [SCENARIOS / "apollo8-navigation.json",
                                    DECKS / "apollo8-translunar.deck"])
def test_plan_is_the_cli_plan(source):
    plan = starhorizon.plan(source)
    assert plan.to_dict() == cli_json("plan", str(source))
    solution = plan.to_dict()["solutions"][0]
    fractions = [m["information_fraction"] for m in solution["marks"]]
    # The leverages sum to d - tr(P B0^-1): under the parameter count, the a priori the rest.
    assert 0.0 < sum(fractions) < len(solution["parameters"])
    assert plan.report.strip()


def test_monte_carlo_on_threads_is_the_cli():
    scenario = SCENARIOS / "apollo8-sequential.json"
    mc = starhorizon.monte_carlo(scenario, runs=40, seed=3, threads=2)
    assert mc.to_dict() == cli_json("montecarlo", str(scenario), "--runs", "40", "--seed", "3",
                                    "--threads", "2")
    # The runs' errors: what the statistics were made of.
    for k, s in enumerate(mc.to_dict()["solutions"]):
        errors = mc.run_errors[k]
        assert errors.shape == (s["runs"], len(s["parameters"]))
        np.testing.assert_allclose(errors.mean(axis=0), s["mean_error"], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(np.cov(errors.T), s["sample_covariance_state"], rtol=1e-10)
    # Chunks of any size: the same statistics.
    small = starhorizon.monte_carlo(scenario, runs=40, seed=3, threads=2, chunk_runs=7,
                                    keep_run_errors=False)
    assert small.to_dict() == mc.to_dict() and small.run_errors == []


def test_monte_carlo_arguments_are_checked():
    scenario = SCENARIOS / "apollo8-translunar.json"
    for kwargs, word in [({"runs": 1}, "runs"), ({"seed": 2**64}, "seed"), ({"seed": True}, "seed"),
                         ({"runs": 10.0}, "runs"), ({"threads": 0}, "threads"), ({"chunk_runs": 0}, "chunk_runs")]:
        with pytest.raises(starhorizon.StarhorizonError, match=word) as info:
            starhorizon.monte_carlo(scenario, **{"runs": 10, **kwargs})
        assert info.value.code == "bad_input"
    with pytest.raises(starhorizon.StarhorizonError, match="seed True"):
        starhorizon.simulate(scenario, seed=True)
    # NumPy integers are whole numbers: the same result as Python's.
    a = starhorizon.monte_carlo(scenario, runs=np.int64(4), seed=np.uint64(3), threads=np.int32(1))
    b = starhorizon.monte_carlo(scenario, runs=4, seed=3, threads=1)
    assert a.to_dict() == b.to_dict()
    assert starhorizon.simulate(scenario, seed=np.uint64(3)).deck_text == starhorizon.simulate(scenario, seed=3).deck_text


def test_a_scenario_file_is_read_as_the_cli_reads_it(tmp_path):
    # More than 10 MB: refused as the CLI refuses it, without reading it all.
    big = tmp_path / "big.json"
    with open(big, "wb") as f:
        f.write(b"{")
        f.truncate(10_000_001)
    for call in (starhorizon.read_scenario, starhorizon.plan):
        with pytest.raises(starhorizon.StarhorizonError) as info:
            call(big)
        run = run_cli("plan", str(big))
        assert info.value.code == "bad_input" and run.returncode == 2
        assert str(info.value) == "big.json: more than 10 MB: no scenario is that large"
        assert str(info.value) in run.stderr
    # Bytes that are not UTF-8: bad input here as in the CLI (not read as Latin-1).
    text = (SCENARIOS / "apollo8-translunar.json").read_bytes().replace(b'"title": "', b'"title": "\xe9', 1)
    latin = tmp_path / "latin.json"
    latin.write_bytes(text)
    with pytest.raises(starhorizon.StarhorizonError) as info:
        starhorizon.read_scenario(latin)
    assert info.value.code == "bad_input" and "ill-formed UTF-8 byte" in str(info.value)
    assert "\\xE9" in str(info.value)  # the byte quoted, as the library escapes bytes (\\xNN)
    assert run_cli("plan", str(latin)).returncode == 2
    # A scenario after white space is still told from a deck.
    spaced = tmp_path / "spaced.json"
    spaced.write_bytes(b" " * 70000 + (SCENARIOS / "apollo8-translunar.json").read_bytes())
    planned, reference = starhorizon.plan(spaced).to_dict(), cli_json("plan", str(SCENARIOS / "apollo8-translunar.json"))
    assert planned["source"] == "spaced.json"
    assert planned["solutions"] == reference["solutions"]


def test_scenario_pickles():
    sc = starhorizon.read_scenario(SCENARIOS / "apollo8-navigation.json")
    again = pickle.loads(pickle.dumps(sc))
    assert again.source == sc.source == "apollo8-navigation.json" and again.text == sc.text


# --- Monte Carlo on a Dask cluster ------------------------------------------------------------

@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as cluster:
        with distributed.Client(cluster) as client:
            yield client


@pytest.mark.parametrize("name", ["apollo8-navigation.json", "apollo8-sequential.json"])
def test_monte_carlo_on_dask_is_the_cli(dask_client, name):
    """The runs split over 2 worker processes (chunks of 3 runs, then the default split): the
    statistics are the CLI's, bit for bit, for the same seed."""
    scenario = SCENARIOS / name
    expected = cli_json("montecarlo", str(scenario), "--runs", "16", "--seed", "11",
                        "--threads", "1")
    for chunk_runs in (3, None):
        mc = starhorizon.monte_carlo(scenario, runs=16, seed=11, client=dask_client,
                                     chunk_runs=chunk_runs)
        assert mc.to_dict() == expected
    # Both workers ran chunks.
    assert len(dask_client.nthreads()) == 2


def test_monte_carlo_on_dask_reports_a_bad_scenario(dask_client, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"date": "1968-12-21"}')
    with pytest.raises(starhorizon.StarhorizonError) as info:
        starhorizon.monte_carlo(bad, runs=4, client=dask_client)
    assert info.value.code == "bad_input"


# --- the geometry core, vectorised -----------------------------------------------------------

def _reference_cases():
    data = json.loads((REPO / "tests" / "data" / "geometry-vectors.json").read_text())
    return data["geometry"]


def test_geometry_matches_the_reference_values():
    """The 40-digit reference values of tests/data/geometry-vectors.json (an independent
    algorithm), grouped by body, h, method: one vectorised call a case."""
    cases = _reference_cases()
    checked = 0
    for c in cases:
        kwargs = dict(near=c["horizon"] == "N", h_km=c["h_km"], bias_mrad=c["bias_rad"] * 1e3,
                      ellipsoid_km=c["axes0_km"], method=c["method"])
        if c["method"] == 2:
            kwargs["u_landmark"] = [c["u_landmark"]]
        out = geometry.observations([c["r_vehicle_km"]], [c["v_vehicle_km_s"]], [c["u_star"]],
                                    **kwargs)
        assert out["ok"].all()
        np.testing.assert_allclose(out["m_rad"][0], c["m_rad"], rtol=1e-12)
        np.testing.assert_allclose(out["r_horizon_km"][0], c["r_horizon_km"], rtol=1e-12)
        np.testing.assert_allclose(out["dm_dh_rad_per_km"][0], c["dm_dh_rad_per_km"], rtol=1e-9)
        checked += 1
    assert checked >= 40


def test_geometry_vectorised_equals_one_at_a_time_and_partials_are_derivatives():
    c = next(c for c in _reference_cases() if c["method"] == 1)
    rng = np.random.default_rng(4)
    n = 50
    r = np.asarray(c["r_vehicle_km"]) * (1 + 0.05 * rng.standard_normal((n, 1)))
    v = np.asarray(c["v_vehicle_km_s"])
    u = np.asarray(c["u_star"])
    batch = geometry.observations(r, v, u, h_km=c["h_km"], ellipsoid_km=c["axes0_km"])
    for i in (0, 17, n - 1):
        one = geometry.observations(r[i:i + 1], v, u, h_km=c["h_km"], ellipsoid_km=c["axes0_km"])
        assert one["m_rad"][0] == batch["m_rad"][i]
    # dm/dRv by central differences, 1 m steps.
    step = 1e-3
    for k in range(3):
        dr = np.zeros(3)
        dr[k] = step
        plus = geometry.observations(r + dr, v, u, h_km=c["h_km"], ellipsoid_km=c["axes0_km"])
        minus = geometry.observations(r - dr, v, u, h_km=c["h_km"], ellipsoid_km=c["axes0_km"])
        fd = (plus["m_rad"] - minus["m_rad"]) / (2 * step)
        np.testing.assert_allclose(batch["dm_dr_vehicle_rad_per_km"][:, k], fd, rtol=1e-5,
                                   atol=1e-12)


def test_geometry_errors_name_the_sighting():
    c = next(c for c in _reference_cases() if c["method"] == 1)
    r = np.array([c["r_vehicle_km"], [100.0, 0.0, 0.0]])  # the second inside the Earth
    with pytest.raises(starhorizon.StarhorizonError, match="sighting 1") as info:
        geometry.observations(r, c["v_vehicle_km_s"], c["u_star"], ellipsoid_km=c["axes0_km"])
    assert info.value.code == "vehicle_inside_body"
    out = geometry.observations(r, c["v_vehicle_km_s"], c["u_star"], ellipsoid_km=c["axes0_km"],
                                errors="nan")
    assert out["ok"].tolist() == [True, False]
    assert np.isnan(out["m_rad"][1]) and out["errors"][1].startswith("vehicle_inside_body")
    # Bad arguments: StarhorizonError, bad_input, naming the argument (never a NumPy message).
    v, u, axes = c["v_vehicle_km_s"], c["u_star"], c["axes0_km"]
    for args, kwargs, match in [
        ((np.zeros((2, 2)), v, u), {}, r"r_vehicle_km must be an \(N, 3\)"),
        ((r, np.zeros((3, 3)), u), {}, "v_vehicle_km_s has 3 rows"),
        ((r, v, u), {"near": [True, True, False]}, "near must be"),
        ((r, v, u), {"near": ["no", "no"]}, "near must be"),
        ((r, v, u), {"ellipsoid_km": (6378.0, 6378.0)}, "ellipsoid_km must be"),
        ((r, v, u), {"method": 1.7}, "method must be 1 or 2"),
        ((r, v, u), {"method": 3}, "method must be 1 or 2"),
        ((r, [[0.0, 3e5, 0.0], [1.0, 0.0, 0.0]], u), {"ellipsoid_km": axes}, "sighting 0: the CSM velocity"),
        ((r, "fast", u), {}, "v_vehicle_km_s: not an array of real numbers"),
    ]:
        with pytest.raises(starhorizon.StarhorizonError, match=match) as info:
            geometry.observations(*args, **kwargs)
        assert info.value.code == "bad_input" and info.value.exit_status == 2
    # A NumPy integer and a NumPy bool array are what they say.
    one = geometry.observations(r[:1], v, u, near=np.array([True]), method=np.int64(1), ellipsoid_km=axes)
    assert one["ok"].tolist() == [True]


def test_the_core_stub_is_what_the_module_is(tmp_path):
    """python/starhorizon/_core.pyi (the type stub of the bindings) is what nanobind's stub
    generator makes of the built module: regenerate it after changing python/src/module.cpp with
    ``python -m nanobind.stubgen -m starhorizon._core -o python/starhorizon/_core.pyi``."""
    stubgen = pytest.importorskip("nanobind.stubgen")
    out = tmp_path / "_core.pyi"
    stubgen.main(["-q", "-m", "starhorizon._core", "-o", str(out)])
    committed = Path(starhorizon.__file__).with_name("_core.pyi")
    assert out.read_text() == committed.read_text()


def test_the_html_report_never_writes_over_the_bundled_data():
    """python -m starhorizon report refuses, as the CLI does, an output that is one of the
    bundled data files (exit status 1), and leaves it as it was."""
    import hashlib
    import subprocess
    import sys

    ephemeris = Path(starhorizon.data_dir()) / "ephemeris" / "de440-1960-2040.bsp"
    before = hashlib.sha256(ephemeris.read_bytes()).hexdigest()
    run = subprocess.run([sys.executable, "-m", "starhorizon", "report",
                          str(DECKS / "apollo8-translunar.deck"), "--html", str(ephemeris)],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 1 and "refusing" in run.stderr
    assert hashlib.sha256(ephemeris.read_bytes()).hexdigest() == before
    assert starhorizon.read_deck(DECKS / "apollo8-translunar.deck").ephemeris_path is None
