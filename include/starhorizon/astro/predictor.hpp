#pragma once
/// @file predictor.hpp
/// The predictor (docs/model.md §4): propagates the CSM state vector from its epoch across a batch and
/// holds the result as an ephemeris that gives the CSM's position and velocity relative to the
/// horizon body at any time of the span, in BRCS and in body-fixed axes.
///
/// Integration: Boost.Odeint's Bulirsch-Stoer stepper with dense output (Hairer & Wanner's ODEX
/// scheme: adaptive step and order, up to order 16), the dense output's own error controlled too.
/// Every accepted step's dense output is stored as Chebyshev series (position and velocity), so
/// the ephemeris is a plain value: copyable, thread-safe to read, and exact to the integration's
/// tolerance at any time in the span.
/// @see share/doc/starhorizon/model.md §4

#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/force_model.hpp"
#include "starhorizon/astro/frames.hpp"

namespace starhorizon::astro {

/// A CSM state vector: position and velocity relative to its central body, BRCS axes.
struct CsmVector {
    double epoch_tt_s = 0.0;  ///< TT seconds since J2000.0
    Body central_body = Body::earth;
    StateVector brcs;  ///< km, km/s, relative to the central body, BRCS
};

/// Integration and force-model settings.
struct PredictorSettings {
    ForceModelOptions forces;
    /// Bulirsch-Stoer error tolerances: a step is accepted when every component's error is
    /// below absolute + relative * |component| (km for position, km/s for velocity).
    double relative_tolerance = 1e-13;
    double absolute_tolerance = 1e-12;
    /// Chebyshev points per accepted step in the stored dense output.
    int chebyshev_points = 16;
    /// Also integrate the variational equations, dPhi/dt = [[0, I], [G, 0]] Phi with G the force
    /// model's gravity gradient, with the trajectory (one 42-component system, under the same
    /// tolerances), for CsmEphemeris::state_transition. Off: the trajectory alone (its 6
    /// components, step sequence and results as without this setting's existence).
    bool state_transition = false;
};

class TrajectoryFile;  // trajectory_file.hpp

/// Everything the predictor reads besides the vector: the solar-system ephemeris (may be null
/// when no third body is included and only the central body is asked for), the batch's BRCS, and
/// UT1 - UTC for the Earth's body-fixed axes; and a trajectory file when the CSM's states come
/// from one (the TRAJECTORY card; null: from the predictor).
struct PredictorEnvironment {
    std::shared_ptr<const SolarSystemEphemeris> ephemeris;
    Eigen::Matrix3d brcs_from_gcrs = Eigen::Matrix3d::Identity();
    double dut1_s = 0.0;
    std::shared_ptr<const TrajectoryFile> trajectory;
};

/// A CSM trajectory over a span: the CSM relative to its central body in BRCS, and from it the
/// CSM relative to either body, in BRCS and in body-fixed axes. The predictor's CsmEphemeris is
/// one; a trajectory read from a file (file_trajectory.hpp) is another.
class CsmTrajectory {
public:
    virtual ~CsmTrajectory() = default;

    [[nodiscard]] double start_tt_s() const { return start_tt_s_; }
    [[nodiscard]] double end_tt_s() const { return end_tt_s_; }
    [[nodiscard]] Body central_body() const { return central_body_; }
    [[nodiscard]] const PredictorEnvironment& environment() const { return env_; }

    /// CSM relative to its central body, BRCS (km, km/s).
    /// @throws Error(invalid_argument) when tt_s is outside [start_tt_s(), end_tt_s()].
    [[nodiscard]] virtual StateVector central_state_brcs(double tt_s) const = 0;

    /// Phi(t, t0) = d(r, v)(t) / d(r, v)(t0) (km, km/s; relative to the central body, BRCS), t0
    /// the epoch of the vector the trajectory is of.
    /// @throws Error(invalid_argument) when the trajectory has none, or tt_s is outside the span.
    [[nodiscard]] virtual Eigen::Matrix<double, 6, 6> state_transition(double tt_s) const = 0;

    /// CSM relative to `body` (which may differ from the central body), BRCS (km, km/s):
    /// r = r_central - r_body(central), v likewise (the body's ephemeris rotated into BRCS).
    [[nodiscard]] StateVector state_brcs(Body body, double tt_s) const;

    /// CSM relative to `body`, body-fixed axes: r_bf = theta(t) r_brcs, v_bf = theta(t) v_brcs.
    /// v_bf is the inertial velocity relative to the body rotated into body-fixed axes, as the
    /// aberration of the measurement model needs it (docs/model.md §5), not the velocity in the rotating
    /// frame.
    [[nodiscard]] StateVector state_body_fixed(Body body, double tt_s) const;

