// Reference frames: orthonormality, round trips, precession by hand, Earth rotation, and the
// Moon's pole and libration.
#include <erfa.h>

#include <thread>
#include <vector>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace a = sh::astro;

namespace {
namespace tol = sh::test::tol;
constexpr double arcsec = sh::constants::arcsec_to_rad;

// The hand values below against the library's frames (IAU 2006/2000A precession-nutation through
// ERFA, the IAU lunar orientation), each with what the hand value leaves out:
// - the J2000 pole's tilt in BRCS 1970: the frame bias, at most 0.02", and half as much again;
constexpr double frame_bias_arcsec = 0.03;
// - a year of precession of the x axis: the general precession in longitude (50.29" a year)
//   quoted to 0.1", to 1 % of it;
constexpr double general_precession_arcsec = 0.5;
// - the mean pole's motion, 20.04" a year quoted to 0.01": 0.0025" over half a year, twenty
//   times that;
constexpr double precession_in_declination_arcsec = 0.05;
// - the turn in an hour of UT1: the quoted 15.041067 deg is the Earth rotation angle's
//   15.0410672; precession and nutation over the hour add at most 0.006" (2e-6 deg);
constexpr double earth_turn_in_an_hour_deg = 1e-5;
// - the Moon's pole from the ecliptic pole: 1.54 deg is the mean; the series' periodic terms
//   move the pole about it by up to 0.04 deg over 1960-2040;
constexpr double cassini_inclination_deg = 0.05;
// - the prime meridian after a sidereal month: W's periodic terms (3.561 sin E1 deg, E1 moving
//   1.4 deg in the month, and smaller ones) turn it by about 0.06 deg (0.001 rad); twenty times;
constexpr double meridian_after_a_month_rad = 0.02;
// - the pole's right ascension at J2000 from the E1 term alone: the terms after it (amplitudes
//   0.1204, 0.0700, 0.0172 deg and smaller, 0.22 deg together) left out.
constexpr double pole_ra_deg = 0.2;

double angle_between(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
    return std::atan2(x.cross(y).norm(), x.dot(y));
}

void expect_rotation(const Eigen::Matrix3d& m) {
    EXPECT_LE((m * m.transpose() - Eigen::Matrix3d::Identity()).norm(), tol::rotation_matrix);
    EXPECT_NEAR(m.determinant(), 1.0, tol::rotation_matrix);
}
}  // namespace

TEST(Frames, RotationsAreOrthonormal) {
    sh::test::Random rng(17);
    for (int i = 0; i < 50; ++i) {
        const double tt = rng.uniform(-40.0, 40.0) * 365.25 * 86400.0;
        expect_rotation(a::brcs_from_gcrs(rng.uniform(1960.0, 2040.0)));
        expect_rotation(a::earth_fixed_from_gcrs(tt, 0.1));
        expect_rotation(a::moon_fixed_from_gcrs(tt));
        const Eigen::Matrix3d brcs = a::brcs_from_gcrs(1970.0);
        const Eigen::Matrix3d theta = a::body_fixed_from_brcs(a::Body::earth, brcs, tt, 0.0);
        expect_rotation(theta);
        // theta then its inverse returns a vector unchanged.
        const Eigen::Vector3d v = rng.unit_vector() * 1e5;
        EXPECT_LE((theta.transpose() * (theta * v) - v).norm(), tol::rotation_matrix * v.norm());
    }
}

TEST(Frames, PrecessionOfThePoleToB1970ByHand) {
    // The J2000 pole seen in BRCS 1970 is tilted by the precession angle theta_A
    // (Capitaine et al. 2003): theta_A = 2004.191903" T - 0.4294934" T^2 - 0.04182264" T^3,
    // T = (B1970.0 - J2000.0) in Julian centuries = -0.300006 -> |theta_A| = 601.31".
    // (The frame bias adds at most 0.02" to the tilt.)
    const double t = (a::tt_from_besselian_epoch(1970.0) / 86400.0) / 36525.0;
    EXPECT_NEAR(t, -0.300006, tol::last_decimal(6));
    const double theta_a_arcsec = 2004.191903 * t - 0.4294934 * t * t - 0.04182264 * t * t * t;
    const Eigen::Vector3d pole_j2000_in_brcs = a::brcs_from_gcrs(1970.0) * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(angle_between(pole_j2000_in_brcs, Eigen::Vector3d::UnitZ()) / arcsec,
                std::fabs(theta_a_arcsec), frame_bias_arcsec);
    EXPECT_NEAR(std::fabs(theta_a_arcsec), 601.31, tol::last_decimal(2));
    // Half a year of precession is about 25 arcsec (docs/model.md §3): BRCS 1969 vs 1970 x axes.
    const Eigen::Vector3d x69 = a::brcs_from_gcrs(1969.0).row(0).transpose();
    const Eigen::Vector3d x70 = a::brcs_from_gcrs(1970.0).row(0).transpose();
    EXPECT_NEAR(angle_between(x69, x70) / arcsec, 50.3,
                general_precession_arcsec);  // general precession, a year
}

