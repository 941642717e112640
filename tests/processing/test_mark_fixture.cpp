// Whole marks against an independent computation (tests/data/mark-fixture.json, made by
// tools/make_mark_fixture.py from pyerfa, jplephem on the full DE440 file and mpmath, not from
// this code): each fixture mark becomes a card of a deck built here, read by deck::read_deck and
// processed by process_deck; its MarkGeometry (the CSM relative to the horizon body, the apparent
// star, theta(t), the sextant's landmark line, SFOV, NROT) and the geometry core's horizon point,
// m and dm/dh from it must match the fixture, and so must the estimator's prefit m and dm/dh.
// Unlike Pipeline.NoiseFreeDeckAtTruthHasNoResiduals, whose simulator calls mark_geometry itself,
// a frame, time, star-place or aberration error here does not cancel.
//
// Checked to fail (each change made to the library for a moment, then undone): the star left
// unaberrated (star off by 1.1e-4 rad, m by 1.1e-4 rad); the sign of GAST (theta, and m on the
// triaxial Earth) or of the Moon's W (theta, and m on the triaxial Moon) reversed; V/c subtracted
// in the horizon's aberration (m off by 2.2e-5 rad); the parallax taken for the body's centre, not
// the CSM (star off by 1.9e-9 rad); UT1 - UTC ignored (theta off by 1.3e-5); V taken in the
// Earth's rotating frame, not the inertial velocity rotated (m fails at every mark).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/processing/process.hpp"

#include "support.hpp"

namespace sh = starhorizon;
using nlohmann::json;
using sh::test::angle_between;
using sh::test::to_vector;

namespace {

// Tolerances. What separates the two computations is rounding and the routes taken, never the
// models: the same ERFA routines (as a C library here, through pyerfa there) and the same DE440
// Chebyshev records. Agreement found, the worst of the 34 marks (6 with method 2), in brackets.
namespace tol {
// The reader's TT against pyerfa's two-part Julian date (1.2e-7 s: one ulp of tt_s near 1e9 s).
inline constexpr double tt_s = 1e-6;
// CSM relative to the horizon body: the bundled excerpt's records are the full file's, so only
// rounding differs, as in the ephemeris fixture (sh::test::tol::ephemeris_*) (2.8e-8 km,
// 7.5e-14 km/s).
inline constexpr double csm_position_km = 1e-6;
inline constexpr double csm_velocity_km_s = 1e-9;
// The apparent star (rad): eraPmpx's linear space motion against eraPmsafe's rigorous one at radial
// velocity 0, the parallax as eraPmpx's term against a difference of vectors in au (3.8e-13 rad,
// Barnard's star, 10 arcsec a year; every catalog star within 1e-13 rad).
inline constexpr double star_rad = 1e-11;
// theta(t), max |element| difference. The instant: tt_s as a double (its ulp is 1.2e-7 s, and
// 2.4e-7 s beyond 2^30 s, before 1966) against two-part Julian dates, times the Earth's rotation
// rate 7.29e-5 rad/s, is 9e-12 rad an ulp; the equinox route R3(GAST) NPB against the CIO route
// R3(ERA) C2I, and the Moon's IAU 2009 angles composed two ways, add rounding only (9.2e-12).
inline constexpr double rotation = 5e-11;
// The horizon point (km): theta's rounding times the lever arm |Rs| (6.4e-8 km, an Earth mark of
// 1972: 9.2e-12 rad times 6,400 km).
inline constexpr double horizon_point_km = 1e-6;
// m (rad): the star's tolerance and rounding; theta's rounding cancels, as U and the horizon turn
// together (3.6e-13 rad).
inline constexpr double m_rad = 2e-11;
// dm/dh, relative: exact implicit differentiation against 40-digit central differences; the
// geometry's own reference tolerance (sh::test::tol::reference_partial) (7.1e-13).
inline constexpr double dm_dh_relative = 1e-9;
// The landmark line (rad): the same Comanche055 chain from the card's angles (1.2e-16 rad).
inline constexpr double landmark_rad = 1e-12;
// SFOV and NROT (deg): the star's tolerance, 1e-11 rad = 6e-10 deg (3.7e-12 deg).
inline constexpr double sextant_diagnostic_deg = 2e-9;
}  // namespace tol

std::string number(double x) {
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, x).ptr;  // shortest round trip
    return {buffer, end};
}

std::string numbers(const json& values) {
    std::string out;
    for (const auto& v : values) out += " " + number(v.get<double>());
    return out;
}