    /// theta(t): BRCS -> body-fixed for `body` at tt_s (with the environment's UT1 - UTC):
    ///     v_bf = theta * v_brcs, theta = body_fixed_from_gcrs * brcs_from_gcrs'.
    /// The Earth's from an EarthOrientation shared by the copies of this trajectory (its nutation
    /// interpolated: eraPnm06a and eraGst06a to rounding, frames.hpp), the Moon's as
    /// moon_fixed_from_gcrs.
    [[nodiscard]] Eigen::Matrix3d body_fixed_from_brcs(Body body, double tt_s) const;

protected:
    CsmTrajectory(Body central_body, const PredictorEnvironment& env);
    CsmTrajectory(const CsmTrajectory&) = default;
    CsmTrajectory(CsmTrajectory&&) noexcept = default;
    CsmTrajectory& operator=(const CsmTrajectory&) = default;
    CsmTrajectory& operator=(CsmTrajectory&&) noexcept = default;
    /// The span the trajectory covers (the derived class's constructor sets it).
    void set_span(double start_tt_s, double end_tt_s) {
        start_tt_s_ = start_tt_s;
        end_tt_s_ = end_tt_s;
    }

private:
    Body central_body_ = Body::earth;
    PredictorEnvironment env_;
    std::shared_ptr<const EarthOrientation> earth_orientation_;
    double start_tt_s_ = 0.0, end_tt_s_ = 0.0;
};

/// The CSM ephemeris across a span, predicted from a vector.
class CsmEphemeris final : public CsmTrajectory {
public:
    /// Propagates `vector` to cover [start_tt_s, end_tt_s] (the span is widened to include the
    /// epoch; times may lie before or after it).
    /// The central body's pole (Earth: true pole of date; Moon: IAU 2009 pole) is taken at the
    /// span's midpoint and held fixed: over 30 h it moves by < 0.1" (Earth) and < 0.01 deg (Moon).
    /// @throws Error(invalid_argument) for non-finite input, a vector inside its body, or a span
    ///     outside the solar-system ephemeris; Error(not_converged) if the integrator fails.
    CsmEphemeris(const CsmVector& vector, double start_tt_s, double end_tt_s, const PredictorEnvironment& env,
                 const PredictorSettings& settings = {});

    [[nodiscard]] const CsmVector& vector() const { return vector_; }
    /// Integrator steps taken (both directions) and right-hand-side evaluations.
    [[nodiscard]] int steps() const { return static_cast<int>(segments_.size()); }
    [[nodiscard]] long evaluations() const { return evaluations_; }

    [[nodiscard]] StateVector central_state_brcs(double tt_s) const override;

    /// Phi(t, t0) from the variational equations.
    /// @throws Error(invalid_argument) when the ephemeris was made without
    ///     PredictorSettings::state_transition, or tt_s is outside the span.
    [[nodiscard]] Eigen::Matrix<double, 6, 6> state_transition(double tt_s) const override;

private:
    struct Segment {
        double t0_s, t1_s;           ///< span, s from the epoch, t0 < t1
        std::vector<double> coeffs;  ///< n coefficients per component, components_ interleaved
    };
    CsmVector vector_;
    PredictorSettings settings_;
    std::vector<Segment> segments_;  ///< sorted by t0_s
    std::size_t components_ = 6;     ///< 6: r, v; 42: and Phi, row by row
    long evaluations_ = 0;

    template <std::size_t D>
    void integrate(const ForceModel& forces, double to_s);
    /// The segment that holds t (s from the epoch) and its Chebyshev argument in [-1, 1].
    [[nodiscard]] std::pair<const Segment*, double> segment_at(double tt_s) const;
};

/// The ephemerides of a CSM vector perturbed by +/- a step on each of its six components, for
/// finite-difference sensitivities to the vector (the consider covariance): central differences,
/// steps 10 m and 1 cm/s by default (the truncation error is O(step^2), about 1e-8 relative on
/// a translunar arc, and the predictor's own noise, 1e-13 relative, is far below the step).
class PerturbedEphemerides {
public:
    PerturbedEphemerides(const CsmVector& vector, double start_tt_s, double end_tt_s,
                         const PredictorEnvironment& env, const PredictorSettings& settings = {},
                         double position_step_km = 1e-2, double velocity_step_km_s = 1e-5);
    /// The ephemeris of the vector with component i (0-2 position, 3-5 velocity) moved by
    /// sign * step(i), sign +1 or -1.
    [[nodiscard]] const CsmEphemeris& perturbed(int i, int sign) const;
    [[nodiscard]] double step(int i) const { return i < 3 ? position_step_km_ : velocity_step_km_s_; }
    /// Phi(t, t0) = d(r, v)(t) / d(r, v)(t0), relative to the central body, BRCS (km, km/s).
    [[nodiscard]] Eigen::Matrix<double, 6, 6> state_transition(double tt_s) const;

private:
    double position_step_km_, velocity_step_km_s_;
    std::vector<CsmEphemeris> plus_, minus_;
};

/// The central body's pole in BRCS at tt_s (unit): Earth's true pole of date, the Moon's IAU 2009
/// pole.
Eigen::Vector3d body_pole_brcs(Body body, const Eigen::Matrix3d& brcs_from_gcrs, double tt_s);

}  // namespace starhorizon::astro
