// The solar-system ephemeris on the bundled DE440 excerpt: against jplephem on the full DE440
// file, against ERFA's analytical Moon (eraMoon98) and Earth (eraEpv00), physical bounds over
// 1960-2040, the chaining of segments on a synthetic file, and damaged files.
#include <cmath>
#include <iostream>

#include <erfa.h>

#include "astro/synthetic_spk.hpp"
#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/spk.hpp"
#include "starhorizon/astro/time.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace astro = sh::astro;
namespace tol = sh::test::tol;
using astro::SolarBody;
using astro::SolarSystemEphemeris;
using sh::ErrorCode;
using sh::test::expect_error;

namespace {

constexpr double au_km = 149597870.7;  // IAU 2012 Resolution B2
constexpr double day_s = 86400.0;

const SolarSystemEphemeris& de440() {
    static const SolarSystemEphemeris e = SolarSystemEphemeris::bundled();
    return e;
}

double tt_of(int year, int month, int day) {
    return astro::tt_from_utc({{year, month, day}, 0.0});
}

// Dates every 1.7 days from 1960-01-02 to 2040-12-30 (17,400 of them).
std::vector<double> dates_1960_2040() {
    std::vector<double> t;
    const double first = tt_of(1960, 1, 2), last = tt_of(2040, 12, 30), step = 1.7 * day_s;
    for (int i = 0; first + i * step <= last; ++i) t.push_back(first + i * step);
    return t;
}

Eigen::Vector3d row(const double pv[2][3], int i) {
    return {pv[i][0], pv[i][1], pv[i][2]};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// (a) jplephem on the full DE440 file

TEST(Ephemeris, AgreesWithJplephemOnFullDe440) {
    const nlohmann::json fixture = sh::test::load_json("ephemeris-fixture.json");
    const struct {
        const char* key;
        SolarBody target, center;
    } pairs[] = {{"moon_earth", SolarBody::moon, SolarBody::earth},
                 {"earth_ssb", SolarBody::earth, SolarBody::solar_system_barycenter},
                 {"sun_ssb", SolarBody::sun, SolarBody::solar_system_barycenter},
                 {"sun_earth", SolarBody::sun, SolarBody::earth}};
    double worst_r = 0.0, worst_v = 0.0;
    std::string worst_r_case, worst_v_case;
    ASSERT_GE(fixture.at("cases").size(), 12u);
    for (const auto& c : fixture.at("cases")) {
        const double t = c.at("tt_s").get<double>();
        for (const auto& p : pairs) {
            const astro::StateVector s = de440().state(p.target, p.center, t);
            const Eigen::Vector3d r = de440().position(p.target, p.center, t);
            const double dr = std::max((s.r_km - sh::test::to_vector(c.at(p.key).at("r_km"))).norm(),
                                       (r - sh::test::to_vector(c.at(p.key).at("r_km"))).norm());
            const double dv = (s.v_km_s - sh::test::to_vector(c.at(p.key).at("v_km_s"))).norm();
            const std::string label = c.at("label").get<std::string>() + " " + p.key;
            EXPECT_LE(dr, tol::ephemeris_position_km) << label;
            EXPECT_LE(dv, tol::ephemeris_velocity_km_s) << label;
            if (dr > worst_r) worst_r = dr, worst_r_case = label;
            if (dv > worst_v) worst_v = dv, worst_v_case = label;
        }
    }
    std::cout << "worst against jplephem/DE440: position " << worst_r * 1e6 << " mm (" << worst_r_case
              << "), velocity " << worst_v * 1e9 << " micrometre/s (" << worst_v_case << ")\n";
}

TEST(Ephemeris, PositionEqualsStatePositionAndVelocityIsItsDerivative) {
    sh::test::Random rng(440);
    const double h_s = 60.0;
    double worst_r = 0.0, worst_v = 0.0;
    for (int i = 0; i < 500; ++i) {
        const double t = rng.uniform(de440().start_tt_s() + h_s, de440().end_tt_s() - h_s);
        for (const auto& [target, center] :
             {std::pair{SolarBody::moon, SolarBody::earth}, std::pair{SolarBody::earth, SolarBody::sun},
              std::pair{SolarBody::sun, SolarBody::solar_system_barycenter}}) {
            const astro::StateVector s = de440().state(target, center, t);
            worst_r = std::max(worst_r, (de440().position(target, center, t) - s.r_km).norm());
            const Eigen::Vector3d v_fd =
                (de440().position(target, center, t + h_s) - de440().position(target, center, t - h_s)) /
                (2 * h_s);
            worst_v = std::max(worst_v, (v_fd - s.v_km_s).norm());
        }
    }
    EXPECT_LE(worst_r, tol::ephemeris_position_km);
    EXPECT_LE(worst_v, tol::ephemeris_central_difference_km_s);
    std::cout << "Clenshaw vs forward recurrence: " << worst_r * 1e6
              << " mm; velocity vs central difference: " << worst_v * 1e6 << " mm/s\n";
}

TEST(Ephemeris, RecordFloorIsTheDivisionsToTheBit) {
    // The record a time falls in, by a multiplication first: floor(x / INTLEN) for the DE440
    // spans (4, 8, 16, 32 days), at and one or two units in the last place around every record
    // boundary of 80 years, and at random times; NaN stays NaN.
    sh::test::Random rng(3);
    for (const double days : {4.0, 8.0, 16.0, 32.0}) {
        const double intlen = days * day_s, inverse = 1.0 / intlen;
        for (int k = 0; k <= static_cast<int>(80 * 366 / days); ++k) {
            double x = k * intlen;
            for (int step = 0; step < 2; ++step) x = std::nextafter(x, -HUGE_VAL);
            for (int step = 0; step < 5; ++step, x = std::nextafter(x, HUGE_VAL)) {
                ASSERT_EQ(astro::detail::spk_record_floor(x, intlen, inverse), std::floor(x / intlen)) << x;
            }
            const double y = rng.uniform(0.0, 80 * 366 * day_s);
            ASSERT_EQ(astro::detail::spk_record_floor(y, intlen, inverse), std::floor(y / intlen)) << y;
        }
    }
    EXPECT_TRUE(std::isnan(astro::detail::spk_record_floor(std::nan(""), 4 * day_s, 1.0 / (4 * day_s))));
}

TEST(Ephemeris, ChebyshevSeriesSideBySideAreEachAloneToTheBit) {
    // spk_positions interleaves two Clenshaw recurrences; each is spk_position's, whichever is
    // longer, for even and odd lengths.
    sh::test::Random rng(10);
    for (const auto& [na, nb] : {std::pair{13, 13}, std::pair{13, 11}, std::pair{8, 14}, std::pair{1, 4},
                                 std::pair{2, 1}, std::pair{5, 5}}) {
        std::vector<double> ca(3 * static_cast<std::size_t>(na)), cb(3 * static_cast<std::size_t>(nb));
        for (double& c : ca) c = rng.uniform(-1e5, 1e5);
        for (double& c : cb) c = rng.uniform(-1e3, 1e3);
        const astro::SpkSeries a{ca.data(), na, rng.uniform(-1.0, 1.0)},
            b{cb.data(), nb, rng.uniform(-1.0, 1.0)};
        const auto [pa, pb] = astro::spk_positions(a, b);
        const Eigen::Vector3d qa = astro::spk_position(a), qb = astro::spk_position(b);
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(pa[k], qa[k]) << na << " " << nb;
            EXPECT_EQ(pb[k], qb[k]) << na << " " << nb;
        }
    }
}

TEST(Ephemeris, PositionsOfTwoTargetsArePositionToTheBit) {
    // positions() evaluates the segments two targets share once; each target is position()'s.
    sh::test::Random rng(301);
    constexpr SolarBody bodies[] = {SolarBody::solar_system_barycenter, SolarBody::sun,
                                    SolarBody::earth_moon_barycenter, SolarBody::earth, SolarBody::moon};
    for (int i = 0; i < 200; ++i) {
        const double t = rng.uniform(de440().start_tt_s(), de440().end_tt_s());
        for (const SolarBody first : bodies) {
            for (const SolarBody second : bodies) {
                for (const SolarBody center : bodies) {
                    const auto [p1, p2] = de440().positions(first, second, center, t);
                    const Eigen::Vector3d q1 = de440().position(first, center, t);
                    const Eigen::Vector3d q2 = de440().position(second, center, t);
                    for (int k = 0; k < 3; ++k) {
                        ASSERT_EQ(p1[k], q1[k])
                            << static_cast<int>(first) << " from " << static_cast<int>(center);
                        ASSERT_EQ(p2[k], q2[k])
                            << static_cast<int>(second) << " from " << static_cast<int>(center);
                    }
                }
            }
        }
    }
    expect_error([&] { (void)de440().positions(SolarBody::sun, SolarBody::moon, SolarBody::earth, 1e300); },
                 ErrorCode::bad_input, "outside its coverage");
}

// ---------------------------------------------------------------------------------------------
// (b) ERFA's analytical series, within their documented accuracy

TEST(Ephemeris, MoonAgreesWithErfaMoon98) {
    double sum_sq = 0.0, worst_r = 0.0, worst_v = 0.0;
    const std::vector<double> dates = dates_1960_2040();
    for (double t : dates) {
        double pv[2][3];
        eraMoon98(astro::j2000_jd, t / day_s, pv);  // TT; GCRS (ICRF axes), au and au/day
        const astro::StateVector s = de440().state(SolarBody::moon, SolarBody::earth, t);
        const double dr = (row(pv, 0) * au_km - s.r_km).norm();
        const double dv = (row(pv, 1) * au_km / day_s - s.v_km_s).norm();
        sum_sq += dr * dr;
        worst_r = std::max(worst_r, dr);
        worst_v = std::max(worst_v, dv);
    }
    const double rms = std::sqrt(sum_sq / static_cast<double>(dates.size()));
    EXPECT_LE(rms, tol::moon98_rms_km);
    EXPECT_LE(worst_r, tol::moon98_worst_km);
    EXPECT_LE(worst_v, tol::moon98_worst_km_s);
    std::cout << "eraMoon98 vs DE440 over " << dates.size() << " dates 1960-2040: RMS " << rms
              << " km, worst " << worst_r << " km, worst velocity " << worst_v * 1e6 << " mm/s\n";
}

TEST(Ephemeris, EarthAgreesWithErfaEpv00) {
    // eraEpv00 was fitted to DE405, whose barycentre is not DE440's: adding the Kuiper-belt mass
    // and new outer-planet masses moved the SSB by about 100 km (Park et al. 2021; DE440 vs DE430
    // differ by ~100 km in every barycentric position). So the barycentric position is compared
    // after removing that offset, fitted as a + b t over the span; heliocentric positions and all
    // velocities (the offset drifts by 2e-8 km/s) are compared as they are.
    const std::vector<double> dates = dates_1960_2040();
    double worst_h = 0.0, worst_v = 0.0;
    std::vector<Eigen::Vector3d> barycentric_difference;
    for (double t : dates) {
        double pvh[2][3], pvb[2][3];
        ASSERT_EQ(eraEpv00(astro::j2000_jd, t / day_s, pvh, pvb), 0);  // TDB ~ TT; BCRS axes, au, au/day
        const astro::StateVector h = de440().state(SolarBody::earth, SolarBody::sun, t);
        const astro::StateVector b = de440().state(SolarBody::earth, SolarBody::solar_system_barycenter, t);
        worst_h = std::max(worst_h, (row(pvh, 0) * au_km - h.r_km).norm());
        worst_v = std::max({worst_v, (row(pvh, 1) * au_km / day_s - h.v_km_s).norm(),
                            (row(pvb, 1) * au_km / day_s - b.v_km_s).norm()});
        barycentric_difference.push_back(b.r_km - row(pvb, 0) * au_km);
    }
    // Least-squares line through the barycentric differences, per axis.
    const double n = static_cast<double>(dates.size());
    double t_mean = 0.0;
    Eigen::Vector3d d_mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < dates.size(); ++i)
        t_mean += dates[i] / n, d_mean += barycentric_difference[i] / n;
    double stt = 0.0;
    Eigen::Vector3d std_ = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < dates.size(); ++i) {
        stt += (dates[i] - t_mean) * (dates[i] - t_mean);
        std_ += (dates[i] - t_mean) * (barycentric_difference[i] - d_mean);
    }
    const Eigen::Vector3d slope = std_ / stt;
    double worst_b = 0.0, worst_offset = 0.0;
    for (std::size_t i = 0; i < dates.size(); ++i) {
        const Eigen::Vector3d offset = d_mean + slope * (dates[i] - t_mean);
        worst_b = std::max(worst_b, (barycentric_difference[i] - offset).norm());
        worst_offset = std::max(worst_offset, offset.norm());
    }
    EXPECT_LE(worst_h, tol::epv00_heliocentric_km);
    EXPECT_LE(worst_b, tol::epv00_barycentric_km);
    EXPECT_LE(worst_v, tol::epv00_km_s);
    EXPECT_LE(worst_offset, 150.0);  // the barycentre shift itself: about 100-130 km
    std::cout << "eraEpv00 vs DE440 1960-2040: worst heliocentric " << worst_h << " km; barycentric "
              << worst_b << " km after removing the SSB offset (at most " << worst_offset << " km, drift "
              << slope.norm() * 86400 * 36525 << " km/century); velocity " << worst_v * 1e6 << " mm/s\n";
}