TEST(Frames, EarthPoleOfDateIsTheMeanPoleUpToNutation) {
    // The Earth-fixed z axis (true pole of date) differs from the mean pole of date (the z axis
    // of the BRCS of that very epoch) by nutation only: at most 9.2" in obliquity and 6.9"
    // (17.2" sin eps) across, 11.5" together. The mean pole moves from BRCS 1970's by the
    // precession in declination, 20.04" a year.
    const Eigen::Matrix3d brcs = a::brcs_from_gcrs(1970.0);
    double worst_nutation = 0.0;
    for (int day = -180; day <= 180; day += 10) {
        const double tt = a::tt_from_besselian_epoch(1970.0) + day * 86400.0;
        const Eigen::Matrix3d theta = a::body_fixed_from_brcs(a::Body::earth, brcs, tt, 0.0);
        const Eigen::Vector3d true_pole_in_gcrs = (theta * brcs).row(2).transpose();
        const Eigen::Vector3d mean_pole_in_gcrs =
            a::brcs_from_gcrs(a::besselian_epoch(tt)).row(2).transpose();
        const double nutation = angle_between(true_pole_in_gcrs, mean_pole_in_gcrs) / arcsec;
        EXPECT_LT(nutation, 11.6) << day;
        worst_nutation = std::max(worst_nutation, nutation);
        const Eigen::Vector3d brcs_pole_in_gcrs = brcs.row(2).transpose();
        EXPECT_NEAR(angle_between(mean_pole_in_gcrs, brcs_pole_in_gcrs) / arcsec,
                    20.04 * std::fabs(day) / 365.25, precession_in_declination_arcsec)
            << day;
    }
    EXPECT_GT(worst_nutation, 5.0);  // nutation is really applied
}

TEST(Frames, EarthRotatesAtTheSiderealRate) {
    // One hour of UT1 turns the Earth by 15.0411 deg about its pole.
    const double tt = a::tt_from_utc({{1969, 7, 20}, 0.0});
    const Eigen::Matrix3d r0 = a::earth_fixed_from_gcrs(tt, 0.0);
    const Eigen::Matrix3d r1 = a::earth_fixed_from_gcrs(tt + 3600.0, 0.0);
    const Eigen::AngleAxisd turn(r1 * r0.transpose());
    EXPECT_NEAR(turn.angle() * sh::constants::rad_to_deg, 15.041067, earth_turn_in_an_hour_deg);
    EXPECT_LT(turn.axis().z(), -0.99999);  // the frame turns +z, so coordinates turn -z
    // dut1 of 1 s shifts the angle by 15.041 arcsec.
    const Eigen::AngleAxisd dut1(a::earth_fixed_from_gcrs(tt, 1.0) * r0.transpose());
    EXPECT_NEAR(dut1.angle() / arcsec, 15.0411, tol::last_decimal(4));  // the rotation angle alone
}

TEST(Frames, MoonPoleNearTheEclipticPole) {
    // Cassini's laws: the lunar pole stays 1.54 deg from the ecliptic pole.
    const double eps = 84381.406 * arcsec;  // obliquity of the ecliptic at J2000
    const Eigen::Vector3d ecliptic_pole(0.0, -std::sin(eps), std::cos(eps));
    for (int year = 1960; year <= 2040; year += 4) {
        const double tt = a::tt_from_utc({{year, 3, 1}, 0.0});
        const Eigen::Vector3d pole = a::moon_fixed_from_gcrs(tt).row(2).transpose();
        EXPECT_NEAR(angle_between(pole, ecliptic_pole) * sh::constants::rad_to_deg, 1.54,
                    cassini_inclination_deg)
            << year;
    }
}

