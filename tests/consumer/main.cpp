// Links the installed library and uses it: the near-horizon angle of a sphere must equal its
// closed form, alpha - asin(r / |Rv|); the bundled data must be found in the installed tree (the
// test moves it first: the path printed must be under the moved prefix).
#include <cmath>
#include <iostream>

#include <starhorizon/astro/data_files.hpp>
#include <starhorizon/starhorizon.hpp>
#include <starhorizon/version.hpp>

int main() {
    namespace g = starhorizon::geometry;
    const auto sphere = g::Ellipsoid::sphere(1738.09);
    g::Sighting s;
    s.r_vehicle_km = Eigen::Vector3d(0.0, 0.0, 10000.0);
    s.v_vehicle_km_s = Eigen::Vector3d::Zero();
    s.u_star = Eigen::Vector3d(1.0, 0.0, -1.0).normalized();  // 45 deg from nadir
    const auto obs = g::computed_observation_method1(sphere, 0.0, 0.0, s);
    const double expected = starhorizon::constants::pi / 4.0 - std::asin(1738.09 / 10000.0);
    std::cout << "starhorizon " << starhorizon::version() << " (" << STARHORIZON_VERSION
              << "): m = " << obs.m_rad << " rad, closed form " << expected << " rad\n";
    std::cout << "ephemeris: " << starhorizon::astro::data_file("ephemeris/de440-1960-2040.bsp") << "\n";
    // Rounding of an angle of 0.6 rad: the tests' tol::closed_form.
    constexpr double closed_form_rad = 1e-12;
    return std::fabs(obs.m_rad - expected) < closed_form_rad ? 0 : 1;
}
