#pragma once
// Shared test helpers: named tolerances, relative comparisons, fixed-seed random geometry.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/geometry.hpp"
#include "util/normal_random.hpp"  // src/: the simulator's portable normal deviates

namespace starhorizon::test {

/// Tolerances, named once (no magic epsilons in the tests).
namespace tol {
inline constexpr double limb_conditions = 1e-12;   // normalised method-1 conditions (docs/model.md §5)
inline constexpr double reference_point = 1e-12;   // reference horizon points and m, relative
inline constexpr double reference_partial = 1e-9;  // reference dm/dh, relative
inline constexpr double finite_difference = 1e-6;  // exact dm/dh against central differences
inline constexpr double round_trip = 1e-12;        // angles and matrices through a round trip
inline constexpr double closed_form = 1e-12;       // against an exact closed form, relative
inline constexpr double first_order = 1e-5;        // an effect against its first-order size, relative

// Rounding of O(1) values (unit vectors, their components, angles in rad, rotation matrices)
// against exact values or closed forms; double's unit roundoff u is 2^-53 = 1.1e-16.
inline constexpr double one_rounding = 1e-16;   // about u: a value one or two operations from exact
inline constexpr double few_roundings = 1e-15;  // under 10 u: a handful of operations
/// A 3 x 3 rotation built from sines and cosines (products of elementary rotations): its
/// orthonormality, determinant and rebuild from angles, about 10 u in each of nine elements.
inline constexpr double rotation_matrix = 1e-14;

/// One unit in the last place of a value quoted to `decimals` decimal places (0 to 15): half of
/// it for the quote's own rounding, half left for the value computed.
constexpr double last_decimal(int decimals) {
    constexpr double powers[] = {1.0,  1e-1, 1e-2,  1e-3,  1e-4,  1e-5,  1e-6,  1e-7,
                                 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15};
    return powers[decimals];
}
/// Half a unit in the last place: the rounding of a value quoted to `decimals` places, when the
/// value computed is exact to far more.
constexpr double half_last_decimal(int decimals) {
    return 0.5 * last_decimal(decimals);
}

/// Identities through P = N^-1 of a star-horizon normal matrix (trace P N = 2, det ratios,
/// P N = I): N's condition number (h in km against bT in mrad: 1e3 to 1e4 for the test
/// batches) times rounding is under 1e-12; a thousand of margin.
inline constexpr double normal_matrix_inverse = 1e-9;

/// Times in s (TT seconds from J2000, |t| < 1.3e9 s over 1960-2040, a resolution of 2.4e-7 s
/// there): a few units in the last place of the seconds the library keeps times in.
inline constexpr double time_s = 1e-6;
/// Bundled Hipparcos stars at B1970.0 against the Apollo 11 onboard catalog (rad): the 1969
/// vectors differ from Hipparcos mean places by up to 1.8 arcsec (shared data README).
inline constexpr double onboard_star_catalog_rad = 5.0 * constants::arcsec_to_rad;

// Ephemerides (docs/model.md §3). Against jplephem on the full DE440 file: the same Chebyshev records,
// so only rounding separates the two.
inline constexpr double ephemeris_position_km = 1e-6;    // 1 mm
inline constexpr double ephemeris_velocity_km_s = 1e-9;  // 1 micrometre/s
// Velocity against a central difference of positions, h = 60 s: truncation h^2/6 |r'''| is
// under 5e-9 km/s for the Moon about the Earth.
inline constexpr double ephemeris_central_difference_km_s = 1e-8;
// ERFA's analytical series against DE, at their documented worst case over 1950/1900-2100
// (eraMoon98 note 3: vs ELP/MPP02, RMS 6.1 km, worst 31.7 km and 172 mm/s; eraEpv00 note 4: vs
// DE405, worst heliocentric 11.2 km and 5.0 mm/s, barycentric 13.4 km and 4.9 mm/s), plus 10 %
// for the step from the theory each was fitted to (ELP/MPP02, DE405) to DE440.
inline constexpr double moon98_rms_km = 6.1 * 1.1;
inline constexpr double moon98_worst_km = 31.7 * 1.1;
inline constexpr double moon98_worst_km_s = 172e-6 * 1.1;
inline constexpr double epv00_heliocentric_km = 11.2 * 1.1;
inline constexpr double epv00_barycentric_km = 13.4 * 1.1;
inline constexpr double epv00_km_s = 5.0e-6 * 1.1;
}  // namespace tol

inline double relative_difference(double actual, double expected) {
    return std::fabs(actual - expected) / std::fmax(std::fabs(expected), 1e-300);
}

inline double relative_difference(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
    return (actual - expected).norm() / std::fmax(expected.norm(), 1e-300);
}

#define EXPECT_REL_NEAR(actual, expected, tolerance) \
    EXPECT_LE(::starhorizon::test::relative_difference((actual), (expected)), (tolerance))

inline Eigen::Vector3d to_vector(const nlohmann::json& j) {
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

inline nlohmann::json load_json(const std::string& name) {
    std::ifstream in(std::string(STARHORIZON_TEST_DATA_DIR) + "/" + name);
    if (!in) throw std::runtime_error("cannot open test data file " + name);
    return nlohmann::json::parse(in);
}

/// The angle between two directions (rad), well conditioned for small angles.
inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Runs f, which must throw starhorizon::Error with `code` and a message containing `fragment`.
template <typename F>
void expect_error(F&& f, ErrorCode code, const std::string& fragment) {
    try {
        f();
        ADD_FAILURE() << "no error thrown; expected " << to_string(code) << " with '" << fragment << "'";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), code) << e.what();
        EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
            << "message '" << e.what() << "' lacks '" << fragment << "'";
    }
}

