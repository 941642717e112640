// The geometry core against tests/data/geometry-vectors.json: reference values computed by an
// independent algorithm in 40-digit arithmetic (see tests/data/README.md). Tolerances as the data
// set's README gives them: 1e-12 relative for horizon points and m, 1e-9 relative for dm/dh.
#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::to_vector;

TEST(ReferenceVectors, ComputedObservationsBothMethods) {
    const auto data = sh::test::load_json("geometry-vectors.json");
    ASSERT_EQ(data.at("geometry").size(), 48U);
    double worst_point = 0, worst_m = 0, worst_partial = 0;
    int index = 0;
    for (const auto& c : data.at("geometry")) {
        SCOPED_TRACE(testing::Message() << "geometry case " << index++ << " (" << c.at("body") << ", method "
                                        << c.at("method") << ", " << c.at("horizon") << ")");
        const Eigen::Vector3d axes = to_vector(c.at("axes0_km"));
        const g::Ellipsoid reference(axes.x(), axes.y(), axes.z());
        g::Sighting s;
        s.r_vehicle_km = to_vector(c.at("r_vehicle_km"));
        s.v_vehicle_km_s = to_vector(c.at("v_vehicle_km_s"));
        s.u_star = to_vector(c.at("u_star"));
        s.horizon = c.at("horizon") == "N" ? g::Horizon::near : g::Horizon::far;
        const double h = c.at("h_km");
        const double bias = c.at("bias_rad");
        const g::ComputedObservation obs =
            c.at("method") == 1
                ? g::computed_observation_method1(reference, h, bias, s)
                : g::computed_observation_method2(reference, h, bias, s, to_vector(c.at("u_landmark")));
        const double d_point =
            sh::test::relative_difference(obs.r_horizon_km, to_vector(c.at("r_horizon_km")));
        const double d_m = sh::test::relative_difference(obs.m_rad, c.at("m_rad").get<double>());
        const double d_partial =
            sh::test::relative_difference(obs.dm_dh_rad_per_km, c.at("dm_dh_rad_per_km").get<double>());
        EXPECT_LE(d_point, sh::test::tol::reference_point);
        EXPECT_LE((obs.u_apparent_los - to_vector(c.at("u_apparent_los"))).norm(),
                  sh::test::tol::reference_point);
        EXPECT_LE(d_m, sh::test::tol::reference_point);
        EXPECT_LE(d_partial, sh::test::tol::reference_partial);
        worst_point = std::max(worst_point, d_point);
        worst_m = std::max(worst_m, d_m);
        worst_partial = std::max(worst_partial, d_partial);
    }
    std::cout << "worst relative difference: point " << worst_point << ", m " << worst_m << ", dm/dh "
              << worst_partial << "\n";
}

TEST(ReferenceVectors, OpticsAndImuChain) {
    const auto data = sh::test::load_json("geometry-vectors.json");
    ASSERT_EQ(data.at("optics").size(), 10U);
    const auto to_matrix = [](const nlohmann::json& j) {
        Eigen::Matrix3d m;
        for (int r = 0; r < 3; ++r) m.row(r) = to_vector(j.at(r)).transpose();
        return m;
    };
    int index = 0;
    for (const auto& c : data.at("optics")) {
        SCOPED_TRACE(testing::Message() << "optics case " << index++);
        const double eps = c.at("eps_rad");
        const Eigen::Matrix3d refsmmat = to_matrix(c.at("refsmmat"));  // v_sm = refsmmat * v_brcs
        const g::GimbalAngles gimbals{c.at("ig_rad"), c.at("mg_rad"), c.at("og_rad")};
        const g::SextantAngles sextant{c.at("sa_rad"), c.at("ta_rad")};
        EXPECT_NEAR(eps, sh::constants::optics_shaft_offset_note_rad, sh::test::tol::few_roundings);

        const Eigen::Matrix3d nb_from_sm = g::nb_from_sm(gimbals);
        EXPECT_LE((nb_from_sm - to_matrix(c.at("nb_from_sm"))).norm(), sh::test::tol::round_trip);
        const Eigen::Vector3d star_nb = g::star_los_nb(sextant, eps);
        const Eigen::Vector3d landmark_nb = g::landmark_los_nb(eps);
        EXPECT_LE((star_nb - to_vector(c.at("star_los_nb"))).norm(), sh::test::tol::round_trip);
        EXPECT_LE((landmark_nb - to_vector(c.at("landmark_los_nb"))).norm(), sh::test::tol::round_trip);

        // v_brcs = refsmmat' * nb_from_sm' * v_nb
        const Eigen::Matrix3d brcs_from_nb = refsmmat.transpose() * nb_from_sm.transpose();
        EXPECT_LE((brcs_from_nb * star_nb - to_vector(c.at("star_los_brcs"))).norm(),
                  sh::test::tol::round_trip);
        EXPECT_LE((brcs_from_nb * landmark_nb - to_vector(c.at("landmark_los_brcs"))).norm(),
                  sh::test::tol::round_trip);
        const Eigen::Vector3d normal_brcs =
            brcs_from_nb * g::measurement_plane_normal_nb(sextant.shaft_rad, eps);
        EXPECT_LE((normal_brcs - to_vector(c.at("plane_normal_brcs"))).norm(), sh::test::tol::round_trip);

        // The inverses recover the angles (CALCGA, CALCSXA).
        const g::GimbalAngles back = g::gimbal_angles(to_matrix(c.at("nb_from_sm")));
        EXPECT_LE(sh::test::angle_difference(back.inner_rad, gimbals.inner_rad), sh::test::tol::round_trip);
        EXPECT_LE(sh::test::angle_difference(back.middle_rad, gimbals.middle_rad), sh::test::tol::round_trip);
        EXPECT_LE(sh::test::angle_difference(back.outer_rad, gimbals.outer_rad), sh::test::tol::round_trip);
        const g::SextantAngles sxt = g::sextant_angles(to_vector(c.at("star_los_nb")), eps);
        EXPECT_LE(sh::test::angle_difference(sxt.shaft_rad, sextant.shaft_rad), sh::test::tol::round_trip);
        EXPECT_NEAR(sxt.trunnion_rad, sextant.trunnion_rad, sh::test::tol::round_trip);
    }
}
