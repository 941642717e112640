#pragma once
/// @file star_horizon_model.hpp
/// The star-horizon measurement model (docs/model.md §5): the state x = [h (km), bT (mrad)], each
/// mark's measured trunnion angle against m = bT + angle(Uc, U) of method 1 (the horizon point
/// from the limb conditions) or method 2 (in the plane of Rv and the landmark line), in mrad,
/// with the partials [dm/dh (mrad/km), dm/dbT = 1]. One implementation of MeasurementModel,
/// over the geometry core.
/// @see share/doc/starhorizon/model.md §5

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/estimation/measurement_model.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/geometry/observation.hpp"

namespace starhorizon::estimation {

/// Estimation method: 1 = trunnion only (the horizon point from the limb conditions), 2 =
/// sextant line of sight (the horizon point in the plane of Rv and the landmark line U').
enum class Method { trunnion = 1, line_of_sight = 2 };

/// One mark as the model sees it: body-fixed geometry at its time and the measurement.
struct MarkInput {
    geometry::Sighting sighting;  ///< Rv, V, apparent star U, near/far (body-fixed)
    /// Method 2's landmark line of sight U' (body-fixed, unit, geometric); required by method 2.
    std::optional<Eigen::Vector3d> u_landmark;
    double measured_rad = 0.0;  ///< Tr, the measured trunnion angle (rad)
    double weight_k = 1.0;      ///< K_j >= 0; K = 0: carried and printed, not used
};

/// Method 1's computed observations of a set of sightings at one altitude h, bias 0: what every
/// run of a Monte Carlo evaluates first (its a priori h) on the same nominal geometry, computed
/// once and shared (StarHorizonModel::share_observations). Each entry is the observation or the
/// error the geometry core threw for it.
struct ObservationsAtAltitude {
    double h_km = 0.0;
    std::vector<geometry::ComputedObservation> observations;  ///< in mark order, bias 0
    std::vector<std::optional<Error>> errors;                 ///< set where the mark was rejected
};

class StarHorizonModel final : public MeasurementModel<2> {
public:
    /// @param[in] reference  the horizon body's reference ellipsoid (a0, b0, c0)
    /// @throws Error(invalid_argument) for a non-finite measured angle, a negative or non-finite
    ///     K, or method 2 with a mark that lacks its landmark line of sight.
    StarHorizonModel(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks, Method method,
                     const geometry::NewtonSettings& newton = {});
    /// The same over marks shared with other models (the methods of one batch).
    StarHorizonModel(const geometry::Ellipsoid& reference,
                     std::shared_ptr<const std::vector<MarkInput>> marks, Method method,
                     const geometry::NewtonSettings& newton = {});

    [[nodiscard]] std::vector<Parameter> parameters() const override;
    [[nodiscard]] std::size_t size() const override { return marks_->size(); }
    [[nodiscard]] double weight_scale(std::size_t j) const override { return (*marks_)[j].weight_k; }
    [[nodiscard]] std::string measurement_name() const override { return "mark"; }
    [[nodiscard]] std::string measurement_unit() const override { return "mrad"; }

    /// computed = m (mrad), residual = Tr - m (mrad), partials = [dm/dh (mrad/km), 1].
    /// @throws Error as the geometry core (star occulted, vehicle inside the horizon, ...), or
    ///     degenerate_geometry when dm/dh = 0 (no effective height).
    void evaluate(const Vector<2>& x, std::size_t j, Evaluation<2>& out) const override;

    /// Mark j's whole computed observation at x = [h km, bT mrad] (the horizon point with it).
    [[nodiscard]] geometry::ComputedObservation observation(const Vector<2>& x, std::size_t j) const;

    /// Method 1 over these marks' sightings at `shared->h_km`: an evaluation at exactly that h
    /// takes the observation from `shared` (adding the bias as the geometry core does, so the
    /// result is the same to the bit) instead of solving again.
    /// @throws Error(invalid_argument) for method 2 (its horizon depends on each run's landmark
    ///     line) or a table of another size.
    void share_observations(std::shared_ptr<const ObservationsAtAltitude> shared);

    /// The table for share_observations: every mark's observation at h (km), bias 0.
    [[nodiscard]] ObservationsAtAltitude observations_at(double h_km) const;

    [[nodiscard]] const std::vector<MarkInput>& marks() const { return *marks_; }
    [[nodiscard]] const geometry::Ellipsoid& reference() const { return reference_; }
    [[nodiscard]] Method method() const { return method_; }

private:
    geometry::Ellipsoid reference_;
    std::shared_ptr<const std::vector<MarkInput>> marks_;
    Method method_;
    geometry::NewtonSettings newton_;
    std::shared_ptr<const ObservationsAtAltitude> shared_;
};

}  // namespace starhorizon::estimation
