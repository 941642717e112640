#pragma once
/// @file time.hpp
/// Time scales (docs/model.md §3): UTC (GMT on the cards) -> TAI -> TT, UT1, and ground elapsed time.
///
/// Every instant inside the library is a double `tt_s`: TT seconds since J2000.0
/// (JD 2451545.0 TT). Its resolution, about 1e-7 s over this century, moves a CSM by 1 mm.
/// The JPL ephemeris is read at TDB = TT (TDB - TT < 1.7 ms: at most 1.7 m of Moon position); a
/// CSM trajectory file's TDB times are converted (tdb_from_tt), since 1.7 ms moves a CSM by 13 m.
/// @see share/doc/starhorizon/model.md §3

#include <string>

namespace starhorizon::astro {

// ERFA's values (ERFA_DJ00, ERFA_DAYSEC, ERFA_TTMTAI; time.cpp asserts that they are equal), so
// that this header needs no ERFA header.
inline constexpr double j2000_jd = 2451545.0;  ///< JD of J2000.0 (TT), days
inline constexpr double seconds_per_day = 86400.0;
inline constexpr double tt_minus_tai_s = 32.184;  ///< TT - TAI, s (IAU 1991)

/// A Gregorian calendar date (UTC).
struct CalendarDate {
    int year = 0;
    int month = 0;
    int day = 0;
};

/// A two-part Julian date (days), jd1 + jd2, as ERFA takes it.
struct JulianDate {
    double jd1 = 0.0;
    double jd2 = 0.0;
};

/// A UTC instant as a calendar date and seconds into that day (0 <= s < 86400, or < 86401 on a
/// day that ends in a leap second).
struct UtcTime {
    CalendarDate date;
    double seconds_of_day = 0.0;
};

/// TAI - UTC (s) at a UTC instant (ERFA eraDat: the leap-second table, and before 1972 the
/// drift formula TAI - UTC = a + (MJD - MJD0) b of the USNO/BIH rubber-second UTC).
/// @throws Error(bad_input) for dates before 1960 or an invalid calendar date.
/// Notes: more than 5 years after ERFA's last table entry the value is ERFA's extrapolation
///     (the last leap-second count), which is accepted.
double tai_minus_utc_s(const UtcTime& utc);

/// TT seconds since J2000.0 of a UTC instant.
/// @throws Error(bad_input) for an invalid date or time of day (a second 60 only on a day that
///     ends in a leap second), or a date before 1960.
double tt_from_utc(const UtcTime& utc);

/// TT of a GMT clock reading counted from 0h UTC of date zero, as cards carry it
/// ("hhh:mm:ss.sss" from time zero): the reading is split into whole days and a time of day, so
/// a leap second inside the span is handled as UTC does.
/// @param[in] zero  the GMT calendar date of time zero
/// @param[in] clock_s  hours*3600 + minutes*60 + seconds of the reading (s, >= 0)
double tt_from_gmt_clock(const CalendarDate& zero, double clock_s);

/// TT of a ground elapsed time: GET counts SI seconds from liftoff, t_TT = TT(liftoff) + GET.
/// @param[in] liftoff_tt_s  TT of liftoff (s since J2000.0); @param[in] get_s  GET (s, any sign)
inline double tt_from_get(double liftoff_tt_s, double get_s) {
    return liftoff_tt_s + get_s;
}

/// TDB - TT (s) at a TT instant for a geocentric observer (ERFA eraDtdb, the Fairhead & Bretagnon
/// series: |TDB - TT| < 1.7 ms, to a few ns).
double tdb_minus_tt_s(double tt_s);

/// TDB seconds since J2000.0 (JD 2451545.0 TDB) of a TT instant: tt_s + tdb_minus_tt_s(tt_s).
inline double tdb_from_tt(double tt_s) {
    return tt_s + tdb_minus_tt_s(tt_s);
}

/// TT seconds since J2000.0 of a TDB instant, the inverse of tdb_from_tt (to 1e-15 s: TDB - TT
/// changes by < 4e-8 s a second, so one correction of the first guess suffices; two are taken).
double tt_from_tdb(double tdb_s);

/// The UTC calendar instant of a TT time.
UtcTime utc_from_tt(double tt_s);

/// The TT Julian date of tt_s, split as (2451545.0, tt_s / 86400).
JulianDate tt_julian_date(double tt_s);

/// The UT1 Julian date of the instant tt_s, with UT1 - UTC = dut1_s (s; 0 unless a deck gives it).
JulianDate ut1_julian_date(double tt_s, double dut1_s);

/// Besselian epoch (years, e.g. 1969.54) of a TT instant (ERFA eraEpb).
double besselian_epoch(double tt_s);

/// TT seconds since J2000.0 of a Besselian epoch (ERFA eraEpb2jd).
double tt_from_besselian_epoch(double besselian_year);

/// The Besselian year nearest a TT instant, as the flight software chose its BRCS: 1969 for
/// December 1968 (Apollo 8) and May 1969 (Apollo 10), 1970 for July 1969 (Apollo 11).
int nearest_besselian_year(double tt_s);

/// "1969-07-16 13:32:00.000 UTC", for reports and messages.
std::string format_utc(double tt_s);

}  // namespace starhorizon::astro