// The deck of one fixture entry: its deck cards, then one batch a mark, each mark at the vector's
// time.
std::string deck_text(const json& d) {
    std::ostringstream s;
    s << "TITLE MARK FIXTURE " << d.at("name").get<std::string>() << "\n";
    s << "DATE " << d.at("date").get<std::string>() << "\n";
    if (d.contains("liftoff")) s << "LIFTOFF " << d.at("liftoff").get<std::string>() << "\n";
    s << "TIMES " << d.at("times").get<std::string>() << "\n";
    if (d.contains("brcs_year")) s << "BRCS " << number(d.at("brcs_year")) << "\n";
    if (d.contains("eradius_km")) s << "ERADIUS " << number(d.at("eradius_km")) << "\n";
    if (d.contains("ut1_utc_s")) s << "UT1UTC " << number(d.at("ut1_utc_s")) << "\n";
    const json& v = d.at("vector");
    const std::string time = v.at("time");
    s << "VECTOR " << time << " " << v.at("body").get<std::string>() << "\n";
    s << "POSITION" << numbers(v.at("position_er")) << "\n";
    s << "VELOCITY" << numbers(v.at("velocity_er_per_hr")) << "\n";
    if (d.contains("refsmmat")) {
        for (int row = 0; row < 3; ++row) {
            s << "REFSMMAT " << row + 1 << numbers(d.at("refsmmat").at(row)) << "\n";
        }
    }
    for (const auto& star : d.value("stars", json::array())) {
        s << "STAR " << star.at("name").get<std::string>() << " " << number(star.at("ra_deg")) << " "
          << number(star.at("dec_deg")) << " " << number(star.at("pmra_cosdec_mas_per_yr")) << " "
          << number(star.at("pmdec_mas_per_yr")) << " " << number(star.at("parallax_mas")) << "\n";
    }
    for (const auto& star : d.value("starvecs", json::array())) {
        s << "STARVEC " << star.at("name").get<std::string>() << numbers(star.at("u_brcs")) << "\n";
    }
    for (const auto& mark : d.at("marks")) {
        s << "BATCH " << mark.at("batch").get<std::string>() << "\n";
        s << "BODY " << mark.at("body").get<std::string>() << "\n";
        if (mark.contains("ellipsoid")) {
            const json& e = mark.at("ellipsoid");
            s << "ELLIPSOID" << (e.is_string() ? " " + e.get<std::string>() : numbers(e)) << "\n";
        }
        s << "APRIORI " << number(mark.at("h_km")) << " " << number(mark.at("bias_mrad")) << " 10 0.1 0\n";
        s << "SIGMA 0.05\nITERATIONS 1\n";
        s << "METHOD " << (mark.contains("optics") ? "BOTH" : "1") << "\n";
        s << "OBS " << time << " " << mark.at("star").get<std::string>() << " "
          << mark.at("horizon").get<std::string>() << " " << number(mark.at("trunnion_deg")) << " 1";
        if (mark.contains("optics")) {
            const json& o = mark.at("optics");
            s << " " << number(o.at("shaft_deg")) << " " << number(o.at("inner_deg")) << " "
              << number(o.at("middle_deg")) << " " << number(o.at("outer_deg"));
        }
        s << "\n";
    }
    s << "END\n";
    return s.str();
}

Eigen::Matrix3d to_matrix(const json& rows) {
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) m.row(i) = to_vector(rows.at(i)).transpose();
    return m;
}

// The worst difference of each kind over the fixture, printed at the end.
struct Worst {
    double tt_s = 0, csm_r_km = 0, csm_v_km_s = 0, star_rad = 0, rotation = 0;
    double landmark_rad = 0, sextant_deg = 0, point_km = 0, m_rad = 0, dm_dh_relative = 0;
    double prefit_m_rad = 0, prefit_dm_dh_relative = 0;
};

void keep(double& worst, double value) {
    worst = std::max(worst, value);
}

// One method's horizon point, m and dm/dh from the geometry core, and the estimator's prefit m and
// dm/dh at the a priori (h0, bT0), against the fixture.
void check_observation(const sh::geometry::ComputedObservation& obs,
                       const sh::processing::MarkResidual& prefit, const json& expected, Worst& worst) {
    const double d_point = (obs.r_horizon_km - to_vector(expected.at("r_horizon_km"))).norm();
    const double m = expected.at("m_rad");
    const double dm_dh = expected.at("dm_dh_rad_per_km");
    const double d_m = std::fabs(obs.m_rad - m);
    const double d_dm_dh = sh::test::relative_difference(obs.dm_dh_rad_per_km, dm_dh);
    EXPECT_LE(d_point, tol::horizon_point_km);
    EXPECT_LE(d_m, tol::m_rad);
    EXPECT_LE(d_dm_dh, tol::dm_dh_relative);
    keep(worst.point_km, d_point);
    keep(worst.m_rad, d_m);
    keep(worst.dm_dh_relative, d_dm_dh);
    // The estimator's prefit table: m in mrad, dm/dh in mrad/km.
    ASSERT_TRUE(prefit.evaluated()) << prefit.rejection;
    const double d_prefit_m = std::fabs(prefit.computed * sh::constants::mrad_to_rad - m);
    const double d_prefit_dm_dh =
        sh::test::relative_difference((prefit).dm_dh_mrad_per_km * sh::constants::mrad_to_rad, dm_dh);
    EXPECT_LE(d_prefit_m, tol::m_rad);
    EXPECT_LE(d_prefit_dm_dh, tol::dm_dh_relative);
    keep(worst.prefit_m_rad, d_prefit_m);
    keep(worst.prefit_dm_dh_relative, d_prefit_dm_dh);
}

