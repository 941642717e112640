// The CCSDS messages (output/ndm_output.hpp): the RTN covariance against closed forms, the frames
// against ERFA's bias-precession, the epochs' calendar (leap second, carries), the KVN layout
// against hand-written files (tests/data/ndm/), the writers' refusals, and the messages of the
// bundled navigation deck against its solution.
#include <erfa.h>

#include <cmath>
#include <sstream>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/output/ndm_output.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/trajectory.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace out = sh::output;
using sh::astro::Matrix6;

namespace {
namespace tol = sh::test::tol;

// A full, symmetric, positive definite covariance with every element distinct (km^2, km^2/s,
// km^2/s^2): A A' + diag, A fixed.
Matrix6 hand_covariance() {
    Matrix6 a;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) a(i, j) = 0.1 * (i + 1) - 0.03 * (j + 2) * (i % 2 == 0 ? 1.0 : -1.0);
    Matrix6 scale = Matrix6::Identity();
    for (int i = 3; i < 6; ++i) scale(i, i) = 1e-3;  // velocities a thousand times smaller
    const Matrix6 c = scale * (a * a.transpose() + Matrix6::Identity()) * scale;
    return c;
}

double max_abs(const Matrix6& m) {
    return m.cwiseAbs().maxCoeff();
}

struct Navigation {
    sh::deck::Deck deck;
    sh::processing::ProcessResult result;
};

const Navigation& navigation_deck() {
    static const Navigation n = [] {
        const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
        Navigation out;
        out.deck = sh::deck::read_deck_file(
            std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-navigation.deck", catalog);
        out.result =
            sh::processing::process_deck(out.deck, sh::deck::catalog_with_user_stars(catalog, out.deck));
        return out;
    }();
    return n;
}

}  // namespace

// R = unit(r), N = unit(r x v), T = N x R: for r along +z and v along +x, R = z, N = y, T = x,
// so the RTN covariance is the inertial one with its axes permuted (x, y, z) -> (T, N, R), exactly.
TEST(Ndm, RtnCovarianceOfAnAxisAlignedStateIsAPermutation) {
    const Matrix6 c = hand_covariance();
    const sh::astro::StateVector s{{0.0, 0.0, 7000.0}, {7.5, 0.0, 0.0}};
    const Matrix6 rtn = out::rtn_covariance(s, c);
    const int from[6] = {2, 0, 1, 5, 3, 4};  // R = z, T = x, N = y; then their velocities
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) EXPECT_EQ(rtn(i, j), c(from[i], from[j])) << i << ", " << j;
}

// A state in the x-y plane at angle theta: R = (c, s, 0), T = (-s, c, 0), N = z. For a diagonal
// inertial covariance diag(a, b, g) in position, the RTN block is
//     [[a c^2 + b s^2, (b - a) s c, 0], [(b - a) s c, a s^2 + b c^2, 0], [0, 0, g]],
// and the same for the velocities.
TEST(Ndm, RtnCovarianceOfAPlanarStateMatchesItsClosedForm) {
    const double theta = 0.7, c = std::cos(theta), s = std::sin(theta);
    const sh::astro::StateVector state{{42000.0 * c, 42000.0 * s, 0.0},
                                       {-3.0 * s + 0.4 * c, 3.0 * c + 0.4 * s, 0.0}};
    const double a = 4.0, b = 0.25, g = 1.5, av = 4e-6, bv = 9e-6, gv = 1e-6;
    Matrix6 inertial = Matrix6::Zero();
    inertial.diagonal() << a, b, g, av, bv, gv;
    const Matrix6 rtn = out::rtn_covariance(state, inertial);
    Matrix6 expected = Matrix6::Zero();
    for (int k = 0; k < 2; ++k) {
        const double p = k == 0 ? a : av, q = k == 0 ? b : bv, z = k == 0 ? g : gv;
        const int o = 3 * k;
        expected(o, o) = p * c * c + q * s * s;
        expected(o + 1, o + 1) = p * s * s + q * c * c;
        expected(o, o + 1) = expected(o + 1, o) = (q - p) * s * c;
        expected(o + 2, o + 2) = z;
    }
    EXPECT_LE(max_abs(rtn - expected), tol::few_roundings * max_abs(expected));
}

