#include "starhorizon/astro/time.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <erfa.h>
#include <erfam.h>

#include "starhorizon/error.hpp"

namespace starhorizon::astro {

// time.hpp's constants are ERFA's (the public header does not include erfa.h).
static_assert(j2000_jd == ERFA_DJ00, "J2000.0 is ERFA's");
static_assert(seconds_per_day == ERFA_DAYSEC, "a day is ERFA's");
static_assert(tt_minus_tai_s == ERFA_TTMTAI, "TT - TAI is ERFA's");

namespace {

std::string describe(const UtcTime& utc) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02d + %.6f s", utc.date.year, utc.date.month, utc.date.day,
                  utc.seconds_of_day);
    return buf;
}

// UTC calendar instant -> two-part UTC quasi-JD (ERFA's convention on leap-second days).
JulianDate utc_julian_date(const UtcTime& utc) {
    if (!std::isfinite(utc.seconds_of_day) || utc.seconds_of_day < 0.0) {
        throw Error(ErrorCode::bad_input, "time of day must be finite and >= 0 s: " + describe(utc));
    }
    // The last minute of the day may hold 61 s (a leap second): keep it whole for ERFA.
    int hours = 23, minutes = 59;
    double seconds = utc.seconds_of_day - 86340.0;
    if (utc.seconds_of_day < 86340.0) {
        hours = static_cast<int>(std::floor(utc.seconds_of_day / 3600.0));
        minutes = static_cast<int>(std::floor((utc.seconds_of_day - hours * 3600.0) / 60.0));
        seconds = utc.seconds_of_day - hours * 3600.0 - minutes * 60.0;
    }
    JulianDate jd;
    const int status = eraDtf2d("UTC", utc.date.year, utc.date.month, utc.date.day, hours, minutes, seconds,
                                &jd.jd1, &jd.jd2);
    // ERFA: +1 dubious year (accepted), +2/+3 time after the end of the day, < 0 invalid field.
    if (status < 0 || status >= 2) {
        const char* why = status == -1   ? "year before -4799"
                          : status == -2 ? "month outside 1-12"
                          : status == -3 ? "day outside the month"
                          : status == -6 ? "negative second"
                                         : "time beyond the end of the UTC day (86401 s only on a "
                                           "day that ends in a leap second)";
        throw Error(ErrorCode::bad_input, std::string("invalid UTC instant ") + describe(utc) + ": " + why);
    }
    if (utc.date.year < 1960) {
        throw Error(ErrorCode::bad_input,
                    "UTC before 1960 is not defined (TAI - UTC unknown): " + describe(utc));
    }
    return jd;
}

double seconds_since_j2000(const JulianDate& jd) {
    return ((jd.jd1 - j2000_jd) + jd.jd2) * seconds_per_day;
}

}  // namespace

double tai_minus_utc_s(const UtcTime& utc) {
    (void)utc_julian_date(utc);  // validates
    double delta = 0.0;
    const int status = eraDat(utc.date.year, utc.date.month, utc.date.day,
                              std::fmin(utc.seconds_of_day / seconds_per_day, 1.0), &delta);
    if (status < 0) {
        throw Error(ErrorCode::bad_input, "TAI - UTC unavailable for " + describe(utc));
    }
    return delta;
}

double tdb_minus_tt_s(double tt_s) {
    // eraDtdb's ut (UT1 fraction of day) and the observer's longitude and distances enter only
    // the topocentric terms, which are zero for u = v = 0 (the geocentre).
    return eraDtdb(j2000_jd, tt_s / seconds_per_day, 0.0, 0.0, 0.0, 0.0);
}

double tt_from_tdb(double tdb_s) {
    double tt_s = tdb_s - tdb_minus_tt_s(tdb_s);
    tt_s = tdb_s - tdb_minus_tt_s(tt_s);
    return tdb_s - tdb_minus_tt_s(tt_s);
}

double tt_from_utc(const UtcTime& utc) {
    const JulianDate u = utc_julian_date(utc);
    JulianDate tai, tt;
    if (eraUtctai(u.jd1, u.jd2, &tai.jd1, &tai.jd2) < 0) {
        throw Error(ErrorCode::bad_input, "UTC -> TAI failed for " + describe(utc));
    }
    eraTaitt(tai.jd1, tai.jd2, &tt.jd1, &tt.jd2);
    return seconds_since_j2000(tt);
}