// ---------------------------------------------------------------------------------------------
// (c) physical bounds

TEST(Ephemeris, MoonDistanceAndEarthSpeedStayInTheirPhysicalRanges) {
    struct Range {
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        void add(double x) { lo = std::min(lo, x), hi = std::max(hi, x); }
    } moon_r_km, emb_v_km_s, earth_v_km_s;
    for (double t : dates_1960_2040()) {
        moon_r_km.add(de440().position(SolarBody::moon, SolarBody::earth, t).norm());
        emb_v_km_s.add(de440().state(SolarBody::earth_moon_barycenter, SolarBody::sun, t).v_km_s.norm());
        earth_v_km_s.add(de440().state(SolarBody::earth, SolarBody::sun, t).v_km_s.norm());
    }
    // Moon: perigees 356,400-370,400 km, apogees 404,000-406,700 km.
    EXPECT_GE(moon_r_km.lo, 356000.0);
    EXPECT_LE(moon_r_km.hi, 407000.0);
    EXPECT_LE(moon_r_km.lo, 358000.0);  // and the samples do come near the extremes
    EXPECT_GE(moon_r_km.hi, 405500.0);
    // EMB: vis-viva with a = 1 au, e = 0.0167 gives 29.29 km/s at aphelion, 30.29 at perihelion.
    // The Earth circles the EMB at 4,670 km once a month, 12.6 m/s, so its own speed spans
    // 29.28-30.30 km/s: the round "29.3-30.3 km/s" is the EMB's range, not quite the Earth's.
    EXPECT_GE(emb_v_km_s.lo, 29.28);
    EXPECT_LE(emb_v_km_s.hi, 30.30);
    EXPECT_GE(earth_v_km_s.lo, 29.28 - 0.0127);
    EXPECT_LE(earth_v_km_s.hi, 30.30 + 0.0127);
    EXPECT_LE(earth_v_km_s.lo, 29.30);
    EXPECT_GE(earth_v_km_s.hi, 30.28);
    std::cout << "1960-2040: Moon distance " << moon_r_km.lo << " - " << moon_r_km.hi
              << " km; heliocentric speed of the EMB " << emb_v_km_s.lo << " - " << emb_v_km_s.hi
              << " km/s, of the Earth " << earth_v_km_s.lo << " - " << earth_v_km_s.hi << " km/s\n";
}