// RTN axes are the state's own: the RTN covariance is the same whichever inertial axes the state
// and covariance come in (BRCS, or EME2000 by way of the library's rotation).
TEST(Ndm, RtnCovarianceDoesNotDependOnTheInertialAxes) {
    const Matrix6 c = hand_covariance();
    const sh::astro::StateVector brcs{{-61253.4, 23633.1, 13356.8}, {-4.38, -8.70, -4.69}};
    const Eigen::Matrix3d eme2000_from_brcs = out::ndm_frame_from_brcs(out::NdmFrame::eme2000, 1969.0);
    const sh::astro::StateVector eme2000{eme2000_from_brcs * brcs.r_km, eme2000_from_brcs * brcs.v_km_s};
    const Matrix6 in_brcs = out::rtn_covariance(brcs, c);
    const Matrix6 in_eme2000 = out::rtn_covariance(eme2000, out::rotated_covariance(eme2000_from_brcs, c));
    EXPECT_LE(max_abs(in_brcs - in_eme2000), tol::few_roundings * 10 * max_abs(c));
    EXPECT_THROW((void)out::rtn_covariance({{7000.0, 0.0, 0.0}, {3.0, 0.0, 0.0}}, c), sh::Error);  // radial v
}

// BRCS = rp rb (eraPmat06, bias then precession to the epoch): EME2000 from BRCS is then rb rb'
// rp' = rp', the precession alone, which ERFA's eraBp06 gives apart; ICRF from BRCS is (rp rb)'.
TEST(Ndm, FramesFromBrcsAreErfasBiasAndPrecession) {
    for (const double year : {1969.0, 1970.0}) {
        double djm0 = 0.0, djm = 0.0, rb[3][3], rp[3][3], rbp[3][3];
        eraEpb2jd(year, &djm0, &djm);
        eraBp06(djm0, djm, rb, rp, rbp);
        Eigen::Matrix3d precession, bias_precession;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                precession(i, j) = rp[i][j];
                bias_precession(i, j) = rbp[i][j];
            }
        EXPECT_LE((out::ndm_frame_from_brcs(out::NdmFrame::eme2000, year) - precession.transpose()).norm(),
                  tol::rotation_matrix);
        EXPECT_LE((out::ndm_frame_from_brcs(out::NdmFrame::icrf, year) - bias_precession.transpose()).norm(),
                  tol::rotation_matrix);
    }
}

TEST(Ndm, EpochsAreUtcToTheMicrosecond) {
    const auto tt = [](int y, int m, int d, double s) { return sh::astro::tt_from_utc({{y, m, d}, s}); };
    EXPECT_EQ(out::ndm_epoch(tt(1968, 12, 21, 15 * 3600.0 + 51 * 60.0)), "1968-12-21T15:51:00.000000");
    EXPECT_EQ(out::ndm_epoch(tt(1968, 12, 21, 57059.25)), "1968-12-21T15:50:59.250000");
    // 0.4 us before the minute rounds up into it, carrying into the hour and the day.
    EXPECT_EQ(out::ndm_epoch(tt(1968, 12, 21, 86400.0 - 4e-7)), "1968-12-22T00:00:00.000000");
    // The leap second at the end of 1972-06-30 is second 60.
    EXPECT_EQ(out::ndm_epoch(tt(1972, 6, 30, 86400.5)), "1972-06-30T23:59:60.500000");
    EXPECT_EQ(out::ndm_epoch(tt(1972, 7, 1, 0.0)), "1972-07-01T00:00:00.000000");
    EXPECT_EQ(out::ndm_creation_date(0), "1970-01-01T00:00:00");
    EXPECT_EQ(out::ndm_creation_date(951782400 + 86399), "2000-02-29T23:59:59");
}