void check_mark(const sh::processing::BatchRun& run, const json& mark, Worst& worst) {
    SCOPED_TRACE("batch " + mark.at("batch").get<std::string>());
    ASSERT_EQ(run.marks().size(), 1U);
    const sh::processing::MarkGeometry& g = run.marks().front();
    const json& expected = mark.at("expected");

    const double d_r = (g.csm_brcs.r_km - to_vector(expected.at("csm_brcs_r_km"))).norm();
    const double d_v = (g.csm_brcs.v_km_s - to_vector(expected.at("csm_brcs_v_km_s"))).norm();
    const double d_star = angle_between(g.u_star_brcs, to_vector(expected.at("u_star_brcs")));
    const double d_rotation =
        (g.body_fixed_from_brcs - to_matrix(expected.at("body_fixed_from_brcs"))).cwiseAbs().maxCoeff();
    EXPECT_LE(d_r, tol::csm_position_km);
    EXPECT_LE(d_v, tol::csm_velocity_km_s);
    EXPECT_LE(d_star, tol::star_rad);
    EXPECT_LE(d_rotation, tol::rotation);
    keep(worst.csm_r_km, d_r);
    keep(worst.csm_v_km_s, d_v);
    keep(worst.star_rad, d_star);
    keep(worst.rotation, d_rotation);

    const double h_km = mark.at("h_km");
    const double bias_rad = mark.at("bias_mrad").get<double>() * sh::constants::mrad_to_rad;
    ASSERT_FALSE(run.solutions.empty());
    const auto& prefit1 = run.solutions.at(0).iterations.at(0).residuals.at(0);
    namespace geo = sh::geometry;
    const geo::Sighting& sighting = g.input.sighting;
    check_observation(geo::computed_observation_method1(run.reference, h_km, bias_rad, sighting), prefit1,
                      expected.at("method1"), worst);

    if (!mark.contains("optics")) return;
    ASSERT_TRUE(g.landmark_los_brcs && g.input.u_landmark && g.sfov_deg && g.nrot_deg);
    const double d_landmark =
        angle_between(*g.landmark_los_brcs, to_vector(expected.at("landmark_los_brcs")));
    const double d_sextant = std::max(std::fabs(*g.sfov_deg - expected.at("sfov_deg").get<double>()),
                                      std::fabs(*g.nrot_deg - expected.at("nrot_deg").get<double>()));
    EXPECT_LE(d_landmark, tol::landmark_rad);
    EXPECT_LE(d_sextant, tol::sextant_diagnostic_deg);
    keep(worst.landmark_rad, d_landmark);
    keep(worst.sextant_deg, d_sextant);
    ASSERT_EQ(run.solutions.size(), 2U);
    const auto& prefit2 = run.solutions.at(1).iterations.at(0).residuals.at(0);
    check_observation(
        geo::computed_observation_method2(run.reference, h_km, bias_rad, sighting, *g.input.u_landmark),
        prefit2, expected.at("method2"), worst);
}

}  // namespace

TEST(MarkFixture, WholeMarksAgreeWithTheIndependentComputation) {
    const json fixture = sh::test::load_json("mark-fixture.json");
    const auto& catalog = sh::test::bundled_catalog();
    Worst worst;
    std::size_t marks = 0;
    for (const json& d : fixture.at("decks")) {
        SCOPED_TRACE("deck " + d.at("name").get<std::string>());
        const sh::deck::Deck deck =
            sh::deck::read_deck(deck_text(d), d.at("name").get<std::string>() + ".deck", catalog);
        const double d_tt = std::fabs(deck.vector.epoch.tt_s - d.at("tt_s").get<double>());
        EXPECT_LE(d_tt, tol::tt_s);
        keep(worst.tt_s, d_tt);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        ASSERT_EQ(result.batches.size(), d.at("marks").size());
        for (std::size_t j = 0; j < result.batches.size(); ++j) {
            const sh::processing::BatchRun& run = result.batches[j];
            ASSERT_FALSE(run.error) << *run.error;
            EXPECT_EQ(run.brcs_year, d.at("brcs_year_used").get<double>());
            check_mark(run, d.at("marks").at(j), worst);
            ++marks;
        }
    }
    EXPECT_GE(marks, 30U);
    std::cout << marks << " marks; worst differences from the fixture: TT " << worst.tt_s << " s, CSM "
              << worst.csm_r_km << " km and " << worst.csm_v_km_s << " km/s, star " << worst.star_rad
              << " rad, theta " << worst.rotation << ", landmark line " << worst.landmark_rad
              << " rad, SFOV/NROT " << worst.sextant_deg << " deg, horizon point " << worst.point_km
              << " km, m " << worst.m_rad << " rad, dm/dh " << worst.dm_dh_relative << " relative; prefit m "
              << worst.prefit_m_rad << " rad, dm/dh " << worst.prefit_dm_dh_relative << " relative\n";
}
