"""The examples of README.md ("Python") and docs/python.md run as written: every ```python block of
docs/python.md but the Dask one (it needs a cluster's scheduler)."""

import re

import pytest

from conftest import REPO

# docs/python.md's examples that are not run, each with the reason.
NOT_RUN = {"## Monte Carlo on Dask": "needs a Dask scheduler at tcp://scheduler:8786"}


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