TEST(Ndm, SampleTimesCoverTheSpanOnAFixedStep) {
    const std::vector<double> t = sh::processing::sample_times(100.0, 400.0, 60.0);
    EXPECT_EQ(t, (std::vector<double>{100.0, 160.0, 220.0, 280.0, 340.0, 400.0}));
    const std::vector<double> uneven = sh::processing::sample_times(0.0, 130.0, 60.0);
    EXPECT_EQ(uneven, (std::vector<double>{0.0, 60.0, 120.0, 130.0}));
    // An end a rounding away from a grid time is that time, once.
    EXPECT_EQ(sh::processing::sample_times(0.0, 120.0 + 1e-9, 60.0).size(), 3U);
    EXPECT_EQ(sh::processing::sample_times(5.0, 5.0, 60.0), std::vector<double>{5.0});
    EXPECT_THROW((void)sh::processing::sample_times(0.0, 10.0, 0.0), sh::Error);
    EXPECT_THROW((void)sh::processing::sample_times(10.0, 0.0, 1.0), sh::Error);
    EXPECT_THROW((void)sh::processing::sample_times(0.0, 3e6, 1.0), sh::Error);  // > 1,000,000 samples
}

// The layout, byte for byte, against hand-written messages (tests/data/ndm/).
TEST(Ndm, OpmLayoutIsTheStandardsKvn) {
    out::OpmMessage m;
    m.creation_date = "2024-01-02T03:04:05";
    m.comments = {"a hand-built state"};
    m.object.center_name = "MOON";
    m.epoch_tt_s = sh::astro::tt_from_utc({{1969, 5, 21}, 12 * 3600.0 + 30.5});
    m.r_km = {1234.5, -2345.25, 3456.125};
    m.v_km_s = {-0.5, 1.25, -1.75e-3};
    Matrix6 c = Matrix6::Zero();
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j <= i; ++j) c(i, j) = c(j, i) = (i + 1) * 10 + (j + 1);
    m.covariance = c;
    m.covariance_frame = "RTN";
    EXPECT_EQ(out::format_opm(m), sh::test::slurp(std::string(STARHORIZON_TEST_DATA_DIR) + "/ndm/hand.opm"));
}

TEST(Ndm, OemLayoutIsTheStandardsKvn) {
    out::OemMessage m;
    m.creation_date = "2024-01-02T03:04:05";
    m.comments = {"two hand-built segments"};
    const double t0 =
        sh::astro::tt_from_utc({{2000, 3, 1}, 16 * 3600.0});  // SI seconds are UTC ones since 1972
    out::OemSegment one;
    one.comments = {"three samples: Hermite interpolation of degree 5 at most"};
    for (int k = 0; k < 3; ++k) {
        one.samples.push_back({t0 + 60.0 * k, {1000.0 + k, -2000.0, 3000.5}, {1.0, -0.25 * k, 0.125}});
    }
    out::OemSegment two;
    two.object.ref_frame = "ICRF";
    two.samples.push_back({t0 + 3600.0, {-1.0, 2.0, -3.0}, {0.001, -0.002, 0.003}});
    m.segments = {one, two};
    EXPECT_EQ(out::format_oem(m), sh::test::slurp(std::string(STARHORIZON_TEST_DATA_DIR) + "/ndm/hand.oem"));
}

TEST(Ndm, WritersRefuseWhatAMessageCannotHold) {
    out::OemMessage empty;
    empty.creation_date = "2024-01-02T03:04:05";
    EXPECT_THROW((void)out::format_oem(empty), sh::Error);
    out::OemSegment backwards;
    backwards.samples = {{10.0, {7000.0, 0, 0}, {0, 7, 0}}, {10.0, {7000.0, 0, 0}, {0, 7, 0}}};
    out::OemMessage m = empty;
    m.segments = {backwards};
    EXPECT_THROW((void)out::format_oem(m), sh::Error);
    out::OpmMessage opm;
    opm.creation_date = "2024-01-02T03:04:05";
    opm.r_km = {7000.0, 0.0, std::nan("")};
    EXPECT_THROW((void)out::format_opm(opm), sh::Error);
    opm.r_km.z() = 0.0;
    opm.comments = {"two\nlines"};
    EXPECT_THROW((void)out::format_opm(opm), sh::Error);
    opm.comments.clear();
    opm.object.object_name = "";
    EXPECT_THROW((void)out::format_opm(opm), sh::Error);
}

