#pragma once
/// @file ephemeris.hpp
/// Sun, Earth and Moon from a JPL Development Ephemeris in SPK format (docs/model.md §3).
///
/// Positions in km, velocities in km/s, ICRF axes (the DE files' frame J2000 = ICRF), at
/// TDB = TT seconds since J2000.0 (TDB - TT < 1.7 ms is neglected, docs/model.md §3).
/// Objects are immutable once built and safe to share between threads.
/// @see share/doc/starhorizon/model.md §3

#include <array>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "starhorizon/astro/frames.hpp"

namespace starhorizon::astro {

/// Position and velocity.
struct StateVector {
    Eigen::Vector3d r_km = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_km_s = Eigen::Vector3d::Zero();
};

/// A state vector as one 6-vector (r, v) (km, km/s), and a 6 x 6 matrix over it (a covariance in
/// km^2, km^2/s, km^2/s^2; a state transition matrix).
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
inline Vector6 stacked(const StateVector& s) {
    Vector6 x;
    x << s.r_km, s.v_km_s;
    return x;
}

/// Bodies of the solar-system ephemeris (NAIF ids in brackets).
enum class SolarBody {
    solar_system_barycenter,  // [0]
    sun,                      // [10]
    earth_moon_barycenter,    // [3]
    earth,                    // [399]
    moon,                     // [301]
};

/// The ephemeris body of a horizon (or central) body.
SolarBody solar_body(Body body);

class SpkFile;
class SpkTrajectory;

/// The solar-system ephemeris the predictor and the measurement model read.
class SolarSystemEphemeris {
public:
    /// Opens an SPK file (DE4xx or an excerpt) that has type-2 segments for the Sun [10] and the
    /// Earth-Moon barycentre [3] relative to the solar-system barycentre, and the Earth [399] and
    /// the Moon [301] relative to the Earth-Moon barycentre.
    /// @throws Error(io) when the file cannot be read; Error(bad_input) when it is not a valid
    ///     DAF/SPK file, is truncated, or lacks one of those segments.
    explicit SolarSystemEphemeris(const std::string& spk_path);

    /// The bundled excerpt in data/: data_file("ephemeris/de440-1960-2040.bsp"), DE440 from
    /// 1960-01-01 to 2041-01-01 TDB (see data/README.md and the .provenance file beside it).
    static SolarSystemEphemeris bundled();

    /// First and last instant (TT s since J2000.0) covered by all four segments.
    [[nodiscard]] double start_tt_s() const;
    [[nodiscard]] double end_tt_s() const;

    /// State of `target` relative to `center`, ICRF axes.
    /// @throws Error(bad_input) when tt_s is outside the coverage (the message gives the time and
    ///     the coverage as UTC dates).
    [[nodiscard]] StateVector state(SolarBody target, SolarBody center, double tt_s) const;

    /// Position only (km, ICRF): the force model's hot path.
    [[nodiscard]] Eigen::Vector3d position(SolarBody target, SolarBody center, double tt_s) const;

    /// position(first, center, tt_s) and position(second, center, tt_s), each the same to the bit,
    /// the segments they share evaluated once (the Sun and the Moon from the Earth share the
    /// Earth's: four Chebyshev series instead of five). @throws as position.
    [[nodiscard]] std::pair<Eigen::Vector3d, Eigen::Vector3d> positions(SolarBody first, SolarBody second,
                                                                        SolarBody center, double tt_s) const;

    /// positions(first, second, center, ·) prepared once: which segments to evaluate and how to
    /// sum them (two_targets), for a caller that asks for the same three bodies at many times
    /// (the force model).
    class TwoTargets;
    [[nodiscard]] TwoTargets two_targets(SolarBody first, SolarBody second, SolarBody center) const;
    /// positions(first, second, center, tt_s) of the bodies q was prepared for, to the bit.
    [[nodiscard]] std::pair<Eigen::Vector3d, Eigen::Vector3d> positions(const TwoTargets& q,
                                                                        double tt_s) const;

    /// Checks now every record of the four segments that covers any of [start_tt_s, end_tt_s]
    /// (the SPK reader otherwise checks a record on its first use), so that a corrupted record
    /// a run will need is found before the run starts.
    /// @throws Error(bad_input) naming the segment and the record.
    void check_records(double start_tt_s, double end_tt_s) const;

    /// Path of the SPK file and a one-line description (segments, coverage) for reports.
    [[nodiscard]] const std::string& path() const;
    [[nodiscard]] std::string describe() const;

    /// The links (SPK segments) that make one body relative to another, in the order they are
    /// summed: each a node of the tree (a SolarBody's index, its segment to its parent), added
    /// (the target's side) or subtracted (the center's). At most three for the five bodies.
    struct ChainLink {
        std::size_t node = 0;
        bool add = true;
    };
    struct Chain {
        std::array<ChainLink, 4> links{};
        std::size_t size = 0;
    };

    class TwoTargets {
    public:
        TwoTargets() = default;

    private:
        friend class SolarSystemEphemeris;
        Chain first, second;
        std::array<std::size_t, 4> needed{};  // the links the two chains hold, each once
        std::size_t count = 0;
    };

private:
    static constexpr const char* bundled_file_name = "ephemeris/de440-1960-2040.bsp";
    static constexpr std::size_t body_count = 5;

    /// @throws Error(bad_input) unless start_tt_s() <= tt_s <= end_tt_s() (NaN included).
    void require_covered(double tt_s) const;
    [[noreturn]] void not_covered(double tt_s) const;
    static Chain chain_of(int target, int center);
    /// @throws Error(invalid_argument) for a value that is not a SolarBody.
    [[nodiscard]] const Chain& chain_between(SolarBody target, SolarBody center) const;

    std::shared_ptr<const SpkFile> spk_;
    std::string path_;
    // Each body's segment chain to its parent in the tree SSB <- {Sun, EMB}, EMB <- {Earth, Moon},
    // indexed by SolarBody (nullptr for the SSB); they point into *spk_, which is shared and
    // immutable, so copies of this object stay valid.
    std::array<const SpkTrajectory*, body_count> links_{};
    std::array<std::array<Chain, body_count>, body_count> chains_{};  // [target][center]
    double start_tt_s_ = 0.0;
    double end_tt_s_ = 0.0;
};

}  // namespace starhorizon::astro
