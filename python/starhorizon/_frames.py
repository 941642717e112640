"""The results' tables as pandas DataFrames (``to_pandas()``): pandas is an optional dependency,
the extra ``starhorizon[pandas]``, imported only when a frame is made.

Every frame holds the JSON's numbers as they are (docs/json-schema.md), with pandas' types: cards,
iteration numbers, run numbers and mark counts int64; times ``datetime64[ns, UTC]`` (from the
JSON's ``tt_s`` by the library's own UTC, leap seconds and all); booleans bool; a vector a column
an axis, its unit after the axis (``r_horizon_km`` -> ``r_horizon_x_km``, ``r_horizon_y_km``,
``r_horizon_z_km``); JSON nulls NaN (numbers) or None (text).
"""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import numpy as np

from . import _times

_EXTRA = "starhorizon[pandas]"
# Unit suffixes of the JSON's member names, the longest first (a vector's axis goes before its unit).
_UNITS = ("km_s", "km", "mrad", "deg", "m_s", "m")
_AXES = ("x", "y", "z")
# Each solved parameter's unit (docs/json-schema.md, ``parameters``).
PARAMETER_UNITS = {"h": "km", "bias": "mrad", "x": "km", "y": "km", "z": "km",
                   "vx": "km_s", "vy": "km_s", "vz": "km_s"}

# The (h km, bT mrad) covariance's entries, each a column (the matrix is symmetric).
_COVARIANCE = ((0, 0, "covariance_h_h_km2"), (0, 1, "covariance_h_bias_km_mrad"),
               (1, 1, "covariance_bias_bias_mrad2"))


def pandas():
    """The pandas module, or an ImportError that names the extra to install."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            f"to_pandas() needs pandas, an optional dependency of starhorizon: "
            f"pip install '{_EXTRA}' (or pip install pandas)", name="pandas") from e
    return pandas


def axis_name(name: str, axis: str) -> str:
    """The column of one axis of a vector member: r_horizon_km, "x" -> r_horizon_x_km."""
    for unit in _UNITS:
        if name.endswith("_" + unit):
            return f"{name[:-len(unit) - 1]}_{axis}_{unit}"
    return f"{name}_{axis}"


def _member_names(rows: Iterable[dict]) -> list[str]:
    names: list[str] = []
    for row in rows:
        for k in row:
            if k not in names:
                names.append(k)
    return names


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _columns(rows: Sequence[dict], integers: frozenset, matrices: dict) -> dict[str, Any]:
    """The columns of a list of JSON objects, one row an object, in the JSON's order.

    `integers`: the members that are whole numbers (int64); `matrices`: {member: [(row, column,
    name), ...]}, the entries of a matrix member that become columns. Vectors of three numbers
    become a column an axis."""
    columns: dict[str, Any] = {}
    for name in _member_names(rows):
        values = [row.get(name) for row in rows]
        present = [v for v in values if v is not None]
        if name in integers:
            columns[name] = np.array(values, dtype=np.int64)
        elif name in matrices:
            for i, j, column in matrices[name]:
                columns[column] = np.array([np.nan if v is None else v[i][j] for v in values],
                                           dtype=float)
        elif present and all(isinstance(v, bool) for v in present):
            columns[name] = np.array(values, dtype=bool if len(present) == len(values) else object)
        elif present and all(_is_number(v) for v in present):
            columns[name] = np.array([np.nan if v is None else v for v in values], dtype=float)
        elif present and all(isinstance(v, list) and len(v) == 3 and all(map(_is_number, v))
                             for v in present):
            for k, axis in enumerate(_AXES):
                columns[axis_name(name, axis)] = np.array(
                    [np.nan if v is None else v[k] for v in values], dtype=float)
        else:
            columns[name] = np.array(values, dtype=object)
    return columns


def residual_frame(observations: Sequence[dict]):
    """A solution's final residual table (``observations[]``), one row a mark in time order."""
    pd = pandas()
    index = pd.RangeIndex(len(observations))
    columns = _columns(observations, frozenset({"card"}), {})
    if "tt_s" in columns:
        # The JSON's time_utc is text to the millisecond; this is the instant itself.
        columns["time_utc"] = pd.Series(
            pd.DatetimeIndex(_times.utc_datetime64(columns["tt_s"])).tz_localize("UTC"), index=index)
    return pd.DataFrame(columns, index=index)


def iteration_frame(iterations: Sequence[dict]):
    """A solution's iterations (``iterations[]``), one row an iteration (0: the a priori), the
    (h, bT) covariance as its three entries ``covariance_h_h_km2``, ``covariance_h_bias_km_mrad``,
    ``covariance_bias_bias_mrad2``."""
    pd = pandas()
    columns = _columns(iterations, frozenset({"iteration", "used"}), {"covariance": _COVARIANCE})
    return pd.DataFrame(columns, index=pd.RangeIndex(len(iterations)))


def monte_carlo_frame(solutions: Sequence[dict], run_errors: Sequence[np.ndarray],
                      failed_runs: Sequence[np.ndarray], runs: int):
    """A Monte Carlo's runs: one row a solved run of a solution (``batch``, ``method``, ``run``,
    the run's number from 0), its error estimate - truth a column a solved parameter,
    ``error_h_km``, ``error_bias_mrad``, ``error_x_km`` ... ``error_vz_km_s`` (NaN in the rows of
    a solution that does not solve for it)."""
    pd = pandas()
    order = list(PARAMETER_UNITS)
    solved = [p for p in order if any(p in s["parameters"] for s in solutions)]
    parts = []
    for s, errors, failed in zip(solutions, run_errors, failed_runs):
        run = np.delete(np.arange(runs, dtype=np.int64), failed)
        n = len(run)
        part = {"batch": np.array([s["batch"]] * n, dtype=object),
                "method": np.full(n, s["method"], dtype=np.int64), "run": run}
        for p in solved:
            column = f"error_{p}_{PARAMETER_UNITS[p]}"
            part[column] = errors[:, s["parameters"].index(p)] if p in s["parameters"] \
                else np.full(n, np.nan)
        parts.append(pd.DataFrame(part))
    if not parts:
        return pd.DataFrame({"batch": [], "method": np.zeros(0, np.int64), "run": np.zeros(0, np.int64)})
    return pd.concat(parts, ignore_index=True)
