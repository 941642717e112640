"""The rules the package shares with the CLI, which are the C++ library's (starhorizon/frontend/):
every library error a StarhorizonError with the CLI's exit status, the safe writer of the HTML
page, telling a scenario from a deck, the Monte Carlo's bounds and Ctrl-C, strict arguments."""

import hashlib
import os
from pathlib import Path
import pickle
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import starhorizon
from starhorizon import _core, geometry, html_report

from conftest import DECKS, SCENARIOS

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))


def run_python(*args, env=ENV, **kwargs):
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=env,
                          check=False, **kwargs)


def leftovers(folder):
    return [p for p in os.listdir(folder) if p.startswith(".") and len(p.rsplit(".", 1)[-1]) == 6]


# --- exit statuses and errors ----------------------------------------------------------------

def test_exit_statuses_are_the_libraries():
    assert [int(s) for s in starhorizon.ExitStatus] == [0, 1, 2, 3, 4, 5]
    for code, status in [("bad_input", 2), ("io", 2), ("usage", 1), ("singular_matrix", 4),
                         ("invalid_argument", 4), ("internal", 4)]:
        assert starhorizon.StarhorizonError("x", code).exit_status == status
        assert _core.exit_status_for_code(code) == status


def test_a_library_error_is_never_a_bare_runtime_error():
    sc = starhorizon.read_scenario(SCENARIOS / "apollo8-translunar.json")
    mc = _core.MonteCarlo(sc._core, 10, 1, 1)
    with pytest.raises(starhorizon.StarhorizonError) as info:
        mc.run(5, 2)  # Error(invalid_argument): runs outside [0, runs)
    assert type(info.value) is starhorizon.StarhorizonValueError  # also a ValueError
    assert isinstance(info.value, ValueError)
    assert info.value.code == "invalid_argument" and info.value.exit_status == 4
    assert "are not within [0, 10)" in info.value.message
    with pytest.raises(starhorizon.StarhorizonError) as result:
        mc.result()  # before every run was added
    assert result.value.code == "invalid_argument"


