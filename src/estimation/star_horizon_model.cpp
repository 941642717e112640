#include "starhorizon/estimation/star_horizon_model.hpp"

#include <cmath>

#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::estimation {

StarHorizonModel::StarHorizonModel(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                                   Method method, const geometry::NewtonSettings& newton)
    : StarHorizonModel(reference, std::make_shared<const std::vector<MarkInput>>(std::move(marks)), method,
                       newton) {}

StarHorizonModel::StarHorizonModel(const geometry::Ellipsoid& reference,
                                   std::shared_ptr<const std::vector<MarkInput>> marks, Method method,
                                   const geometry::NewtonSettings& newton)
    : reference_(reference), marks_(std::move(marks)), method_(method), newton_(newton) {
    if (!marks_) throw Error(ErrorCode::invalid_argument, "the star-horizon model needs its marks");
    for (std::size_t j = 0; j < marks_->size(); ++j) {
        if (!std::isfinite((*marks_)[j].measured_rad)) {
            throw Error(ErrorCode::invalid_argument,
                        "mark " + std::to_string(j + 1) + ": the measured trunnion angle must be finite");
        }
        if (!(std::isfinite((*marks_)[j].weight_k) && (*marks_)[j].weight_k >= 0.0)) {
            throw Error(ErrorCode::invalid_argument,
                        "mark " + std::to_string(j + 1) + ": weight K must be finite and >= 0");
        }
        if (method_ == Method::line_of_sight && !(*marks_)[j].u_landmark) {
            throw Error(ErrorCode::invalid_argument,
                        "mark " + std::to_string(j + 1) + ": method 2 needs the landmark line of sight");
        }
    }
}

std::vector<Parameter> StarHorizonModel::parameters() const {
    return {{"h", "h", "km"}, {"bias", "bT", "mrad"}};
}

void StarHorizonModel::share_observations(std::shared_ptr<const ObservationsAtAltitude> shared) {
    if (method_ != Method::trunnion) {
        throw Error(ErrorCode::invalid_argument, "shared observations are method 1's only");
    }
    if (shared &&
        (shared->observations.size() != marks_->size() || shared->errors.size() != marks_->size())) {
        throw Error(ErrorCode::invalid_argument, "shared observations: one for each mark is needed");
    }
    shared_ = std::move(shared);
}

ObservationsAtAltitude StarHorizonModel::observations_at(double h_km) const {
    ObservationsAtAltitude table;
    table.h_km = h_km;
    table.observations.resize(marks_->size());
    table.errors.resize(marks_->size());
    for (std::size_t j = 0; j < marks_->size(); ++j) {
        try {
            table.observations[j] = observation(Vector<2>(h_km, 0.0), j);
        } catch (const Error& e) {
            table.errors[j] = e;
        }
    }
    return table;
}

geometry::ComputedObservation StarHorizonModel::observation(const Vector<2>& x, std::size_t j) const {
    const MarkInput& mark = (*marks_)[j];
    const double bias_rad = x(1) * constants::mrad_to_rad;
    if (shared_ && x(0) == shared_->h_km && std::isfinite(bias_rad)) {
        if (shared_->errors[j]) throw *shared_->errors[j];
        geometry::ComputedObservation obs = shared_->observations[j];
        // m = bT + angle(Uc, U), as observation_from_point adds them; the table's m is the angle.
        obs.m_rad = bias_rad + obs.m_rad;
        return obs;
    }
    return method_ == Method::trunnion
               ? geometry::computed_observation_method1(reference_, x(0), bias_rad, mark.sighting, newton_)
               : geometry::computed_observation_method2(reference_, x(0), bias_rad, mark.sighting,
                                                        *mark.u_landmark);
}

void StarHorizonModel::evaluate(const Vector<2>& x, std::size_t j, Evaluation<2>& out) const {
    const geometry::ComputedObservation obs = observation(x, j);
    if (!(std::fabs(obs.dm_dh_rad_per_km) > 0.0)) {
        throw Error(ErrorCode::degenerate_geometry, "dm/dh = 0: effective height undefined");
    }
    out.computed = obs.m_rad / constants::mrad_to_rad;
    out.residual = ((*marks_)[j].measured_rad - obs.m_rad) / constants::mrad_to_rad;
    out.partials << obs.dm_dh_rad_per_km / constants::mrad_to_rad, 1.0;
}

}  // namespace starhorizon::estimation
