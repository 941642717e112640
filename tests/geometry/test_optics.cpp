// Sextant and IMU chain: closed forms and fixed-seed random round trips.
#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;
namespace tol = sh::test::tol;

namespace {
// TA through sines and cosines, a cross product and atan2: about ten roundings of 1.1e-16, and a
// factor of ten.
constexpr double trunnion_from_lines_rad = 1e-14;
// The star line's cross product with the landmark line, normalised, is the plane normal to the
// rounding of the cross product over its length sin TA: 1.1e-16 / 1e-3 at the smallest TA drawn.
constexpr double plane_normal = 1e-13;
// The shaft angle is the star line's azimuth about the landmark line: its rounding over sin TA,
// 1.1e-16 / 1e-4 = 1e-12 at the smallest TA drawn, with a factor of ten.
constexpr double shaft_round_trip_rad = 1e-11;
constexpr double microrad = 1e-6;
}  // namespace

TEST(Optics, TrunnionZeroIsTheLandmarkLine) {
    const double eps = sh::constants::optics_shaft_offset_note_rad;
    const Eigen::Vector3d expected(std::sin(eps), 0.0, std::cos(eps));
    for (const double sa : {0.0, 1.0, 4.0}) {
        EXPECT_LE((g::star_los_nb({sa, 0.0}) - expected).norm(), tol::few_roundings);
    }
    EXPECT_LE((g::landmark_los_nb() - expected).norm(), tol::few_roundings);
    // The note's eps and the flight program's are 1.7 microrad apart.
    EXPECT_NEAR(sh::constants::optics_shaft_offset_note_rad - sh::constants::optics_shaft_offset_flight_rad,
                1.7 * microrad, tol::half_last_decimal(1) * microrad);
}

TEST(Optics, TrunnionIsTheAngleBetweenTheLinesAndThePlaneNormalIsTheirCross) {
    Random rng(5);
    for (int i = 0; i < 1000; ++i) {
        const g::SextantAngles a{rng.uniform(-10.0, 10.0), rng.uniform(1e-3, 1.57)};
        const Eigen::Vector3d s = g::star_los_nb(a);
        const Eigen::Vector3d l = g::landmark_los_nb();
        EXPECT_NEAR(std::atan2(s.cross(l).norm(), s.dot(l)), a.trunnion_rad, trunnion_from_lines_rad);
        EXPECT_LE((g::measurement_plane_normal_nb(a.shaft_rad) - s.cross(l).normalized()).norm(),
                  plane_normal);
        EXPECT_NEAR(s.norm(), 1.0, tol::few_roundings);
    }
}

TEST(Optics, GimbalMatrixIsARotationAndRoundTrips) {
    Random rng(6);
    const double max_mg = sh::constants::middle_gimbal_alarm_rad;
    for (int i = 0; i < 5000; ++i) {
        const g::GimbalAngles in{rng.uniform(0.0, 2 * sh::constants::pi), rng.uniform(-max_mg, max_mg),
                                 rng.uniform(-sh::constants::pi, 3 * sh::constants::pi)};
        const Eigen::Matrix3d m = g::nb_from_sm(in);
        EXPECT_LE((m * m.transpose() - Eigen::Matrix3d::Identity()).norm(), tol::rotation_matrix);
        EXPECT_NEAR(m.determinant(), 1.0, tol::rotation_matrix);
        const g::GimbalAngles out = g::gimbal_angles(m);
        EXPECT_LE(sh::test::angle_difference(out.inner_rad, in.inner_rad), tol::round_trip);
        EXPECT_LE(sh::test::angle_difference(out.middle_rad, in.middle_rad), tol::round_trip);
        EXPECT_LE(sh::test::angle_difference(out.outer_rad, in.outer_rad), tol::round_trip);
        EXPECT_GE(out.inner_rad, 0.0);
        EXPECT_LT(out.outer_rad, 2 * sh::constants::pi);
        // and matrix -> angles -> matrix
        EXPECT_LE((g::nb_from_sm(out) - m).norm(), tol::rotation_matrix);
    }
}

TEST(Optics, GimbalFactorsByHand) {
    // One gimbal at a time: inner about Y, middle about Z, outer about X (docs/model.md §5).
    const double t = 0.3;
    const Eigen::Vector3d x_sm = Eigen::Vector3d::UnitX();
    EXPECT_LE((g::nb_from_sm({t, 0, 0}) * x_sm - Eigen::Vector3d(std::cos(t), 0, std::sin(t))).norm(),
              tol::few_roundings);
    EXPECT_LE((g::nb_from_sm({0, t, 0}) * x_sm - Eigen::Vector3d(std::cos(t), -std::sin(t), 0)).norm(),
              tol::few_roundings);
    const Eigen::Vector3d y_sm = Eigen::Vector3d::UnitY();
    EXPECT_LE((g::nb_from_sm({0, 0, t}) * y_sm - Eigen::Vector3d(0, std::cos(t), -std::sin(t))).norm(),
              tol::few_roundings);
}

TEST(Optics, SextantAnglesRoundTrip) {
    Random rng(8);
    for (int i = 0; i < 5000; ++i) {
        const g::SextantAngles in{rng.uniform(0.0, 2 * sh::constants::pi), rng.uniform(1e-4, 1.5707)};
        const g::SextantAngles out = g::sextant_angles(g::star_los_nb(in));
        EXPECT_LE(sh::test::angle_difference(out.shaft_rad, in.shaft_rad), shaft_round_trip_rad);
        EXPECT_NEAR(out.trunnion_rad, in.trunnion_rad, tol::round_trip);
    }
    // At TA = 0 the shaft angle is undefined; the flight program sets 270 deg.
    const g::SextantAngles zero = g::sextant_angles(g::landmark_los_nb());
    EXPECT_NEAR(zero.trunnion_rad, 0.0, tol::few_roundings);
    EXPECT_NEAR(zero.shaft_rad, 270.0 * sh::constants::deg_to_rad, tol::few_roundings);
}

TEST(Optics, MeasurementDiagnosticsSigns) {
    // A star exactly in the measurement plane has SFOV = 0; tilted toward +un it is positive.
    const Eigen::Vector3d rv(0, 0, 20000.0);
    const Eigen::Vector3d u = Eigen::Vector3d(1, 0, -1).normalized();
    const Eigen::Vector3d vertical_normal = rv.cross(u).normalized();  // -y
    EXPECT_NEAR(g::star_fov_error_rad(u, vertical_normal), 0.0, tol::one_rounding);
    EXPECT_NEAR(g::normal_rotation_error_rad(u, rv, vertical_normal), 0.0, tol::one_rounding);
    // Rotate the plane normal right-handedly about the star by 0.01 rad: NROT = +0.01.
    const Eigen::Vector3d turned = Eigen::AngleAxisd(0.01, u) * vertical_normal;
    EXPECT_NEAR(g::normal_rotation_error_rad(u, rv, turned), 0.01, tol::few_roundings);
    EXPECT_NEAR(g::star_fov_error_rad(u, turned), 0.0, tol::one_rounding);
    // Move the star 0.002 rad toward +un: SFOV = +0.002.
    const Eigen::Vector3d star_up = Eigen::AngleAxisd(0.002, u.cross(turned).normalized()) * u;
    EXPECT_NEAR(g::star_fov_error_rad(star_up, turned), 0.002, tol::few_roundings);
}