double tt_from_gmt_clock(const CalendarDate& zero, double clock_s) {
    if (!(std::isfinite(clock_s) && clock_s >= 0.0)) {
        throw Error(ErrorCode::bad_input, "GMT clock reading must be finite and >= 0 s");
    }
    double djm0 = 0.0, djm = 0.0;
    if (eraCal2jd(zero.year, zero.month, zero.day, &djm0, &djm) != 0) {
        throw Error(ErrorCode::bad_input, "invalid calendar date of time zero " + describe({zero, 0.0}));
    }
    const double whole_days = std::floor(clock_s / seconds_per_day);
    UtcTime utc;
    double fraction = 0.0;
    eraJd2cal(djm0, djm + whole_days, &utc.date.year, &utc.date.month, &utc.date.day, &fraction);
    utc.seconds_of_day = clock_s - whole_days * seconds_per_day;
    return tt_from_utc(utc);
}

UtcTime utc_from_tt(double tt_s) {
    const JulianDate tt = tt_julian_date(tt_s);
    JulianDate tai, utc;
    eraTttai(tt.jd1, tt.jd2, &tai.jd1, &tai.jd2);
    if (eraTaiutc(tai.jd1, tai.jd2, &utc.jd1, &utc.jd2) < 0) {
        throw Error(ErrorCode::bad_input, "TAI -> UTC failed");
    }
    UtcTime out;
    int ihmsf[4] = {0, 0, 0, 0};
    if (eraD2dtf("UTC", 6, utc.jd1, utc.jd2, &out.date.year, &out.date.month, &out.date.day, ihmsf) < 0) {
        throw Error(ErrorCode::bad_input, "TT instant outside ERFA's calendar range");
    }
    out.seconds_of_day = ihmsf[0] * 3600.0 + ihmsf[1] * 60.0 + ihmsf[2] + ihmsf[3] * 1e-6;
    return out;
}

JulianDate tt_julian_date(double tt_s) {
    return {j2000_jd, tt_s / seconds_per_day};
}

JulianDate ut1_julian_date(double tt_s, double dut1_s) {
    if (!std::isfinite(dut1_s)) throw Error(ErrorCode::non_finite_input, "UT1 - UTC must be finite");
    // UT1 = TAI + (UT1 - TAI), UT1 - TAI = dut1 - (TAI - UTC) at this very instant. (ERFA's
    // eraUtcut1 takes TAI - UTC at 0h of the day, which before 1972 is off by up to 2.6 ms.)
    const JulianDate tt = tt_julian_date(tt_s);
    JulianDate tai, ut1;
    eraTttai(tt.jd1, tt.jd2, &tai.jd1, &tai.jd2);
    const double ut1_minus_tai_s = dut1_s - tai_minus_utc_s(utc_from_tt(tt_s));
    eraTaiut1(tai.jd1, tai.jd2, ut1_minus_tai_s, &ut1.jd1, &ut1.jd2);
    return ut1;
}

double besselian_epoch(double tt_s) {
    const JulianDate tt = tt_julian_date(tt_s);
    return eraEpb(tt.jd1, tt.jd2);
}

double tt_from_besselian_epoch(double besselian_year) {
    double djm0 = 0.0, djm = 0.0;
    eraEpb2jd(besselian_year, &djm0, &djm);
    return ((djm0 - j2000_jd) + djm) * seconds_per_day;
}

int nearest_besselian_year(double tt_s) {
    return static_cast<int>(std::lround(besselian_epoch(tt_s)));
}

std::string format_utc(double tt_s) {
    // ERFA rounds to the millisecond itself (carrying into the minute, hour and day, and
    // allowing second 60 only in a leap second), so 15:50:59.99997 prints as 15:51:00.000.
    const JulianDate tt = tt_julian_date(tt_s);
    JulianDate tai, utc;
    eraTttai(tt.jd1, tt.jd2, &tai.jd1, &tai.jd2);
    int y = 0, mo = 0, d = 0, ihmsf[4] = {0, 0, 0, 0};
    if (eraTaiutc(tai.jd1, tai.jd2, &utc.jd1, &utc.jd2) < 0 ||
        eraD2dtf("UTC", 3, utc.jd1, utc.jd2, &y, &mo, &d, ihmsf) < 0) {
        throw Error(ErrorCode::bad_input, "TT instant outside ERFA's calendar range");
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02d %02d:%02d:%02d.%03d UTC", y, mo, d, ihmsf[0], ihmsf[1],
                  ihmsf[2], ihmsf[3]);
    return buf;
}

}  // namespace starhorizon::astro
