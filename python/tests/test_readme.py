"""The examples of README.md ("Python") and docs/python.md run as written: every ```python block of
docs/python.md, and both Dask examples on a local 2-worker cluster in place of the scheduler
they name (tcp://scheduler:8786)."""

import re
import subprocess
import sys

import pytest

from conftest import REPO

# docs/python.md's examples run apart from the others, each with the reason.
NOT_RUN = {"## Monte Carlo on Dask": "needs a Dask cluster: test_dask_examples_run gives it one"}


def _python_block(path, heading):
    text = (REPO / path).read_text()
    section = text[text.index(heading):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def _sections_with_examples(path):
    """The headings (## and ###) of the sections of `path` that hold a ```python block."""
    headings = []
    heading = None
    for line in (REPO / path).read_text().splitlines():
        if re.match(r"#{2,3} ", line):
            heading = line
        elif line.startswith("```python") and heading not in headings:
            headings.append(heading)
    return headings


def _run(path, heading, tmp_path, monkeypatch):
    code = _python_block(path, heading)
    (tmp_path / "data").symlink_to(REPO / "data")  # the examples' paths are the repository's
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(code, f"{path} ({heading})", "exec"), namespace)
    return namespace


@pytest.mark.parametrize("path, heading", [("README.md", "## Python"),
                                           ("docs/python.md", "## A first session")])
def test_example_runs(path, heading, tmp_path, monkeypatch, capsys):
    namespace = _run(path, heading, tmp_path, monkeypatch)
    assert (tmp_path / "residuals.png").stat().st_size > 10_000
    if path == "README.md":
        printed = capsys.readouterr().out.split()
        assert printed[:2] == ["CONVERGED", "25.75648123871211"]
        assert namespace["mc"].run_errors[0].shape == (500, 2)
        assert namespace["nav"].batches[0].solutions[0].vector.r_brcs_km.shape == (3,)


OTHER_SECTIONS = [h for h in _sections_with_examples("docs/python.md")
                  if h not in NOT_RUN and h != "## A first session"]


def test_every_example_of_the_python_doc_is_run():
    assert set(_sections_with_examples("docs/python.md")) == \
        set(OTHER_SECTIONS) | set(NOT_RUN) | {"## A first session"}
    assert len(OTHER_SECTIONS) >= 4


@pytest.mark.parametrize("heading", OTHER_SECTIONS)
def test_python_doc_example_runs(heading, tmp_path, monkeypatch, capsys):
    pytest.importorskip("pandas")
    namespace = _run("docs/python.md", heading, tmp_path, monkeypatch)
    printed = capsys.readouterr().out
    if heading == "## Errors":
        assert printed.splitlines()[0] == "data/decks/no-such.deck io 2"
        assert printed.splitlines()[1].startswith("deck: card ")
    if heading == "## Times: ISO-8601 and datetime":
        assert printed.strip() == "004:00:00.000432"
    if heading == "## Tables as pandas DataFrames":
        assert len(namespace["marks"]) == 30


SCHEDULER = 'Client("tcp://scheduler:8786")'


def _dask_block(path):
    """The block of `path` that gives monte_carlo a client."""
    text = (REPO / path).read_text()
    (code,) = [b for b in re.findall(r"```[a-z]*\n(.*?)```", text, re.S) if "client=" in b]
    assert SCHEDULER in code
    return code


@pytest.fixture(scope="module")
def local_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as cluster:
        yield cluster


def test_dask_examples_run(local_cluster, tmp_path, monkeypatch):
    """README's and docs/python.md's Dask examples, the scheduler's address the only change:
    the same runs and seed, so the same statistics; both batches consistent."""
    (tmp_path / "data").symlink_to(REPO / "data")
    monkeypatch.chdir(tmp_path)
    results = []
    for path in ("README.md", "docs/python.md"):
        code = "import starhorizon\n" + _dask_block(path).replace(SCHEDULER, "Client(__cluster__)")
        namespace = {"__cluster__": local_cluster}
        exec(compile(code, f"{path} (Dask)", "exec"), namespace)
        results.append(namespace["mc"].to_dict())
    assert results[0] == results[1]
    assert results[0]["runs"] == 1000
    assert [s["consistent"] for s in results[0]["solutions"]] == [True, True]


def _module_commands():
    """Every `python -m starhorizon ...` command of README.md and docs/*.md: code spans and the
    indented blocks' lines (a trailing comment dropped), with the document each is in."""
    found = {}
    for path in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        text = path.read_text()
        spans = re.findall(r"`(python -m starhorizon[^`]*)`", text)
        spans += [re.sub(r"\s+#.*", "", line) for line in
                  re.findall(r"^    (python -m starhorizon.*)$", text, re.M)]
        for command in spans:
            found.setdefault(" ".join(command.split()), path.name)
    return found


# How each command runs: the synopses with the bundled deck and a file of the test's put in.
MODULE_RUNS = {
    "python -m starhorizon": ["--help"],
    "python -m starhorizon report": ["report", "--help"],
    "python -m starhorizon report data/decks/apollo8-translunar.deck --html translunar.html":
        ["report", "data/decks/apollo8-translunar.deck", "--html", "translunar.html"],
    "python -m starhorizon report DECK --html FILE":
        ["report", "data/decks/apollo8-translunar.deck", "--html", "page.html"],
}


def test_every_module_command_of_the_documents_runs(tmp_path):
    """The package's command line as the documents show it: each command exits 0 (and a page
    it writes is a page); a command the documents add must be added to MODULE_RUNS."""
    commands = _module_commands()
    assert set(commands) == set(MODULE_RUNS), f"commands of the documents: {commands}"
    (tmp_path / "data").symlink_to(REPO / "data")
    for command, args in MODULE_RUNS.items():
        done = subprocess.run([sys.executable, "-m", "starhorizon", *args], cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, (command, done.stderr[-2000:])
        if "--html" in args:
            page = (tmp_path / args[args.index("--html") + 1]).read_text()
            assert page.startswith("<!DOCTYPE html>") and "CONVERGED" in page
