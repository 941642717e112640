"""Instants between Python and the library: ISO-8601 strings and ``datetime`` objects in, the
library's TT seconds since J2000.0 out, and back as ``datetime64[ns]`` (UTC).

The time scales are the library's own (astro/time.hpp, ERFA): UTC's leap seconds and, before
1972, its rubber seconds (TAI - UTC drifting by 2.6 ms a day in 1968) are its, through the
bindings, never a table kept here.
"""

from __future__ import annotations

import datetime as _dt
from fractions import Fraction
import re
from typing import Any, Optional

import numpy as np

from . import _core
from ._errors import bad_input

# 1968-12-21T12:51:00Z, 1968-12-21 12:51:00.25+00:00, 1968-12-21T13:51:00+01:00 ...: a date, a
# time of day to the minute or the second (any fraction digits) and a zone, Z or an offset.
_ISO = re.compile(
    r"(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2})(?::(\d{2})(?:[.,](\d+))?)?"
    r"\s*(Z|z|UTC|[+-]\d{2}(?::?\d{2})?)?"
)
# A card's clock reading, hhh:mm:ss.sss (docs/deck-format.md, "Times"): left for the library.
_CLOCK = re.compile(r"-?\d{1,6}:\d{2}:\d{2}(\.\d*)?")
_DAY_S = 86400
_EPOCH_1970 = np.datetime64("1970-01-01", "D")


class Instant:
    """A UTC instant: its calendar date and its seconds of the day (exact; 86400 <= s < 86401
    only in a leap second, 23:59:60)."""

    __slots__ = ("date", "seconds_of_day")

    def __init__(self, date: _dt.date, seconds_of_day: Fraction) -> None:
        self.date = date
        self.seconds_of_day = seconds_of_day

    def tt_s(self) -> float:
        """TT seconds since J2000.0 (the library's tt_from_utc)."""
        d = self.date
        return _core.tt_from_utc(d.year, d.month, d.day, float(self.seconds_of_day))


def is_iso(value: Any) -> bool:
    """An ISO-8601 date and time (what :func:`instant` reads), not a card's clock reading."""
    return isinstance(value, str) and _CLOCK.fullmatch(value.strip()) is None and \
        re.match(r"\s*\d{4}-\d{2}-\d{2}[T ]", value) is not None