TEST(Ephemeris, BundledExcerptCoversTheSupportedYears) {
    EXPECT_LE(de440().start_tt_s(), tt_of(1960, 1, 1));  // 0h TDB; 0h UTC is 00:00:33.6 TT
    EXPECT_GE(de440().end_tt_s(), tt_of(2040, 12, 31) + 86000.0);
    EXPECT_NE(de440().path().find("ephemeris/de440-1960-2040.bsp"), std::string::npos);
    const std::string d = de440().describe();
    EXPECT_NE(d.find("301/3 (type 2, degree 12, 4-day records)"), std::string::npos) << d;
    EXPECT_NE(d.find("coverage 1959-12-31"), std::string::npos) << d;
    std::cout << d << "\n";
}

TEST(Ephemeris, StateOfABodyRelativeToItselfIsZeroAndPairsAreAntisymmetric) {
    const SolarBody bodies[] = {SolarBody::solar_system_barycenter, SolarBody::sun,
                                SolarBody::earth_moon_barycenter, SolarBody::earth, SolarBody::moon};
    const double t = tt_of(1969, 7, 20);
    for (SolarBody a : bodies) {
        EXPECT_EQ(de440().position(a, a, t), Eigen::Vector3d::Zero());
        for (SolarBody b : bodies) {
            const auto ab = de440().state(a, b, t), ba = de440().state(b, a, t);
            EXPECT_LE((ab.r_km + ba.r_km).norm(), tol::ephemeris_position_km);
            EXPECT_LE((ab.v_km_s + ba.v_km_s).norm(), tol::ephemeris_velocity_km_s);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Chaining, on a synthetic file of uniform motions whose every difference is known exactly

TEST(Ephemeris, SegmentsChainThroughTheirCommonAncestor) {
    using sh::test::uniform_motion_segment;
    const double end = 64 * day_s;
    const sh::test::TempDir dir;
    // Sun/SSB, EMB/SSB, Earth/EMB, Moon/EMB: r(t) = r0 + v t.
    const std::string path = dir.write(
        "chain.bsp",
        sh::test::make_spk({uniform_motion_segment(10, 0, {1000, 0, 0}, {0.01, 0, 0}, 0, end, 16 * day_s),
                            uniform_motion_segment(3, 0, {0, 150000, 0}, {-30, 0, 0}, 0, end, 16 * day_s),
                            uniform_motion_segment(399, 3, {0, 0, -4000}, {0, 0.01, 0}, 0, end, 4 * day_s),
                            uniform_motion_segment(301, 3, {0, 0, 380000}, {-1, 0, 0}, 0, end, 4 * day_s)}));
    const SolarSystemEphemeris e(path);
    EXPECT_EQ(e.start_tt_s(), 0.0);
    EXPECT_EQ(e.end_tt_s(), end);
    const double t = 10 * day_s;
    auto at = [t](const Eigen::Vector3d& r0, const Eigen::Vector3d& v) {
        return astro::StateVector{r0 + v * t, v};
    };
    const astro::StateVector sun = at({1000, 0, 0}, {0.01, 0, 0});
    const astro::StateVector emb = at({0, 150000, 0}, {-30, 0, 0});
    const astro::StateVector earth_emb = at({0, 0, -4000}, {0, 0.01, 0});
    const astro::StateVector moon_emb = at({0, 0, 380000}, {-1, 0, 0});
    auto expect_state = [&](SolarBody target, SolarBody center, const Eigen::Vector3d& r,
                            const Eigen::Vector3d& v) {
        EXPECT_LE((e.position(target, center, t) - r).norm(), tol::ephemeris_position_km);
        EXPECT_LE((e.state(target, center, t).r_km - r).norm(), tol::ephemeris_position_km);
        EXPECT_LE((e.state(target, center, t).v_km_s - v).norm(), tol::ephemeris_velocity_km_s);
    };
    expect_state(SolarBody::moon, SolarBody::earth, moon_emb.r_km - earth_emb.r_km,
                 moon_emb.v_km_s - earth_emb.v_km_s);
    expect_state(SolarBody::earth, SolarBody::solar_system_barycenter, emb.r_km + earth_emb.r_km,
                 emb.v_km_s + earth_emb.v_km_s);
    expect_state(SolarBody::sun, SolarBody::earth, sun.r_km - emb.r_km - earth_emb.r_km,
                 sun.v_km_s - emb.v_km_s - earth_emb.v_km_s);
    expect_state(SolarBody::moon, SolarBody::sun, emb.r_km + moon_emb.r_km - sun.r_km,
                 emb.v_km_s + moon_emb.v_km_s - sun.v_km_s);
    expect_state(SolarBody::earth_moon_barycenter, SolarBody::moon, -moon_emb.r_km, -moon_emb.v_km_s);
    expect_state(SolarBody::solar_system_barycenter, SolarBody::sun, -sun.r_km, -sun.v_km_s);
}

// ---------------------------------------------------------------------------------------------
// (d) damaged files and times outside the coverage

TEST(Ephemeris, TimeOutsideTheCoverageIsAClearError) {
    const double before = tt_of(1960, 1, 1) - 200 * day_s;  // mid 1959 (UTC is defined from 1960 on)
    const double after = tt_of(2041, 6, 1);
    expect_error([&] { (void)de440().position(SolarBody::moon, SolarBody::earth, after); },
                 ErrorCode::bad_input, "time 2041-06-01 00:00:00.000 UTC");
    expect_error([&] { (void)de440().state(SolarBody::moon, SolarBody::earth, after); }, ErrorCode::bad_input,
                 "is outside its coverage 1959-12-31 23:59:2");
    expect_error([&] { (void)de440().state(SolarBody::sun, SolarBody::earth, before); }, ErrorCode::bad_input,
                 "to 2040-12-31 23:58:50.816 UTC");
    expect_error([&] { (void)de440().position(SolarBody::sun, SolarBody::earth, std::nan("")); },
                 ErrorCode::bad_input, "outside its coverage");
    expect_error([&] { (void)de440().position(SolarBody::sun, SolarBody::earth, 1e300); },
                 ErrorCode::bad_input, "TT 1.0000000000000001e+300 s");
}

TEST(Ephemeris, NonexistentFileIsAnIoError) {
    expect_error([] { SolarSystemEphemeris e("/nonexistent/de440.bsp"); }, ErrorCode::io,
                 "SPK file '/nonexistent/de440.bsp': no such file");
}

TEST(Ephemeris, TruncatedCopyOfTheExcerptIsRejected) {
    const sh::test::TempDir dir;
    auto bytes = sh::test::read_bytes(de440().path());
    bytes.resize(bytes.size() / 2);
    const std::string path = dir.write("half.bsp", bytes);
    expect_error([&] { SolarSystemEphemeris e(path); }, ErrorCode::bad_input,
                 "SPK file '" + path + "': truncated: 3021264 bytes");
}

TEST(Ephemeris, WrongIdWordIsRejected) {
    const sh::test::TempDir dir;
    auto bytes = sh::test::read_bytes(de440().path());
    const std::string zip = "PK\x03\x04";
    std::copy(zip.begin(), zip.end(), bytes.begin());
    const std::string path = dir.write("zip.bsp", bytes);
    expect_error([&] { SolarSystemEphemeris e(path); }, ErrorCode::bad_input,
                 "SPK file '" + path + "': id word is 'PK\\x03\\x04SPK ', expected 'DAF/SPK '");
}

TEST(Ephemeris, FileWithoutTheMoonIsRejected) {
    using sh::test::uniform_motion_segment;
    const sh::test::TempDir dir;
    const double end = 64 * day_s;
    const std::string path = dir.write(
        "no-moon.bsp",
        sh::test::make_spk({uniform_motion_segment(10, 0, {1, 0, 0}, {0, 0, 0}, 0, end, 16 * day_s),
                            uniform_motion_segment(3, 0, {1, 0, 0}, {0, 0, 0}, 0, end, 16 * day_s),
                            uniform_motion_segment(399, 3, {1, 0, 0}, {0, 0, 0}, 0, end, 4 * day_s)}));
    expect_error([&] { SolarSystemEphemeris e(path); }, ErrorCode::bad_input,
                 "no segment for Moon [301] relative to Earth-Moon barycentre [3] (segments target/center: "
                 "10/0, 3/0, 399/3)");
}

TEST(Ephemeris, SegmentsWithoutCommonTimeAreRejected) {
    using sh::test::uniform_motion_segment;
    const sh::test::TempDir dir;
    const std::string path = dir.write(
        "disjoint.bsp",
        sh::test::make_spk(
            {uniform_motion_segment(10, 0, {1, 0, 0}, {0, 0, 0}, 0, 32 * day_s, 16 * day_s),
             uniform_motion_segment(3, 0, {1, 0, 0}, {0, 0, 0}, 0, 32 * day_s, 16 * day_s),
             uniform_motion_segment(399, 3, {1, 0, 0}, {0, 0, 0}, 0, 32 * day_s, 4 * day_s),
             uniform_motion_segment(301, 3, {1, 0, 0}, {0, 0, 0}, 64 * day_s, 96 * day_s, 4 * day_s)}));
    expect_error([&] { SolarSystemEphemeris e(path); }, ErrorCode::bad_input, "have no time in common");
}

TEST(Ephemeris, MissingBundledFileIsAnIoError) {
    // data_file() lists the folders it searched.
    expect_error([] { (void)sh::astro::data_file("ephemeris/de999.bsp"); }, ErrorCode::io, "not found in");
}