// The bundled navigation deck: two batches solve for the vector, so two OPM files; each OPM is
// the solution's vector and covariance rotated from BRCS (and back again, to rounding).
TEST(Ndm, NavigationDeckOpmIsItsSolutionInEme2000) {
    const Navigation& n = navigation_deck();
    const std::vector<out::OpmFile> files = out::opm_files(n.deck, "out/nav.opm");
    ASSERT_EQ(files.size(), 2U);
    EXPECT_EQ(files[0].path, "out/nav.TLCNAV1.m1.opm");
    EXPECT_EQ(files[1].path, "out/nav.TLCNAV2.m1.opm");
    EXPECT_EQ(out::opm_files(n.deck, "a.b/nav")[0].path, "a.b/nav.TLCNAV1.m1");
    out::NdmSettings settings;
    settings.creation_date = "2024-01-02T03:04:05";
    for (std::size_t b = 0; b < 2; ++b) {
        const sh::processing::BatchRun& run = n.result.batches[b];
        const sh::processing::Solution& s = run.solutions.at(0);
        const out::OpmMessage m = out::opm_of_solution(n.deck, run, s, settings);
        const Eigen::Matrix3d brcs_from_eme2000 =
            out::ndm_frame_from_brcs(out::NdmFrame::eme2000, 1969.0).transpose();
        const sh::astro::CsmVector v = s.state().vector();
        EXPECT_LE((brcs_from_eme2000 * m.r_km - v.brcs.r_km).norm(), 1e-15 * v.brcs.r_km.norm() * 10);
        EXPECT_LE((brcs_from_eme2000 * m.v_km_s - v.brcs.v_km_s).norm(), 1e-15 * v.brcs.v_km_s.norm() * 10);
        const Matrix6 back = out::rotated_covariance(brcs_from_eme2000, *m.covariance);
        EXPECT_LE(max_abs(back - s.state().vector_covariance()),
                  1e-14 * max_abs(s.state().vector_covariance()));
        EXPECT_EQ(m.covariance_frame, "EME2000");
        EXPECT_DOUBLE_EQ(m.epoch_tt_s, v.epoch_tt_s);
        const std::string text = out::format_opm(m);
        EXPECT_NE(text.find("COMMENT batch " + n.deck.batches[b].name + ", method 1 (trunnion only)"),
                  std::string::npos);
        EXPECT_NE(text.find("CENTER_NAME = EARTH\nREF_FRAME = EME2000\nTIME_SYSTEM = UTC\n"),
                  std::string::npos);
    }
    // A deck that solves for no vector has no OPM file.
    const sh::deck::Deck translunar =
        sh::deck::read_deck_file(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck",
                                 sh::astro::StarCatalog::bundled());
    EXPECT_TRUE(out::opm_files(translunar, "x.opm").empty());
}

// The OEM of the predicted trajectory passes through the marks' states (the same prediction,
// ephem's) at the marks' times, which lie on its 60 s grid.
TEST(Ndm, PredictedTrajectoryPassesThroughTheMarks) {
    const Navigation& n = navigation_deck();
    const auto trajectories = sh::processing::predicted_trajectories(n.deck, n.result, 60.0);
    ASSERT_EQ(trajectories.size(), 2U);
    for (const sh::processing::SampledTrajectory& t : trajectories) {
        const sh::processing::BatchRun& run = n.result.batches[t.batch_index];
        std::size_t found = 0;
        for (const sh::processing::MarkGeometry& mark : run.marks()) {
            for (std::size_t j = 0; j < t.tt_s.size(); ++j) {
                if (std::abs(t.tt_s[j] - mark.tt_s) > 1e-6) continue;
                ++found;
                EXPECT_LE((t.states[j].r_km - mark.csm_brcs.r_km).norm(), 1e-6);  // 1 mm
                EXPECT_LE((t.states[j].v_km_s - mark.csm_brcs.v_km_s).norm(), 1e-9);
            }
        }
        EXPECT_EQ(found, run.marks().size());
        EXPECT_DOUBLE_EQ(t.tt_s.front(), run.marks().front().tt_s);
        EXPECT_DOUBLE_EQ(t.tt_s.back(), run.marks().back().tt_s);
    }
    out::NdmSettings settings;
    settings.creation_date = "2024-01-02T03:04:05";
    const std::string text =
        out::format_oem(out::trajectory_oem(n.deck, n.result, trajectories, settings, "test"));
    EXPECT_NE(text.find("INTERPOLATION = HERMITE\nINTERPOLATION_DEGREE = 7\nMETA_STOP\n"), std::string::npos);
}