/// A file's bytes.
inline std::string slurp(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

/// The names (file stems) of the files with this extension in a folder, sorted.
inline std::vector<std::string> stems(const std::filesystem::path& folder, const std::string& extension) {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
        if (entry.path().extension() == extension) names.push_back(entry.path().stem().string());
    }
    std::sort(names.begin(), names.end());
    return names;
}

/// The lines of a text.
inline std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

/// Two report lines match when their words match, numbers allowed to differ by one unit in
/// their last printed digit (compilers and optimisation levels round the 16th digit apart).
inline bool same_report_line(const std::string& a, const std::string& b) {
    std::istringstream wa(a), wb(b);
    std::string x, y;
    const std::regex number(R"(^-?\d+\.(\d+)$)");
    while (true) {
        const bool more_a = static_cast<bool>(wa >> x), more_b = static_cast<bool>(wb >> y);
        if (!more_a || !more_b) return more_a == more_b;
        if (x == y) continue;
        std::smatch mx, my;
        if (!std::regex_match(x, mx, number) || !std::regex_match(y, my, number) ||
            mx[1].length() != my[1].length()) {
            return false;
        }
        if (std::fabs(std::stod(x) - std::stod(y)) >
            1.01 * std::pow(10.0, -static_cast<double>(mx[1].length()))) {
            return false;
        }
    }
}

/// Differences of two JSON documents (the "version" key aside): strings, booleans and nulls
/// exactly, numbers to `relative` of the larger of the two and 1; each difference as "path:
/// what", into `out`.
inline void compare_json(const nlohmann::json& want, const nlohmann::json& got, const std::string& path,
                         double relative, std::vector<std::string>& out) {
    if (want.is_number() && got.is_number()) {
        const double a = want.get<double>(), b = got.get<double>();
        if (!(std::fabs(a - b) <= relative * std::fmax(1.0, std::fmax(std::fabs(a), std::fabs(b))))) {
            out.push_back(path + ": " + want.dump() + " became " + got.dump());
        }
        return;
    }
    if (want.type() != got.type() || want.size() != got.size()) {
        out.push_back(path + ": " + want.dump().substr(0, 80) + " became " + got.dump().substr(0, 80));
        return;
    }
    if (want.is_object()) {
        for (auto it = want.begin(); it != want.end(); ++it) {
            if (it.key() == "version") continue;
            if (!got.contains(it.key())) {
                out.push_back(path + "." + it.key() + ": missing");
                continue;
            }
            compare_json(it.value(), got.at(it.key()), path + "." + it.key(), relative, out);
        }
        return;
    }
    if (want.is_array()) {
        for (std::size_t i = 0; i < want.size(); ++i) {
            compare_json(want[i], got[i], path + "[" + std::to_string(i) + "]", relative, out);
        }
        return;
    }
    if (want != got) out.push_back(path + ": " + want.dump() + " became " + got.dump());
}

/// The bundled star catalog, read once for the whole test executable.
inline const astro::StarCatalog& bundled_catalog() {
    static const astro::StarCatalog catalog = astro::StarCatalog::bundled();
    return catalog;
}

/// The predictor's environment over the bundled ephemeris, the BRCS of B1969.0 (the Apollo 8-10
/// era's), made once for the whole test executable.
inline const astro::PredictorEnvironment& bundled_environment() {
    static const astro::PredictorEnvironment env = [] {
        astro::PredictorEnvironment e;
        e.ephemeris =
            std::make_shared<const astro::SolarSystemEphemeris>(astro::SolarSystemEphemeris::bundled());
        e.brcs_from_gcrs = astro::brcs_from_gcrs(1969.0);
        return e;
    }();
    return env;
}

/// Angles equal modulo 2 pi.
inline double angle_difference(double a, double b) {
    return std::fabs(std::remainder(a - b, 2.0 * constants::pi));
}

/// Fixed-seed random source for the tests, the same numbers on every platform:
/// std::normal_distribution and std::uniform_real_distribution leave their algorithms to the
/// standard library (libstdc++ and libc++ differ), so the normals come from the simulator's
/// portable generator (src/util/normal_random.hpp) and the uniforms from the 53 high bits of
/// std::mt19937_64, whose output the standard fixes. The two streams are seeded apart (the
/// normals' through std::seed_seq), so that a draw of one is not a function of the other's.
class Random {
public:
    explicit Random(std::uint64_t seed) : engine_(seed), normal_(seed, normal_stream) {}
    /// Uniform on [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * unit_uniform(); }
    /// Standard normal.
    double normal() { return normal_(); }
    /// Uniform on the unit sphere: three normals, drawn in this order (as the arguments of one
    /// call their order would be unspecified), normalised.
    Eigen::Vector3d unit_vector() {
        const double x = normal(), y = normal(), z = normal();
        return Eigen::Vector3d(x, y, z).normalized();
    }
    bool coin() { return unit_uniform() < 0.5; }

private:
    static constexpr std::uint64_t normal_stream = 1;
    double unit_uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    std::mt19937_64 engine_;
    detail::StandardNormal normal_;
};

/// Whether the star direction u is visible (not occulted) from Rv on the ellipsoid (docs/model.md §5).
inline bool star_visible(const geometry::Ellipsoid& body, const Eigen::Vector3d& rv,
                         const Eigen::Vector3d& u) {
    const double g = body.bilinear(rv, u);
    return !(g < 0.0 && g * g >= body.F(u) * (body.F(rv) - 1.0));
}

}  // namespace starhorizon::test
