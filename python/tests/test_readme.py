"""The examples of README.md ("Python") and docs/python.md ("A first session") run as written."""

import os
import re

import pytest

from conftest import REPO


def _python_block(path, heading):
    text = (REPO / path).read_text()
    section = text[text.index(heading):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.mark.parametrize("path, heading", [("README.md", "## Python"),
                                           ("docs/python.md", "## A first session")])
def test_example_runs(path, heading, tmp_path, monkeypatch, capsys):
    code = _python_block(path, heading)
    (tmp_path / "data").symlink_to(REPO / "data")  # the examples' paths are the repository's
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(code, f"{path} ({heading})", "exec"), namespace)
    assert (tmp_path / "residuals.png").stat().st_size > 10_000
    if path == "README.md":
        printed = capsys.readouterr().out.split()
        assert printed[:2] == ["CONVERGED", "25.75648123871211"]
        assert namespace["mc"].run_errors[0].shape == (500, 2)
        assert namespace["nav"].batches[0].solutions[0].vector.r_brcs_km.shape == (3,)
