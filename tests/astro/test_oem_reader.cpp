// The CCSDS OEM reader: the standard's layout, interpolation against a closed-form orbit, time
// systems and frames against their definitions, and every rule a file can break.
#include <cmath>
#include <functional>
#include <sstream>
#include <string>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace a = sh::astro;

namespace {

// A circular orbit about the Earth, in closed form: radius 6778 km, period 92.6 min; the phase
// zero at 1968-12-21T12:00:00 TDB.
constexpr double radius_km = 6778.0;
const double rate_rad_s = std::sqrt(398600.4418 / (radius_km * radius_km * radius_km));
const double epoch0_tdb_s = -11333.0 * a::seconds_per_day;  // 1968-12-21T12:00:00 TDB (JD 2440212.0)

a::StateVector circular(double tdb_s) {
    const double u = rate_rad_s * (tdb_s - epoch0_tdb_s);
    return {radius_km * Eigen::Vector3d(std::cos(u), std::sin(u), 0.0),
            radius_km * rate_rad_s * Eigen::Vector3d(-std::sin(u), std::cos(u), 0.0)};
}

std::string fmt_epoch(double seconds_after_noon) {
    // 1968-12-21T12:00:00 plus seconds (< 12 h), as the OEM writes it.
    const double s = 12 * 3600.0 + seconds_after_noon;
    const int h = static_cast<int>(s / 3600.0), m = static_cast<int>((s - h * 3600.0) / 60.0);
    char out[64];
    std::snprintf(out, sizeof out, "1968-12-21T%02d:%02d:%09.6f", h, m, s - h * 3600.0 - m * 60.0);
    return out;
}

// An OEM of the circular orbit in the standard's layout (CCSDS 502.0-B-3, Figure 5-2), states
// every `step_s` from noon for `count` states, in TDB.
std::string circular_oem(const std::string& interpolation, int degree, double step_s, int count,
                         const std::string& frame = "ICRF", const std::string& center = "EARTH") {
    std::string text =
        "CCSDS_OEM_VERS = 3.0\n"
        "COMMENT  A circular orbit written for the reader's tests\n"
        "CREATION_DATE = 2026-12-23T00:00:00\n"
        "ORIGINATOR = STARHORIZON TESTS\n"
        "\n"
        "META_START\n"
        "OBJECT_NAME = CSM 103\n"
        "OBJECT_ID = 1968-118A\n"
        "CENTER_NAME = " +
        center +
        "\n"
        "REF_FRAME = " +
        frame +
        "\n"
        "TIME_SYSTEM = TDB\n"
        "START_TIME = " +
        fmt_epoch(0.0) +
        "\n"
        "STOP_TIME = " +
        fmt_epoch(step_s * (count - 1)) +
        "\n"
        "INTERPOLATION = " +
        interpolation +
        "\n"
        "INTERPOLATION_DEGREE = " +
        std::to_string(degree) +
        "\n"
        "META_STOP\n\n";
    for (int i = 0; i < count; ++i) {
        const a::StateVector s = circular(epoch0_tdb_s + step_s * i);
        char line[256];
        std::snprintf(line, sizeof line, "%s %.9f %.9f %.9f %.12f %.12f %.12f\n",
                      fmt_epoch(step_s * i).c_str(), s.r_km.x(), s.r_km.y(), s.r_km.z(), s.v_km_s.x(),
                      s.v_km_s.y(), s.v_km_s.z());
        text += line;
    }
    return text;
}

std::string error_of(const std::string& text) {
    try {
        (void)a::read_oem(text, "test.oem");
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
        return e.what();
    }
    return "(no error)";
}

}  // namespace

// Hermite of degree 7 (4 states) at 60 s steps and Lagrange of degree 8 against the closed form
// between the samples: the interpolation error of a 92-minute orbit sampled each minute is below
// a millimetre and a micrometre a second; at a sample, the sample itself.
TEST(OemReader, InterpolatesACircularOrbitToAMillimetre) {
    for (const auto& [method, degree] : {std::pair{"HERMITE", 7}, std::pair{"LAGRANGE", 8}}) {
        const auto file = a::read_oem(circular_oem(method, degree, 60.0, 121), "circular.oem");
        EXPECT_EQ(file->center(), a::Body::earth);
        ASSERT_EQ(file->coverage().size(), 1U);
        EXPECT_NEAR(file->coverage()[0].start_tdb_s, epoch0_tdb_s, 1e-6);
        EXPECT_NEAR(file->coverage()[0].end_tdb_s, epoch0_tdb_s + 7200.0, 1e-6);
        double worst_km = 0.0, worst_km_s = 0.0;
        for (double t = 0.0; t <= 7200.0; t += 17.3) {
            const a::StateVector got = file->state_gcrs(epoch0_tdb_s + t);
            const a::StateVector want = circular(epoch0_tdb_s + t);
            worst_km = std::max(worst_km, (got.r_km - want.r_km).norm());
            worst_km_s = std::max(worst_km_s, (got.v_km_s - want.v_km_s).norm());
        }
        EXPECT_LT(worst_km, 1e-6) << method;    // a millimetre
        EXPECT_LT(worst_km_s, 1e-9) << method;  // a micrometre a second
        // At a sample: the sample (to the nine decimals written).
        const a::StateVector at = file->state_gcrs(epoch0_tdb_s + 1800.0);
        EXPECT_LT((at.r_km - circular(epoch0_tdb_s + 1800.0).r_km).norm(), 2e-9) << method;
    }
}