TEST(Frames, SubEarthPointStaysWithinTheLibration) {
    // The optical libration keeps the sub-Earth point within about 8 deg of longitude and 7 deg of
    // latitude of the Moon-fixed origin. The Earth's direction from the Moon from ERFA's analytical
    // Moon (good to about 10 km, far better than needed here).
    double worst_lon = 0.0, worst_lat = 0.0;
    for (int day = 0; day < 4 * 365; day += 3) {
        const double tt = a::tt_from_utc({{1968, 1, 1}, 0.0}) + day * 86400.0;
        const a::JulianDate jd = a::tt_julian_date(tt);
        double pv[2][3];
        eraMoon98(jd.jd1, jd.jd2, pv);
        const Eigen::Vector3d earth_from_moon = -Eigen::Vector3d(pv[0][0], pv[0][1], pv[0][2]);
        const Eigen::Vector3d e = a::moon_fixed_from_gcrs(tt) * earth_from_moon.normalized();
        worst_lon = std::max(worst_lon, std::fabs(std::atan2(e.y(), e.x())));
        worst_lat = std::max(worst_lat, std::fabs(std::asin(e.z())));
    }
    std::cout << "sub-Earth point: |longitude| <= " << worst_lon * sh::constants::rad_to_deg
              << " deg, |latitude| <= " << worst_lat * sh::constants::rad_to_deg << " deg\n";
    EXPECT_LT(worst_lon * sh::constants::rad_to_deg, 8.5);
    EXPECT_GT(worst_lon * sh::constants::rad_to_deg, 6.0);
    EXPECT_LT(worst_lat * sh::constants::rad_to_deg, 7.5);
    EXPECT_GT(worst_lat * sh::constants::rad_to_deg, 6.0);
}

TEST(Frames, MoonRotatesOnceASiderealMonth) {
    const a::LunarOrientation o0 = a::lunar_orientation(0.0);
    const a::LunarOrientation o1 = a::lunar_orientation(86400.0 * 27.321661);
    EXPECT_NEAR(std::remainder(o1.prime_meridian_rad - o0.prime_meridian_rad, 2 * sh::constants::pi), 0.0,
                meridian_after_a_month_rad);
    EXPECT_NEAR(o0.pole_ra_rad * sh::constants::rad_to_deg,
                269.9949 - 3.8787 * std::sin(125.045 * sh::constants::deg_to_rad), pole_ra_deg);
}

// EME2000 from GCRS is the frame bias B = R1(-eta0) R2(xi0) R3(dalpha0): against the IERS
// Conventions (2010) angles (eq. 5.21: xi0 = -16.617 mas, eta0 = -6.8192 mas, dalpha0 = -14.6 mas)
// built with ERFA's rotations, within 0.05 mas (the angles are quoted to 0.1 uas, 0.01 mas for dalpha0), and
// against ERFA's IAU 2000 bias (eraBp00's rb, from eraBi00's angles), which the IAU 2006 one
// matches to a few micro-arcseconds.
TEST(Frames, Eme2000FromGcrsIsTheFrameBias) {
    constexpr double mas = 1e-3 * arcsec;
    double b[3][3];
    eraIr(b);
    eraRz(-14.6 * mas, b);
    eraRy(-16.617 * mas, b);
    eraRx(6.8192 * mas, b);
    const Eigen::Matrix3d eme2000_from_gcrs = a::eme2000_from_gcrs();
    expect_rotation(eme2000_from_gcrs);
    double worst = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) worst = std::fmax(worst, std::abs(eme2000_from_gcrs(i, j) - b[i][j]));
    EXPECT_LE(worst, 0.05 * mas);  // 2.4e-10 rad
    double rb[3][3], rp[3][3], rbp[3][3];
    eraBp00(a::j2000_jd, 0.0, rb, rp, rbp);
    worst = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) worst = std::fmax(worst, std::abs(eme2000_from_gcrs(i, j) - rb[i][j]));
    EXPECT_LE(worst, 0.01 * mas);
    // The bias is 23 mas: the ICRF pole 18 mas from EME2000's, and not nothing.
    const Eigen::Vector3d pole = eme2000_from_gcrs * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(angle_between(pole, Eigen::Vector3d::UnitZ()), std::hypot(16.617, 6.8192) * mas, 0.01 * mas);
}

TEST(Frames, BadYear) {
    EXPECT_THROW((void)a::brcs_from_gcrs(std::nan("")), sh::Error);
    EXPECT_THROW((void)a::brcs_from_gcrs(3000.0), sh::Error);
}