def instant(what: str, value: Any) -> Instant:
    """The UTC instant of an ISO-8601 string with its zone ("1968-12-21T12:51:00Z", any fraction
    digits, an offset "+01:00" converted to UTC; second 60 only at 23:59:60 UTC) or of a
    timezone-aware ``datetime`` (a pandas Timestamp's nanoseconds kept). A naive one (no zone)
    is an error: the library counts UTC, and a local time would shift every mark silently.
    `what` names the value in messages."""
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None or value.utcoffset() is None:
            raise bad_input(f"{what}: {value.isoformat()} is a naive datetime: give its time zone "
                            "(tzinfo=datetime.timezone.utc for UTC)")
        utc = value.astimezone(_dt.timezone.utc)
        seconds = Fraction(utc.hour * 3600 + utc.minute * 60 + utc.second) + \
            Fraction(utc.microsecond, 10**6) + Fraction(getattr(value, "nanosecond", 0), 10**9)
        return Instant(utc.date(), seconds)
    if not isinstance(value, str):
        raise bad_input(f"{what}: {value!r} is not an ISO-8601 string or a datetime")
    m = _ISO.fullmatch(value.strip())
    if m is None:
        raise bad_input(f"{what}: '{value}' is not an ISO-8601 UTC time such as "
                        "'1968-12-21T12:51:00Z'")
    year, month, day, hour, minute = (int(g) for g in m.group(1, 2, 3, 4, 5))
    second = int(m.group(6) or 0)
    fraction = Fraction(int(m.group(7)), 10 ** len(m.group(7))) if m.group(7) else Fraction(0)
    zone = m.group(8)
    if zone is None:
        raise bad_input(f"{what}: '{value}' has no time zone: end it with 'Z' for UTC "
                        "('1968-12-21T12:51:00Z')")
    try:
        date = _dt.date(year, month, day)
    except ValueError as e:
        raise bad_input(f"{what}: '{value}': {e}") from None
    if hour > 23 or minute > 59 or second > 60:
        raise bad_input(f"{what}: '{value}': the time of day is outside 00:00:00 to 23:59:60")
    offset_s = 0
    if zone not in ("Z", "z", "UTC"):
        digits = zone[1:].replace(":", "")
        hh, mm = int(digits[:2]), int(digits[2:] or 0)
        if hh > 23 or mm > 59:
            raise bad_input(f"{what}: '{value}': the offset {zone} is not a time zone's")
        offset_s = (1 if zone[0] == "+" else -1) * (hh * 3600 + mm * 60)
    # Second 60 is a leap second: counted on the UTC day it ends, whose 23:59 it must be.
    leap = second == 60
    seconds = hour * 3600 + minute * 60 + (59 if leap else second) - offset_s
    date += _dt.timedelta(days=seconds // _DAY_S)
    seconds %= _DAY_S
    if leap:
        if seconds != _DAY_S - 1:
            raise bad_input(f"{what}: '{value}': second 60 is a leap second, only at 23:59:60 UTC")
        seconds += 1
    return Instant(date, Fraction(seconds) + fraction)


def utc_datetime64(tt_s: Any) -> np.ndarray:
    """The UTC instants of TT seconds since J2000.0 (the library's utc_from_tt, to the
    microsecond), as datetime64[ns] counted as UTC (NaN: NaT). ``datetime64`` has no second 60:
    an instant inside a leap second shows as 23:59:59.999999999 of its day."""
    tt = np.asarray(tt_s, dtype=float).ravel()
    out = np.full(tt.shape, np.datetime64("NaT"), dtype="datetime64[ns]")
    for i, t in enumerate(tt):
        if not np.isfinite(t):
            continue
        year, month, day, sod = _core.utc_from_tt(float(t))
        ns = min(int(round(sod * 1e6)) * 1000, _DAY_S * 10**9 - 1)
        midnight = np.datetime64(f"{year:04d}-{month:02d}-{day:02d}", "D").astype("datetime64[ns]")
        out[i] = midnight + np.timedelta64(ns, "ns")
    return out


# --- a scenario's times as its cards carry them -----------------------------------------------

def _clock_text(seconds: Fraction, decimals: Optional[int]) -> str:
    """hhh:mm:ss.sss of a signed clock reading: exact (`decimals` None: every digit of a
    terminating fraction) or rounded to `decimals` places."""
    sign = "-" if seconds < 0 else ""
    seconds = abs(seconds)
    if decimals is not None:
        seconds = Fraction(round(seconds * 10**decimals), 10**decimals)
    whole = seconds.numerator // seconds.denominator
    fraction = seconds - whole
    digits = ""
    while fraction and len(digits) < 12:
        fraction *= 10
        digits += str(fraction.numerator // fraction.denominator)
        fraction -= fraction.numerator // fraction.denominator
    digits = (digits or "").ljust(3, "0")
    return f"{sign}{whole // 3600:03d}:{whole // 60 % 60:02d}:{whole % 60:02d}.{digits}"


def _date_zero(data: dict) -> _dt.date:
    zero = data.get("date")
    if isinstance(zero, _dt.datetime):
        raise bad_input("date: a calendar date (time zero, 0h UTC): give a datetime.date or "
                        "'yyyy-mm-dd', not a datetime")
    if isinstance(zero, _dt.date):
        return zero
    try:
        return _dt.date.fromisoformat(zero)
    except (TypeError, ValueError):
        raise bad_input(f"date: {zero!r} is not a date 'yyyy-mm-dd' (time zero: an ISO-8601 time "
                        "needs it)") from None


def _gmt_clock(what: str, at: Instant, zero: _dt.date) -> str:
    """A GMT clock reading from 0h UTC of `zero`: whole days and the time of day, as the library
    reads one (astro::tt_from_gmt_clock)."""
    if at.seconds_of_day >= _DAY_S:
        raise bad_input(f"{what}: a GMT clock reading has no leap second (23:59:60): give the "
                        "scenario's times as GET")
    clock = (at.date - zero).days * _DAY_S + at.seconds_of_day
    if clock < 0:
        raise bad_input(f"{what}: {at.date.isoformat()} is before time zero (date "
                        f"{zero.isoformat()}): a GMT clock reading is >= 0")
    return _clock_text(clock, None)


def scenario_times_as_clocks(data: dict) -> dict:
    """A scenario dict (docs/scenario-format.md) whose times may be ISO-8601 strings or
    datetimes, with each written as the scenario's own clock reading, "hhh:mm:ss.sss" on its
    time base: GMT from 0h of ``date`` (exact), or GET, TT(t) - TT(liftoff) in SI seconds (to the
    microsecond, datetime's resolution). ``date`` may be a ``datetime.date``. The times: the
    ``liftoff``, the ``vector``'s ``time``, each batch's ``plan`` ``start`` and ``sightings``'
    ``time``. Other values are left for the library's reader to check. A new dict."""
    data = dict(data)
    if isinstance(data.get("date"), _dt.date):
        data["date"] = _date_zero(data).isoformat()

    def converts(value: Any) -> bool:
        return isinstance(value, _dt.datetime) or is_iso(value)

    places: list[tuple[str, dict, str]] = []  # (what, the dict holding it, its key)
    if isinstance(data.get("vector"), dict):
        data["vector"] = dict(data["vector"])
        places.append(("vector.time", data["vector"], "time"))
    if isinstance(data.get("batches"), list):
        data["batches"] = [dict(b) if isinstance(b, dict) else b for b in data["batches"]]
        for i, batch in enumerate(data["batches"]):
            if not isinstance(batch, dict):
                continue
            if isinstance(batch.get("plan"), dict):
                batch["plan"] = dict(batch["plan"])
                places.append((f"batches[{i}].plan.start", batch["plan"], "start"))
            if isinstance(batch.get("sightings"), list):
                batch["sightings"] = [dict(s) if isinstance(s, dict) else s for s in batch["sightings"]]
                for j, s in enumerate(batch["sightings"]):
                    if isinstance(s, dict):
                        places.append((f"batches[{i}].sightings[{j}].time", s, "time"))
    places = [p for p in places if converts(p[1].get(p[2]))]
    if not places and not converts(data.get("liftoff")):
        return data
    zero = _date_zero(data)
    if converts(data.get("liftoff")):
        data["liftoff"] = _gmt_clock("liftoff", instant("liftoff", data["liftoff"]), zero)
    get = str(data.get("times", "GMT")).upper() == "GET"
    liftoff_tt = None
    if get and places:
        if not isinstance(data.get("liftoff"), str) or _CLOCK.fullmatch(data["liftoff"].strip()) is None:
            raise bad_input("liftoff: the scenario's times are GET: an ISO-8601 time needs its "
                            "liftoff ('hhh:mm:ss.sss' from time zero, or an ISO-8601 time)")
        h, m, s = data["liftoff"].strip().split(":")
        liftoff_clock = int(h) * 3600 + int(m) * 60 + float(s)
        liftoff_tt = _core.tt_from_gmt_clock(zero.year, zero.month, zero.day, liftoff_clock)
    for what, holder, key in places:
        at = instant(what, holder[key])
        if get:
            holder[key] = _clock_text(Fraction(at.tt_s() - liftoff_tt), 6)
        else:
            holder[key] = _gmt_clock(what, at, zero)
    return data
