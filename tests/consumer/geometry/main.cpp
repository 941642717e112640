// The header-only geometry core alone: a sphere's near-horizon angle against its closed form.
#include <cmath>
#include <iostream>

#include <starhorizon/geometry.hpp>

int main() {
    namespace g = starhorizon::geometry;
    g::Sighting s;
    s.r_vehicle_km = Eigen::Vector3d(0.0, 0.0, 20000.0);
    s.u_star = Eigen::Vector3d(1.0, 0.0, -1.0).normalized();
    const double m = g::computed_observation_method1(g::Ellipsoid::sphere(6378.0), 0.0, 0.0, s).m_rad;
    const double expected = starhorizon::constants::pi / 4.0 - std::asin(6378.0 / 20000.0);
    std::cout << "geometry only: m = " << m << " rad, closed form " << expected << " rad\n";
    // Rounding of an angle of 0.46 rad: the tests' tol::closed_form.
    constexpr double closed_form_rad = 1e-12;
    return std::fabs(m - expected) < closed_form_rad ? 0 : 1;
}