// Hermite on two states is the cubic through their positions and velocities: for a trajectory that
// is a cubic in time it is exact, position and velocity, anywhere between them.
TEST(OemReader, HermiteOfTwoStatesIsTheCubic) {
    const auto cubic = [](double t) {  // t s after noon
        const Eigen::Vector3d c0(7000.0, -100.0, 20.0), c1(0.5, 7.5, -0.25), c2(-1e-3, 2e-4, 3e-5),
            c3(1e-7, -2e-7, 5e-8);
        return a::StateVector{c0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2.0 * c2 + 3.0 * t * c3)};
    };
    std::string text = circular_oem("HERMITE", 3, 600.0, 2);
    // Replace the two states with the cubic's.
    text = text.substr(0, text.find("META_STOP") + 11);
    for (const double t : {0.0, 600.0}) {
        const a::StateVector s = cubic(t);
        char line[256];
        std::snprintf(line, sizeof line, "%s %.12f %.12f %.12f %.15f %.15f %.15f\n", fmt_epoch(t).c_str(),
                      s.r_km.x(), s.r_km.y(), s.r_km.z(), s.v_km_s.x(), s.v_km_s.y(), s.v_km_s.z());
        text += line;
    }
    const auto file = a::read_oem(text, "cubic.oem");
    for (const double t : {0.0, 123.4, 300.0, 599.0}) {
        // The instant as the double it is (TDB seconds near -1e9 s step by 1.2e-7 s).
        const double tdb_s = epoch0_tdb_s + t, exact_t = tdb_s - epoch0_tdb_s;
        const a::StateVector got = file->state_gcrs(tdb_s);
        EXPECT_LT((got.r_km - cubic(exact_t).r_km).norm(), 1e-9) << t;
        EXPECT_LT((got.v_km_s - cubic(exact_t).v_km_s).norm(), 1e-12) << t;
    }
}

// EME2000 states are rotated to GCRS by the frame bias: r_gcrs = eme2000_from_gcrs' * r_eme2000.
TEST(OemReader, Eme2000IsRotatedByTheFrameBias) {
    const auto icrf = a::read_oem(circular_oem("HERMITE", 7, 60.0, 30), "a.oem");
    const auto eme = a::read_oem(circular_oem("HERMITE", 7, 60.0, 30, "EME2000"), "b.oem");
    const Eigen::Matrix3d gcrs_from_eme2000 = a::eme2000_from_gcrs().transpose();
    const double t = epoch0_tdb_s + 612.5;
    const a::StateVector i = icrf->state_gcrs(t), e = eme->state_gcrs(t);
    EXPECT_LT((e.r_km - gcrs_from_eme2000 * i.r_km).norm(), 1e-9);
    EXPECT_LT((e.v_km_s - gcrs_from_eme2000 * i.v_km_s).norm(), 1e-12);
    EXPECT_GT((e.r_km - i.r_km).norm(), 1e-4);  // the bias moves 6778 km by 0.6 m
}

