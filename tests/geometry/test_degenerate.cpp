// Named degenerate and bad inputs: each gives a typed Error with a clear message, never a NaN.
#include <limits>

#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;

namespace {

const g::Ellipsoid fischer(6378.166, 6378.166, 6356.784);

g::Sighting good_sighting() {
    g::Sighting s;
    s.r_vehicle_km = Eigen::Vector3d(30000.0, 10000.0, 5000.0);
    s.v_vehicle_km_s = Eigen::Vector3d(1.0, -2.0, 0.5);
    s.u_star = Eigen::Vector3d(-0.5, 0.8, 0.3).normalized();
    s.horizon = g::Horizon::near;
    return s;
}

using sh::test::expect_error;

}  // namespace

TEST(Degenerate, GoodSightingWorks) {
    const auto obs = g::computed_observation_method1(fischer, 24.0, 0.0, good_sighting());
    EXPECT_TRUE(std::isfinite(obs.m_rad));
}

TEST(Degenerate, VehicleOnOrInsideTheEllipsoid) {
    for (const Eigen::Vector3d& rv :
         {Eigen::Vector3d(6402.166, 0, 0), Eigen::Vector3d(0, 0, 6000.0), Eigen::Vector3d(0, 0, 0)}) {
        g::Sighting s = good_sighting();
        s.r_vehicle_km = rv;
        expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                     sh::ErrorCode::vehicle_inside_body, "inside the horizon ellipsoid");
        expect_error([&] { (void)g::computed_observation_method2(fischer, 24.0, 0.0, s, s.u_star); },
                     sh::ErrorCode::vehicle_inside_body, "inside the horizon ellipsoid");
    }
}

TEST(Degenerate, StarAlongTheRadiusVector) {
    g::Sighting s = good_sighting();
    s.u_star = s.r_vehicle_km.normalized();  // zenith
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::star_along_radius, "parallel to the vehicle radius vector");
    s.u_star = -s.r_vehicle_km.normalized();  // nadir: also occulted, but the plane is undefined first
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::star_along_radius, "parallel");
    g::Sighting s2 = good_sighting();
    expect_error([&] { (void)g::computed_observation_method2(fischer, 24.0, 0.0, s2, s2.r_vehicle_km); },
                 sh::ErrorCode::star_along_radius, "landmark line of sight");
}

TEST(Degenerate, OccultedStar) {
    g::Sighting s = good_sighting();
    // 2 deg off nadir from 30,000 km: well inside the ~12 deg Earth disc.
    const Eigen::Vector3d nadir = -s.r_vehicle_km.normalized();
    s.u_star = (nadir + 0.035 * nadir.unitOrthogonal()).normalized();
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::star_occulted, "occulted");
    expect_error([&] { (void)g::computed_observation_method2(fischer, 24.0, 0.0, s, nadir); },
                 sh::ErrorCode::star_occulted, "occulted");
}

TEST(Degenerate, NonFiniteInputs) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    g::Sighting s = good_sighting();
    s.r_vehicle_km.y() = nan;
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::non_finite_input, "vehicle position");
    s = good_sighting();
    s.v_vehicle_km_s.x() = inf;
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::non_finite_input, "vehicle velocity");
    s = good_sighting();
    s.u_star.z() = nan;
    expect_error([&] { (void)g::computed_observation_method2(fischer, 24.0, 0.0, s, s.u_star); },
                 sh::ErrorCode::non_finite_input, "star direction");
    expect_error([&] { (void)g::computed_observation_method1(fischer, nan, 0.0, good_sighting()); },
                 sh::ErrorCode::non_finite_input, "horizon altitude");
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, inf, good_sighting()); },
                 sh::ErrorCode::non_finite_input, "trunnion bias");
    s = good_sighting();
    s.u_star.setZero();
    expect_error([&] { (void)g::computed_observation_method1(fischer, 24.0, 0.0, s); },
                 sh::ErrorCode::invalid_argument, "non-zero direction");
}

TEST(Degenerate, NewtonNotConvergingIsAResultThenATypedError) {
    const g::Ellipsoid triaxial(7653.6, 7015.8, 6378.0);
    g::Sighting s = good_sighting();
    g::NewtonSettings one_step;
    one_step.max_iterations = 1;
    const g::HorizonPoint p =
        g::solve_horizon_method1(triaxial.augmented(24.0), s.r_vehicle_km, s.u_star, s.horizon, one_step);
    EXPECT_FALSE(p.converged());
    EXPECT_EQ(p.status, g::SolveStatus::iteration_limit);
    EXPECT_EQ(p.iterations, 1);
    EXPECT_TRUE(p.r_km.allFinite());
    expect_error([&] { (void)g::computed_observation_method1(triaxial, 24.0, 0.0, s, one_step); },
                 sh::ErrorCode::not_converged, "did not converge after 1 steps: iteration limit");
}

TEST(Degenerate, StarOnTheHorizonLineOfSight) {
    // m' = 0: the star sits on the apparent horizon line of sight itself, where dm/dh has no
    // direction. The velocity along the limb normal tilts that line off the body, so the star is
    // not occulted.
    g::Sighting s = good_sighting();
    const auto obs = g::computed_observation_method1(fischer, 24.0, 0.0, s);
    const Eigen::Vector3d u_landmark = (obs.r_horizon_km - s.r_vehicle_km).normalized();
    s.v_vehicle_km_s = 5.0 * fischer.augmented(24.0).N(obs.r_horizon_km).normalized();
    s.u_star = g::apparent_horizon_los(obs.r_horizon_km - s.r_vehicle_km, s.v_vehicle_km_s);
    expect_error([&] { (void)g::computed_observation_method2(fischer, 24.0, 0.0, s, u_landmark); },
                 sh::ErrorCode::degenerate_geometry, "on the horizon line of sight");
}

TEST(Degenerate, TrunnionOutsideItsRange) {
    for (const double ta_deg : {-0.1, 90.0, 120.0}) {
        expect_error(
            [&] {
                (void)g::star_los_nb({0.0, ta_deg * sh::constants::deg_to_rad});
            },
            sh::ErrorCode::trunnion_out_of_range, "outside [0, 90) deg");
    }
    // A direction behind the sextant needs TA > 90 deg.
    expect_error([&] { (void)g::sextant_angles(-g::landmark_los_nb()); },
                 sh::ErrorCode::trunnion_out_of_range, "outside [0, 90) deg");
}

TEST(Degenerate, GimbalLock) {
    expect_error(
        [&] {
            (void)g::gimbal_angles(g::nb_from_sm({0.3, sh::constants::pi / 2.0, 1.1}));
        },
        sh::ErrorCode::gimbal_lock, "gimbal lock");
    EXPECT_TRUE(g::near_gimbal_lock({0.0, 61.0 * sh::constants::deg_to_rad, 0.0}));
    EXPECT_FALSE(g::near_gimbal_lock({0.0, 59.0 * sh::constants::deg_to_rad, 0.0}));
}
