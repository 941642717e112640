"""Attribute access over the CLI's JSON (docs/json-schema.md), with NumPy arrays for numbers, and
the tables as pandas DataFrames (``to_pandas()``)."""

from __future__ import annotations

import copy
from typing import Any, Iterator

import numpy as np

from . import _frames


def _numeric(values: list) -> bool:
    """A non-empty list of numbers, or of such lists (vectors, matrices): an array."""
    if not values:
        return False
    for v in values:
        if isinstance(v, list):
            if not _numeric(v):
                return False
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
    return True


def _wrap(value: Any) -> Any:
    if isinstance(value, dict):
        if "observations" in value and isinstance(value["observations"], list):
            return Solution(value)
        return Record(value)
    if isinstance(value, list):
        if _numeric(value):
            return np.asarray(value, dtype=float)
        return [_wrap(v) for v in value]
    return value


class Record:
    """One object of the JSON: its members as attributes (``solution.h_km``) and items.

    Objects become ``Record``; lists of numbers (vectors, matrices) become float64 NumPy arrays;
    other lists stay lists. ``to_dict()`` gives the JSON object itself (a deep copy), so that
    ``result.to_dict()`` equals what the CLI writes with ``--json``.
    """

    __slots__ = ("_data",)

    def __init__(self, data: dict) -> None:
        self._data = data

    def __getattr__(self, name: str) -> Any:
        try:
            return _wrap(self._data[name])
        except KeyError:
            raise AttributeError(
                f"{type(self).__name__} has no member '{name}' (members: {', '.join(self._data)})"
            ) from None

    def __getitem__(self, name: str) -> Any:
        return _wrap(self._data[name])

    def __contains__(self, name: str) -> bool:
        return name in self._data

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def keys(self):
        return self._data.keys()

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self._data))

    def to_dict(self) -> dict:
        """The JSON object, as the CLI writes it (a deep copy)."""
        return copy.deepcopy(self._data)

    def __repr__(self) -> str:
        shown = ", ".join(
            f"{k}={v!r}" for k, v in self._data.items() if not isinstance(v, (dict, list))
        )
        return f"{type(self).__name__}({shown})"


class ResidualTable:
    """A solution's final residual table, one NumPy array a column (one entry an observation).

    The columns are the members of ``observations[]`` in docs/json-schema.md, with their units
    in their names: ``tt_s``, ``residual_mrad``, ``prefit_residual_mrad``, ``computed_mrad``,
    ``trunnion_deg``, ``range_km``, ``effective_height_km``, ``dm_dh_mrad_per_km``,
    ``weight``, ``weight_k``, ``sfov_deg``, ``nrot_deg``, ``card``, ``used``, ``r_horizon_km``
    (N x 3) and the text columns ``star``, ``star_name``, ``horizon`` ("N"/"F"), ``time``,
    ``time_utc``, ``edit``, ``rejection`` (object arrays, None where the JSON has null). Numbers
    that are null in the JSON (a rejected mark's residual) are NaN.
    """

    def __init__(self, observations: list[dict]) -> None:
        self._observations = observations
        self._columns: dict[str, np.ndarray] = {}
        names: list[str] = []
        for obs in observations:
            for k in obs:
                if k not in names:
                    names.append(k)
        for name in names:
            values = [obs.get(name) for obs in observations]
            present = [v for v in values if v is not None]
            if present and all(isinstance(v, bool) for v in present):
                self._columns[name] = np.array([bool(v) for v in values], dtype=bool)
            elif present and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in present
            ):
                self._columns[name] = np.array(
                    [np.nan if v is None else v for v in values], dtype=float
                )
            elif present and all(isinstance(v, list) for v in present):
                width = len(present[0])
                self._columns[name] = np.array(
                    [[np.nan] * width if v is None else v for v in values], dtype=float
                )
            else:
                self._columns[name] = np.array(values, dtype=object)

    @property
    def columns(self) -> list[str]:
        """The column names, in the JSON's order."""
        return list(self._columns)

    def __len__(self) -> int:
        return len(next(iter(self._columns.values()))) if self._columns else 0

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise AttributeError(f"the residual table has no column '{name}'") from None

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def to_pandas(self):
        """The table as a pandas DataFrame, one row a mark in time order (needs the extra
        ``starhorizon[pandas]``): the JSON's members as columns, ``card`` int64, ``time_utc``
        datetime64[ns, UTC] (the instant of ``tt_s`` to the microsecond; the JSON's text has
        milliseconds), ``r_horizon_km`` as ``r_horizon_x_km``, ``r_horizon_y_km``,
        ``r_horizon_z_km``; NaN and None where the JSON has null."""
        return _frames.residual_frame(self._observations)

    def __repr__(self) -> str:
        return f"ResidualTable({len(self)} observations: {', '.join(self._columns)})"


class Iterations(list):
    """A solution's ``iterations``: a list of :class:`Record` (entry 0 the a priori with the
    prefit statistics, then one a completed iteration), and :meth:`to_pandas`."""

    def __init__(self, iterations: list[dict]) -> None:
        super().__init__(Record(i) for i in iterations)
        self._iterations = iterations

    def to_pandas(self):
        """The iterations as a pandas DataFrame, one row an iteration (needs the extra
        ``starhorizon[pandas]``): ``iteration`` and ``used`` int64, the (h, bT) covariance as
        ``covariance_h_h_km2``, ``covariance_h_bias_km_mrad``, ``covariance_bias_bias_mrad2``."""
        return _frames.iteration_frame(self._iterations)


class Solution(Record):
    """One batch's solution by one method (docs/json-schema.md, ``solutions[]``)."""

    __slots__ = ()

    def _final(self, name: str):
        iterations = self._data.get("iterations") or []
        return _wrap(iterations[-1][name]) if iterations else None

    # The final solution: the last entry of ``iterations`` (the a priori when no iteration was
    # completed; None when there is none, e.g. a batch whose geometry failed).
    @property
    def h_km(self) -> float | None:
        """h at the final iterate (km): ``iterations[-1].h_km``."""
        return self._final("h_km")

    @property
    def sigma_h_km(self) -> float | None:
        """The sigma of h at the final iterate (km)."""
        return self._final("sigma_h_km")

    @property
    def bias_mrad(self) -> float | None:
        """bT at the final iterate (mrad)."""
        return self._final("bias_mrad")

    @property
    def sigma_bias_mrad(self) -> float | None:
        """The sigma of bT at the final iterate (mrad)."""
        return self._final("sigma_bias_mrad")

    @property
    def covariance(self) -> np.ndarray | None:
        """The (h km, bT mrad) covariance at the final iterate, 2 x 2."""
        return self._final("covariance")

    @property
    def iterations(self) -> Iterations:
        """The a priori and each iteration (``iterations[]``), with ``to_pandas()``."""
        return Iterations(self._data.get("iterations") or [])

    @property
    def residuals(self) -> ResidualTable:
        """The final residual table as NumPy arrays (``observations[]``, a column an array)."""
        return ResidualTable(self._data["observations"])
