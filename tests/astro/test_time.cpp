// Time scales against ERFA's documented TAI - UTC formula and dates worked by hand.
#include "starhorizon/astro/time.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace a = sh::astro;
namespace tol = sh::test::tol;

namespace {
// Pre-1972 UTC (ERFA eraDat, from the USNO table): TAI - UTC = 4.2131700 + (MJD - 39126) 0.002592 s
// from 1968-02-01 to 1972-01-01.
double drift_1968_1971(int mjd, double fraction_of_day) {
    return 4.2131700 + (mjd + fraction_of_day - 39126.0) * 0.002592;
}
// The library's TAI - UTC against the same formula here: rounding of 7 s and of the MJD only,
// far below a nanosecond.
constexpr double same_formula_s = 1e-9;
}  // namespace

TEST(Time, TaiMinusUtcOnApolloDates) {
    // MJDs by hand: 1968-12-21 = 40211, 1969-07-16 = 40418, 1970-04-11 = 40687.
    EXPECT_NEAR(a::tai_minus_utc_s({{1968, 12, 21}, 0.0}), drift_1968_1971(40211, 0.0), same_formula_s);
    EXPECT_NEAR(a::tai_minus_utc_s({{1968, 12, 21}, 0.0}), 7.025490, tol::last_decimal(6));
    EXPECT_NEAR(a::tai_minus_utc_s({{1969, 7, 16}, 13.5 * 3600}), drift_1968_1971(40418, 13.5 / 24),
                same_formula_s);
    EXPECT_NEAR(a::tai_minus_utc_s({{1969, 7, 16}, 0.0}), 7.562034, tol::last_decimal(6));
    EXPECT_NEAR(a::tai_minus_utc_s({{1970, 4, 11}, 0.0}), 8.259282, tol::last_decimal(6));
    // Apollo 17, after the 1972-07-01 leap second: 11 s exactly.
    EXPECT_DOUBLE_EQ(a::tai_minus_utc_s({{1972, 12, 7}, 5.0 * 3600}), 11.0);
}

TEST(Time, TtFromUtc) {
    // TT - UTC = (TAI - UTC) + 32.184 s.
    const double tt = a::tt_from_utc({{1969, 7, 16}, 13 * 3600 + 32 * 60});
    const double utc_seconds_since_j2000 = (2440418.5 - 2451545.0) * 86400.0 + 13 * 3600 + 32 * 60;
    EXPECT_NEAR(tt - utc_seconds_since_j2000, drift_1968_1971(40418, (13 + 32 / 60.0) / 24) + 32.184,
                tol::time_s);
    // J2000.0 itself: 2000-01-01 11:58:55.816 UTC (TAI - UTC = 32 s).
    EXPECT_NEAR(a::tt_from_utc({{2000, 1, 1}, 11 * 3600 + 58 * 60 + 55.816}), 0.0, tol::time_s);
}

TEST(Time, LeapSecondBoundaries) {
    // 1972-06-30 ended in a leap second: 23:59:59 -> 23:59:60 -> 00:00:00 is two SI seconds.
    const double before = a::tt_from_utc({{1972, 6, 30}, 86399.0});
    const double leap = a::tt_from_utc({{1972, 6, 30}, 86400.5});
    const double after = a::tt_from_utc({{1972, 7, 1}, 0.0});
    EXPECT_NEAR(after - before, 2.0, tol::time_s);
    EXPECT_NEAR(leap - before, 1.5, tol::time_s);
    // The 1972-01-01 step from rubber seconds: TAI - UTC went from 9.892242 to 10 s.
    const double end_1971 = a::tt_from_utc({{1971, 12, 31}, 86399.0});
    const double start_1972 = a::tt_from_utc({{1972, 1, 1}, 0.0});
    EXPECT_NEAR(start_1972 - end_1971, 1.0 + (10.0 - 9.892242) - 0.002592 / 86400.0,
                2.0 * tol::time_s);  // two times
    // 2016-12-31 23:59:60 existed; 2017-06-30 23:59:60 did not.
    EXPECT_NO_THROW((void)a::tt_from_utc({{2016, 12, 31}, 86400.2}));
    EXPECT_THROW((void)a::tt_from_utc({{2017, 6, 30}, 86400.2}), sh::Error);
}

TEST(Time, GmtClockAndGet) {
    // 100:00:00 from 1969-07-16 0h is 1969-07-20 04:00:00.
    EXPECT_NEAR(a::tt_from_gmt_clock({1969, 7, 16}, 100 * 3600.0),
                a::tt_from_utc({{1969, 7, 20}, 4 * 3600.0}), tol::time_s);
    // A clock span across the 1972-06-30 leap second counts UTC: 24:00:00 later is the next 0h.
    EXPECT_NEAR(a::tt_from_gmt_clock({1972, 6, 30}, 24 * 3600.0) - a::tt_from_gmt_clock({1972, 6, 30}, 0.0),
                86401.0, tol::time_s);
    // GET counts SI seconds: Apollo 11 liftoff 1969-07-16 13:32:00 UTC, GET 102:45:40 (landing).
    const double liftoff = a::tt_from_utc({{1969, 7, 16}, 13 * 3600 + 32 * 60});
    const double get = 102 * 3600 + 45 * 60 + 40;
    EXPECT_DOUBLE_EQ(a::tt_from_get(liftoff, get), liftoff + get);
    const a::UtcTime landing = a::utc_from_tt(a::tt_from_get(liftoff, get));
    EXPECT_EQ(landing.date.day, 20);
    // 13:32:00 + 102:45:40 = 20th 20:17:40 UTC, less the drift of UTC's rubber seconds
    // (0.002592 s a day: ~0.0116 s over 4.28 days).
    EXPECT_NEAR(landing.seconds_of_day, 20 * 3600 + 17 * 60 + 40 - 0.002592 * get / 86400.0, tol::time_s);
}