// One trajectory keyed in each time system, its epochs moved by the scales' differences
// (TDB = TT + tdb_minus_tt_s, TT = TAI + 32.184 s, TAI = UTC + tai_minus_utc_s): the same
// state at the same instant from every file.
TEST(OemReader, TimeSystemsAreTheSameInstant) {
    const std::string tdb_text = circular_oem("HERMITE", 7, 60.0, 30);
    const auto reference = a::read_oem(tdb_text, "tdb.oem");
    const double tdb_s = epoch0_tdb_s + 400.0;
    const double tt_s = a::tt_from_tdb(tdb_s);
    // Re-key the file's epochs in TT: each epoch moves by TT - TDB at it.
    const auto rekey = [&](const std::string& system, const std::function<double(double)>& shift_s) {
        std::string out;
        std::istringstream in(tdb_text);
        std::string line;
        while (std::getline(in, line)) {
            if (line.rfind("TIME_SYSTEM", 0) == 0) line = "TIME_SYSTEM = " + system;
            const bool state = line.rfind("1968-12-21T", 0) == 0;
            const bool keyed = line.rfind("START_TIME", 0) == 0 || line.rfind("STOP_TIME", 0) == 0;
            if (state || keyed) {
                const std::size_t at = line.find("1968-12-21T");
                const std::size_t end = std::min(line.find(' ', at), line.size());
                const std::string epoch = line.substr(at, end - at);
                const double after_noon = (std::stoi(epoch.substr(11, 2)) - 12) * 3600.0 +
                                          std::stoi(epoch.substr(14, 2)) * 60.0 + std::stod(epoch.substr(17));
                line = line.substr(0, at) + fmt_epoch(after_noon + shift_s(epoch0_tdb_s + after_noon)) +
                       line.substr(end);
            }
            out += line + "\n";
        }
        return a::read_oem(out, system + ".oem");
    };
    const auto tt_file = rekey("TT", [](double t) { return -a::tdb_minus_tt_s(a::tt_from_tdb(t)); });
    const auto tai_file =
        rekey("TAI", [](double t) { return -a::tdb_minus_tt_s(a::tt_from_tdb(t)) - a::tt_minus_tai_s; });
    const a::UtcTime utc = a::utc_from_tt(tt_s);
    const double tai_minus_utc = a::tai_minus_utc_s(utc);
    const auto utc_file = rekey("UTC", [&](double t) {
        return -a::tdb_minus_tt_s(a::tt_from_tdb(t)) - a::tt_minus_tai_s - tai_minus_utc;
    });
    const a::StateVector want = reference->state_gcrs(tdb_s);
    for (const auto& file : {tt_file, tai_file, utc_file}) {
        // Epochs are written to the microsecond: 0.5 us of a 7.7 km/s orbit is 4 mm (TDB - TT,
        // 1.6 ms here, is 12 m).
        EXPECT_LT((file->state_gcrs(tdb_s).r_km - want.r_km).norm(), 5e-6);
    }
}

// Two segments with a gap: two spans, a state in either, an error naming the time in the gap.
TEST(OemReader, SegmentsWithAGapAreTwoSpans) {
    std::string first = circular_oem("LAGRANGE", 5, 60.0, 20);
    std::string second = circular_oem("LAGRANGE", 5, 60.0, 40);
    // The second segment: its last 15 states only (from 1500 s), its START_TIME moved.
    std::string meta = second.substr(second.find("META_START"));
    const std::size_t data = meta.find("META_STOP") + 10;
    std::string states = meta.substr(data);
    std::string kept;
    std::istringstream in(states);
    std::string line;
    int i = 0;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        if (i++ >= 25) kept += line + "\n";
    }
    meta = meta.substr(0, data);
    meta.replace(meta.find("START_TIME = ") + 13, fmt_epoch(1500.0).size(), fmt_epoch(1500.0));
    const auto file = a::read_oem(first + "\n" + meta + kept, "gap.oem");
    const auto spans = file->coverage();
    ASSERT_EQ(spans.size(), 2U);
    EXPECT_NEAR(spans[0].end_tdb_s - epoch0_tdb_s, 1140.0, 1e-6);
    EXPECT_NEAR(spans[1].start_tdb_s - epoch0_tdb_s, 1500.0, 1e-6);
    EXPECT_LT((file->state_gcrs(epoch0_tdb_s + 1600.0).r_km - circular(epoch0_tdb_s + 1600.0).r_km).norm(),
              1e-5);
    EXPECT_TRUE(a::covers(*file, epoch0_tdb_s + 100.0));
    EXPECT_FALSE(a::covers(*file, epoch0_tdb_s + 1300.0));
    try {
        (void)file->state_gcrs(epoch0_tdb_s + 1300.0);
        FAIL() << "no error in the gap";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        EXPECT_NE(std::string(e.what()).find("gap.oem"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("does not cover 1968-12-21 12:21"), std::string::npos)
            << e.what();
    }
}