def test_out_of_memory_is_a_memory_error_of_the_library():
    """std::bad_alloc (a Monte Carlo chunk of 10 million runs in a 1.5 GB address space) is a
    StarhorizonMemoryError: a MemoryError and a StarhorizonError, code internal, status 4."""
    script = f"""
import resource, sys
import starhorizon
from starhorizon import _core
sc = starhorizon.read_scenario({str(SCENARIOS / "apollo8-translunar.json")!r})
mc = _core.MonteCarlo(sc._core, 10_000_000, 1, 1)
resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, resource.RLIM_INFINITY))
try:
    mc.run(0, 10_000_000)
except starhorizon.StarhorizonMemoryError as e:
    assert isinstance(e, MemoryError) and e.code == "internal" and e.exit_status == 4, e
    print(e.message)
    sys.exit(0)
sys.exit(1)
"""
    run = run_python("-c", script, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout == "starhorizon: out of memory\n"


def test_errors_pickle_with_their_class():
    for error in (starhorizon.StarhorizonMemoryError("starhorizon: out of memory", "internal"),
                  starhorizon.OutputIsInputError("starhorizon: --html 'x' is the deck", "usage"),
                  starhorizon.StarhorizonValueError("x.deck: card 3: bad", "bad_input"),
                  starhorizon.StarhorizonOSError("cannot read 'x': it is a folder", "io", "x"),
                  starhorizon.StarhorizonFileNotFoundError("cannot read scenario file 'y'", "io", "y")):
        again = pickle.loads(pickle.dumps(error))
        assert type(again) is type(error) and again.message == error.message
        assert again.exit_status == error.exit_status and str(again) == error.message
        assert getattr(again, "filename", None) == getattr(error, "filename", None)


@pytest.mark.parametrize("unbuffered", ["", "1"])
def test_help_to_a_full_standard_output_exits_2(unbuffered):
    """As the CLI's --help: whether the write fails at once (PYTHONUNBUFFERED) or at the flush."""
    env = {k: v for k, v in ENV.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    with open("/dev/full", "w") as full:
        run = subprocess.run([sys.executable, "-m", "starhorizon", "--help"], stdout=full,
                             stderr=subprocess.PIPE, text=True, env=env, check=False)
    assert run.returncode == 2, run.stderr
    assert run.stderr == "starhorizon: cannot write standard output: No space left on device\n"


# --- the HTML page through the library's writer ----------------------------------------------

def test_the_page_appended_to_its_deck_is_refused(tmp_path):
    """``python -m starhorizon report D --html - >> D``: standard output is the deck."""
    deck = tmp_path / "x.deck"
    shutil.copy(DECKS / "apollo8-translunar.deck", deck)
    before = deck.read_bytes()
    with open(deck, "a") as out:
        run = subprocess.run([sys.executable, "-m", "starhorizon", "report", str(deck), "--html", "-"],
                             stdout=out, stderr=subprocess.PIPE, text=True, env=ENV, check=False)
    assert run.returncode == 1, run.stderr
    assert run.stderr == (f"starhorizon: --html - (standard output) is the deck '{deck}', an input: "
                          "refusing to overwrite it\n")
    assert deck.read_bytes() == before


def test_the_page_appended_to_the_decks_ephemeris_or_the_bundled_data_is_refused(tmp_path):
    data = tmp_path / "data"
    shutil.copytree(Path(starhorizon.data_dir()) / "stars", data / "stars")
    shutil.copytree(Path(starhorizon.data_dir()) / "ephemeris", data / "ephemeris")
    spk = tmp_path / "copy.bsp"
    shutil.copy(data / "ephemeris" / "de440-1960-2040.bsp", spk)
    deck = tmp_path / "x.deck"
    deck.write_text((DECKS / "apollo8-translunar.deck").read_text()
                    .replace("OPTICS NOTE\n", "OPTICS NOTE\nEPHEMERIS copy.bsp\n", 1))
    env = dict(ENV, STARHORIZON_DATA_DIR=str(data))
    for target, what in [(spk, "the deck's EPHEMERIS file"),
                         (data / "ephemeris" / "de440-1960-2040.provenance", "the bundled data file"),
                         (data / "stars" / "apollo-navigation-stars.tsv", "the bundled data file")]:
        before = hashlib.sha256(target.read_bytes()).hexdigest()
        with open(target, "a") as out:
            run = subprocess.run([sys.executable, "-m", "starhorizon", "report", str(deck), "--html", "-"],
                                 stdout=out, stderr=subprocess.PIPE, text=True, env=env, check=False)
        assert run.returncode == 1, run.stderr
        assert f"is {what} '" in run.stderr
        assert hashlib.sha256(target.read_bytes()).hexdigest() == before
        # and named as the file
        run = run_python("-m", "starhorizon", "report", deck, "--html", target, env=env)
        assert run.returncode == 1 and f"is {what} '" in run.stderr
        assert hashlib.sha256(target.read_bytes()).hexdigest() == before
    assert leftovers(tmp_path) == [] and leftovers(data / "ephemeris") == []


def test_write_html_is_the_librarys_writer(tmp_path):
    out = tmp_path / "page.html"
    out.write_text("old page")
    with pytest.raises(starhorizon.StarhorizonError) as info:
        html_report.write_html("/dev/full", "<p>" + "x" * 100000 + "</p>")
    assert info.value.code == "io" and info.value.exit_status == 2
    assert info.value.message == "cannot write --html '/dev/full': No space left on device"
    with pytest.raises(starhorizon.StarhorizonError, match="nowhere"):
        html_report.write_html(tmp_path / "nowhere" / "page.html", "<p>new</p>")
    def no_memory():
        raise MemoryError()

    with pytest.raises(MemoryError):
        html_report.write_html(out, no_memory)
    assert out.read_text() == "old page" and leftovers(tmp_path) == []
    with pytest.raises(html_report.OutputIsInputError) as refused:
        html_report.write_html(Path(starhorizon.data_dir()) / "ephemeris" / "de440-1960-2040.provenance",
                               "<p>no</p>")
    assert refused.value.exit_status == 1 and "is the bundled data file" in refused.value.message
    html_report.write_html(out, b"<p>bytes</p>")
    assert out.read_bytes() == b"<p>bytes</p>"


def test_sigterm_while_the_page_is_written_leaves_nothing(tmp_path):
    """SIGTERM (its default action in Python) during the write: the temporary file is removed."""
    fifo = tmp_path / "fifo.html"
    os.mkfifo(fifo)
    script = f"""
import sys
from starhorizon import _core
o = _core.Outputs()
o.output("--report", {str(tmp_path / "first.html")!r}, lambda: "x" * 100000)
o.output("--html", {str(fifo)!r}, lambda: "page")  # waits for a reader of the FIFO
print("writing", flush=True)
o.write_all()
"""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, env=ENV, text=True)
    assert proc.stdout.readline() == "writing\n"
    for _ in range(400):
        if leftovers(tmp_path):
            break
        time.sleep(0.05)
    assert leftovers(tmp_path), "no temporary file"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == -signal.SIGTERM
    assert sorted(os.listdir(tmp_path)) == ["fifo.html"]


# --- inputs ----------------------------------------------------------------------------------

def test_plan_of_endless_white_space_stops_and_says_so(tmp_path):
    fifo = tmp_path / "spaces"
    os.mkfifo(fifo)

    def spaces():
        try:
            with open(fifo, "wb") as f:
                while True:
                    f.write(b" " * 65536)
        except (BrokenPipeError, OSError):
            pass

    writer = threading.Thread(target=spaces, daemon=True)
    writer.start()
    with pytest.raises(starhorizon.StarhorizonError) as info:
        starhorizon.plan(fifo)
    writer.join(timeout=10)
    assert info.value.code == "bad_input"
    assert info.value.message == "spaces: the first 1000000 bytes are white space: neither a deck nor a scenario"


def test_a_scenario_is_read_by_the_librarys_reader(tmp_path):
    sc = starhorizon.read_scenario(SCENARIOS / "apollo8-translunar.json")
    assert sc.text == (SCENARIOS / "apollo8-translunar.json").read_text()
    assert sc.source == "apollo8-translunar.json"
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(starhorizon.StarhorizonError) as info:
        starhorizon.read_scenario(fifo)  # never opened: no writer needed
    assert info.value.code == "io" and "not a regular file" in info.value.message


# --- the Monte Carlo -------------------------------------------------------------------------

def test_chunk_runs_is_bounded_as_documented():
    scenario = SCENARIOS / "apollo8-translunar.json"
    for chunk_runs in (0, 4097, 10**7):
        with pytest.raises(starhorizon.StarhorizonError, match=f"chunk_runs {chunk_runs} is not a whole number from 1 to 4096"):
            starhorizon.monte_carlo(scenario, runs=10, chunk_runs=chunk_runs)
    a = starhorizon.monte_carlo(scenario, runs=10, threads=1, chunk_runs=4096)
    assert a.to_dict() == starhorizon.monte_carlo(scenario, runs=10, threads=1, chunk_runs=3).to_dict()


def test_ctrl_c_stops_a_long_monte_carlo_within_a_second():
    """The navigation scenario: 4096 runs a chunk took a minute before Ctrl-C was seen."""
    script = f"""
import starhorizon
sc = starhorizon.read_scenario({str(SCENARIOS / "apollo8-navigation.json")!r})
print("running", flush=True)
try:
    starhorizon.monte_carlo(sc, runs=100000, threads=2)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=ENV, text=True)
    try:
        assert proc.stdout.readline() == "running\n"
        time.sleep(1.0)  # into the first chunk
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - start
    finally:
        proc.kill()
    assert out == "interrupted\n", err
    assert elapsed < 1.5, f"{elapsed:.2f} s to honour Ctrl-C"


# --- strict arguments of the geometry --------------------------------------------------------

def _sighting():
    """The first method-1 case of tests/data/geometry-vectors.json, as (r, v, u) (1, 3) arrays."""
    import json

    from conftest import REPO

    cases = json.loads((REPO / "tests" / "data" / "geometry-vectors.json").read_text())["geometry"]
    c = next(c for c in cases if c["method"] == 1 and c["axes0_km"][0] > 6000)
    return (np.array([c["r_vehicle_km"]]), np.array([c["v_vehicle_km_s"]]), np.array([c["u_star"]]))


def test_geometry_refuses_a_star_line_that_is_not_a_unit_vector():
    r, v, u = _sighting()
    assert geometry.observations(r, v, u)["ok"].all()
    for errors in ("raise", "nan"):
        with pytest.raises(starhorizon.StarhorizonError) as info:
            geometry.observations(r, v, 1.01 * u, errors=errors)
        assert info.value.code == "bad_input" and info.value.exit_status == 2
        assert info.value.message.startswith("sighting 0: u_star is not a unit vector: |v| = 1.01")
    with pytest.raises(starhorizon.StarhorizonError, match="u_landmark is not a unit vector"):
        geometry.observations(r, v, u, method=2, u_landmark=[[0.0, 0.0, 2.0]])
    within = u * (1 + 5e-7)  # within the stated 1e-6: a unit vector
    assert geometry.observations(r, v, within)["ok"].all()


def test_geometry_refuses_complex_strings_and_booleans():
    r, v, u = _sighting()
    for args, kwargs, match in [
        ((r + 0j, v, u), {}, r"r_vehicle_km: not an array of real numbers \(its elements are complex128\)"),
        ((r, v, u + 1e-3j), {}, "u_star: not an array of real numbers"),
        ((r, v.astype(str), u), {}, "v_vehicle_km_s: not an array of real numbers"),
        ((r, [[True, False, True]], u), {}, "v_vehicle_km_s: not an array of real numbers"),
        ((r, v, u), {"h_km": "24"}, "h_km must be a real number, got '24'"),
        ((r, v, u), {"h_km": 24 + 0j}, "h_km must be a real number"),
        ((r, v, u), {"bias_mrad": True}, "bias_mrad must be a real number, got True"),
        ((r, v, u), {"ellipsoid_km": ("6378", "6378", "6357")}, "ellipsoid_km must be"),
    ]:
        with pytest.raises(starhorizon.StarhorizonError, match=match) as info:
            geometry.observations(*args, **kwargs)
        assert info.value.code == "bad_input"
    # Integers and NumPy numbers are real numbers.
    one = geometry.observations(r.astype(np.int64), v, u, h_km=np.float32(24), bias_mrad=np.int16(0))
    assert one["ok"].all()