TEST(Frames, InterpolatedEarthOrientationIsTheExactOneToRounding) {
    // EarthOrientation (nutation tabled hourly, cubic interpolation) against eraNut06a and the
    // exact earth_fixed_from_gcrs at 400 instants over 1960-2040, some on the nodes, and with
    // two threads sharing one table. The bound of frames.hpp is 1e-14 rad for the angles; the
    // rotation's elements move by as much (the nutation enters it and the equation of the
    // equinoxes linearly), plus the rounding of the two ways of building it (a few 1e-16).
    constexpr double angle_bound_rad = 1e-14;
    constexpr double rotation_rounding = angle_bound_rad + 1e-15;
    sh::test::Random rng(2000);
    const a::EarthOrientation orientation(0.2);
    double worst_angle = 0.0, worst_rotation = 0.0;
    for (int i = 0; i < 400; ++i) {
        double tt = rng.uniform(-40.0, 40.0) * 365.25 * 86400.0;
        if (i % 10 == 0) tt = std::round(tt / 3600.0) * 3600.0;  // on a node
        const a::JulianDate jd = a::tt_julian_date(tt);
        double dpsi = 0.0, deps = 0.0;
        eraNut06a(jd.jd1, jd.jd2, &dpsi, &deps);
        const auto [ipsi, ieps] = orientation.nutation_rad(tt);
        worst_angle = std::max({worst_angle, std::fabs(ipsi - dpsi), std::fabs(ieps - deps)});
        const Eigen::Matrix3d exact = a::earth_fixed_from_gcrs(tt, 0.2);
        worst_rotation =
            std::max(worst_rotation, (orientation.fixed_from_gcrs(tt) - exact).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst_angle, angle_bound_rad);
    EXPECT_LE(worst_rotation, rotation_rounding);
    // Two threads filling and reading one table over a batch-like span, 97 s apart.
    std::vector<double> errors(2, 0.0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 2; ++t) {
        threads.emplace_back([&, t] {
            for (int k = 0; k < 200; ++k) {
                const double tt = -950e6 + 97.0 * (2 * k + t);
                errors[static_cast<std::size_t>(t)] =
                    std::max(errors[static_cast<std::size_t>(t)],
                             (orientation.fixed_from_gcrs(tt) - a::earth_fixed_from_gcrs(tt, 0.2))
                                 .cwiseAbs()
                                 .maxCoeff());
            }
        });
    }
    for (auto& th : threads) th.join();
    EXPECT_LE(std::max(errors[0], errors[1]), rotation_rounding);
}

TEST(Frames, NutationNodesAreSharedByEveryEarthOrientation) {
    // A node depends on its time alone: two orientations of different UT1 - UTC read the same
    // nodes (the process-wide table), and the same nutation to the bit, whether a node was just
    // computed, read back, or computed again after the node 8,192 hours away took its slot. On a
    // node the interpolation is that node, eraNut06a's own doubles.
    const double node_tt = -979214400.0;  // 1968-12-21 0h TT, a whole hour
    const double later_tt = node_tt + 8192 * a::EarthOrientation::nutation_node_spacing_s;
    const a::JulianDate jd = a::tt_julian_date(node_tt);
    double dpsi = 0.0, deps = 0.0;
    eraNut06a(jd.jd1, jd.jd2, &dpsi, &deps);
    const a::EarthOrientation first(0.2), second(-0.4);
    const auto at_node = first.nutation_rad(node_tt);
    EXPECT_EQ(at_node.first, dpsi);
    EXPECT_EQ(at_node.second, deps);
    const double between_tt = node_tt + 1234.5;
    const auto by_first = first.nutation_rad(between_tt);
    const auto by_second = second.nutation_rad(between_tt);
    EXPECT_EQ(by_first.first, by_second.first);
    EXPECT_EQ(by_first.second, by_second.second);
    (void)second.nutation_rad(later_tt + 1234.5);  // the same slots, 8,192 nodes on
    const auto again = first.nutation_rad(between_tt);
    EXPECT_EQ(again.first, by_first.first);
    EXPECT_EQ(again.second, by_first.second);
    EXPECT_NE(second.nutation_rad(later_tt + 1234.5).first, by_first.first);
}

TEST(Frames, EarthPoleIsTheThirdRowOfTheEarthFixedRotationToTheBit) {
    // earth_pole_gcrs skips the sidereal time, which turns the axes about the pole: the row is
    // earth_fixed_from_gcrs's whatever UT1 - UTC, computed or kept (20 instants, more than the 16
    // kept, then the first again).
    std::vector<double> times;
    for (int i = 0; i < 20; ++i) times.push_back(-979214400.0 + 3721.3 * i);
    for (int pass = 0; pass < 2; ++pass) {
        for (const double tt : times) {
            const Eigen::Vector3d pole = a::earth_pole_gcrs(tt);
            for (const double dut1 : {0.0, 0.4}) {
                const Eigen::Matrix3d m = a::earth_fixed_from_gcrs(tt, dut1);
                for (int k = 0; k < 3; ++k) EXPECT_EQ(pole[k], m(2, k)) << tt;
            }
        }
    }
    EXPECT_THROW((void)a::earth_pole_gcrs(std::nan("")), sh::Error);
}