// Every rule, with the line it names.
TEST(OemReader, RejectsWhatItDoesNotRead) {
    const std::string good = circular_oem("HERMITE", 7, 60.0, 10);
    const auto with = [&](const std::string& from, const std::string& to) {
        std::string t = good;
        const std::size_t at = t.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return t.replace(at, from.size(), to);
    };
    EXPECT_NE(error_of(with("CENTER_NAME = EARTH", "CENTER_NAME = MARS BARYCENTER"))
                  .find("line 9: CENTER_NAME 'MARS BARYCENTER'"),
              std::string::npos);
    EXPECT_NE(error_of(with("REF_FRAME = ICRF", "REF_FRAME = TOD")).find("REF_FRAME 'TOD' is not read"),
              std::string::npos);
    EXPECT_NE(error_of(with("TIME_SYSTEM = TDB", "TIME_SYSTEM = GPS")).find("TIME_SYSTEM 'GPS'"),
              std::string::npos);
    EXPECT_NE(error_of(with("INTERPOLATION = HERMITE\n", "")).find("has no INTERPOLATION"),
              std::string::npos);
    EXPECT_NE(error_of(with("INTERPOLATION_DEGREE = 7", "INTERPOLATION_DEGREE = 6")).find("must be odd"),
              std::string::npos);
    EXPECT_NE(error_of(with("INTERPOLATION_DEGREE = 7", "INTERPOLATION_DEGREE = 99")).find("outside 1-32"),
              std::string::npos);
    EXPECT_NE(error_of(with("CCSDS_OEM_VERS = 3.0", "CCSDS_OPM_VERS = 3.0"))
                  .find("line 1: an OEM starts with CCSDS_OEM_VERS"),
              std::string::npos);
    EXPECT_NE(error_of(with("META_STOP", "META_STOPP")).find("expected KEYWORD = value in the metadata"),
              std::string::npos);
    EXPECT_NE(error_of(with("OBJECT_ID = 1968-118A", "OBJECT_IDX = 1968-118A"))
                  .find("'OBJECT_IDX' is not an OEM metadata keyword"),
              std::string::npos);
    EXPECT_NE(error_of(with("OBJECT_ID = 1968-118A\n", "")).find("has no OBJECT_ID"), std::string::npos);
    EXPECT_NE(error_of(good.substr(0, good.find("META_STOP"))).find("ends inside a metadata block"),
              std::string::npos);
    // A state: a bad number, a missing field, epochs out of order, outside START .. STOP.
    const std::size_t first_state = good.find("1968-12-21T12:00:00.000000 ");
    std::string bad_number = good;
    bad_number.replace(bad_number.find(' ', first_state) + 1, 1, "x");
    EXPECT_NE(error_of(bad_number).find("line 18: x '"), std::string::npos) << error_of(bad_number);
    std::string nan_number = good;
    nan_number.replace(nan_number.find(' ', first_state) + 1, 4, "nan ");
    EXPECT_NE(error_of(nan_number).find("line 18:"), std::string::npos) << error_of(nan_number);
    std::string short_line = good;
    short_line.replace(short_line.rfind(' '), std::string::npos, "\n");
    EXPECT_NE(error_of(short_line).find("this line has 6 fields"), std::string::npos) << error_of(short_line);
    EXPECT_NE(
        error_of(with("1968-12-21T12:01:00.000000", "1968-12-21T11:59:00.000000")).find("must increase"),
        std::string::npos);
    EXPECT_NE(error_of(with("1968-12-21T12:01:00.000000", "1968-13-21T12:01:00.000000"))
                  .find("invalid calendar date"),
              std::string::npos);
    EXPECT_NE(
        error_of(good + "1968-12-21T14:00:00.000 1 2 3 4 5 6\n").find("outside START_TIME .. STOP_TIME"),
        std::string::npos);
    EXPECT_NE(error_of(circular_oem("HERMITE", 9, 60.0, 4))
                  .find("fewer than its interpolation of degree 9 needs (5)"),
              std::string::npos);
    EXPECT_NE(error_of(with("CSM 103", "CSM\x01")).find("not printable ASCII"), std::string::npos);
    EXPECT_NE(error_of("").find("the file is empty"), std::string::npos);
}

// Day-of-year epochs (YYYY-DDDThh:mm:ss) are the same instants as calendar ones; a trailing Z is
// allowed; COVARIANCE blocks are skipped.
TEST(OemReader, DayOfYearEpochsAndCovarianceBlocks) {
    const std::string good = circular_oem("HERMITE", 7, 60.0, 10);
    std::string doy = good;
    for (std::size_t at = doy.find("1968-12-21T"); at != std::string::npos;
         at = doy.find("1968-12-21T", at + 1))
        doy.replace(at, 11, "1968-356T");  // 21 December 1968 is day 356 (1968 is a leap year)
    doy +=
        "COVARIANCE_START\nEPOCH = 1968-356T12:00:00Z\nCOV_REF_FRAME = ICRF\n1.0\n0.1 1.0\nCOVARIANCE_STOP\n";
    const auto a_file = a::read_oem(good, "a.oem");
    const auto b_file = a::read_oem(doy, "b.oem");
    const double t = epoch0_tdb_s + 123.0;
    EXPECT_EQ(a_file->state_gcrs(t).r_km, b_file->state_gcrs(t).r_km);
    EXPECT_NE(b_file->description().find("CCSDS OEM 3.0, 1 segment, CSM 103, ICRF, TDB, Hermite degree 7"),
              std::string::npos)
        << b_file->description();
}