TEST(Time, UtcRoundTrip) {
    sh::test::Random rng(3);
    for (int i = 0; i < 500; ++i) {
        const a::UtcTime in{
            {1960 + static_cast<int>(rng.uniform(0, 80)), 1 + static_cast<int>(rng.uniform(0, 12)),
             1 + static_cast<int>(rng.uniform(0, 28))},
            rng.uniform(0.0, 86399.0)};
        const a::UtcTime out = a::utc_from_tt(a::tt_from_utc(in));
        EXPECT_EQ(out.date.year, in.date.year);
        EXPECT_EQ(out.date.month, in.date.month);
        EXPECT_EQ(out.date.day, in.date.day);
        EXPECT_NEAR(out.seconds_of_day, in.seconds_of_day, 2.0 * tol::time_s);  // there and back
    }
}

TEST(Time, Ut1) {
    // UT1 = UTC + dut1.
    const double tt = a::tt_from_utc({{1969, 7, 20}, 12 * 3600.0});
    const a::JulianDate ut1 = a::ut1_julian_date(tt, 0.25);
    const double utc_jd = 2440423.0;  // 1969-07-20 12:00 UTC
    EXPECT_NEAR((ut1.jd1 - utc_jd + ut1.jd2) * 86400.0, 0.25, tol::time_s);
}

TEST(Time, BesselianEpochs) {
    // B1970.0 = JD 2415020.31352 + 70 * 365.242198781 (Lieske 1979) = JD 2440587.267434 TT.
    EXPECT_NEAR(a::tt_from_besselian_epoch(1970.0) / 86400.0 + 2451545.0, 2440587.26743,
                tol::last_decimal(5));
    EXPECT_NEAR(a::besselian_epoch(a::tt_from_besselian_epoch(1969.54)), 1969.54, tol::round_trip);
    // The flight software's BRCS choices (docs/model.md §3).
    EXPECT_EQ(a::nearest_besselian_year(a::tt_from_utc({{1968, 12, 21}, 12 * 3600.0})), 1969);  // Apollo 8
    EXPECT_EQ(a::nearest_besselian_year(a::tt_from_utc({{1969, 5, 18}, 16 * 3600.0})), 1969);   // Apollo 10
    EXPECT_EQ(a::nearest_besselian_year(a::tt_from_utc({{1969, 7, 16}, 13 * 3600.0})), 1970);   // Apollo 11
}

TEST(Time, BadInputs) {
    EXPECT_THROW((void)a::tt_from_utc({{1969, 2, 30}, 0.0}), sh::Error);
    EXPECT_THROW((void)a::tt_from_utc({{1969, 13, 1}, 0.0}), sh::Error);
    EXPECT_THROW((void)a::tt_from_utc({{1969, 7, 16}, 86400.5}), sh::Error);  // no leap second
    EXPECT_THROW((void)a::tt_from_utc({{1969, 7, 16}, -1.0}), sh::Error);
    EXPECT_THROW((void)a::tt_from_utc({{1955, 1, 1}, 0.0}), sh::Error);
    EXPECT_THROW((void)a::tt_from_gmt_clock({1969, 7, 16}, std::nan("")), sh::Error);
    try {
        (void)a::tt_from_utc({{1969, 2, 30}, 0.0});
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        EXPECT_NE(std::string(e.what()).find("day outside the month"), std::string::npos) << e.what();
    }
    EXPECT_EQ(a::format_utc(a::tt_from_utc({{1969, 7, 20}, 20 * 3600 + 17 * 60 + 40.5})),
              "1969-07-20 20:17:40.500 UTC");
}

// TDB - TT against the two-term approximation of the Astronomical Almanac (Explanatory Supplement,
// 3rd ed., eq. 3.17: 0.001657 sin g + 0.000022 sin(2g) s, g = 357.53 + 0.98560028 d degrees),
// which is good to about 30 microseconds; and TT -> TDB -> TT returns the instant.
TEST(Time, TdbMinusTtAndBack) {
    for (const double days : {-11700.0, -11334.5, -4000.0, 0.0, 123.25, 9000.0}) {
        const double tt_s = days * a::seconds_per_day;
        const double g = (357.53 + 0.98560028 * days) * M_PI / 180.0;
        const double almanac_s = 0.001657 * std::sin(g) + 0.000022 * std::sin(2.0 * g);
        EXPECT_NEAR(a::tdb_minus_tt_s(tt_s), almanac_s, 3e-5) << days;
        // to a few units in the last place of tt_s
        EXPECT_NEAR(a::tt_from_tdb(a::tdb_from_tt(tt_s)), tt_s, 4e-16 * std::max(1.0, std::fabs(tt_s)));
    }
}
