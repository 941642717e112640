// A trajectory file as the processor reads it (trajectory_file.hpp).

#include <algorithm>
#include <cmath>
#include <string>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

FileTrajectory::FileTrajectory(std::shared_ptr<const TrajectoryFile> file, double start_tt_s, double end_tt_s,
                               const PredictorEnvironment& env)
    : CsmTrajectory(file ? file->center() : Body::earth, env), file_(std::move(file)) {
    if (!file_) throw Error(ErrorCode::invalid_argument, "a file trajectory needs a trajectory file");
    if (!(std::isfinite(start_tt_s) && std::isfinite(end_tt_s) && start_tt_s <= end_tt_s)) {
        throw Error(ErrorCode::invalid_argument, "a file trajectory's span must be finite with start <= end");
    }
    set_span(start_tt_s, end_tt_s);
}

StateVector FileTrajectory::central_state_brcs(double tt_s) const {
    if (!(tt_s >= start_tt_s() && tt_s <= end_tt_s())) {
        throw Error(ErrorCode::invalid_argument,
                    "time " + format_utc(tt_s) + " is outside the span " + format_utc(start_tt_s()) + " to " +
                        format_utc(end_tt_s()) + " read from trajectory file '" + file_->path() + "'");
    }
    const StateVector gcrs = file_->state_gcrs(tdb_from_tt(tt_s));
    const Eigen::Matrix3d& brcs_from_gcrs = environment().brcs_from_gcrs;
    return {brcs_from_gcrs * gcrs.r_km, brcs_from_gcrs * gcrs.v_km_s};
}

Eigen::Matrix<double, 6, 6> FileTrajectory::state_transition(double /*tt_s*/) const {
    throw Error(ErrorCode::invalid_argument,
                "a trajectory read from a file has no state transition matrix (the force model's "
                "is predicted from the file's state)");
}

CsmVector file_vector(const TrajectoryFile& file, double epoch_tt_s, const PredictorEnvironment& env) {
    const StateVector gcrs = file.state_gcrs(tdb_from_tt(epoch_tt_s));
    CsmVector v;
    v.epoch_tt_s = epoch_tt_s;
    v.central_body = file.center();
    v.brcs = {env.brcs_from_gcrs * gcrs.r_km, env.brcs_from_gcrs * gcrs.v_km_s};
    return v;
}

namespace {
PredictorSettings with_state_transition(PredictorSettings settings) {
    settings.state_transition = true;
    return settings;
}
}  // namespace

FileReference::FileReference(std::shared_ptr<const TrajectoryFile> file, double epoch_tt_s, double start_tt_s,
                             double end_tt_s, const PredictorEnvironment& env,
                             const PredictorSettings& settings)
    : file_(std::move(file)),
      file_trajectory_(file_, std::min(start_tt_s, epoch_tt_s), std::max(end_tt_s, epoch_tt_s), env),
      prediction_(file_vector(*file_, epoch_tt_s, env), start_tt_s, end_tt_s, env,
                  with_state_transition(settings)) {}

FileReference::Drift FileReference::drift(const std::vector<double>& times_tt_s) const {
    Drift d;
    for (const double t : times_tt_s) {
        const StateVector f = file_trajectory_.central_state_brcs(t);
        const StateVector p = prediction_.central_state_brcs(t);
        const double km = (p.r_km - f.r_km).norm();
        if (km >= d.position_km) {
            d.position_km = km;
            d.position_at_tt_s = t;
        }
        d.velocity_km_s = std::max(d.velocity_km_s, (p.v_km_s - f.v_km_s).norm());
    }
    return d;
}

CorrectedTrajectory::CorrectedTrajectory(std::shared_ptr<const FileReference> reference,
                                         const CsmVector& vector)
    : CsmTrajectory(vector.central_body,
                    reference ? reference->prediction().environment() : PredictorEnvironment{}),
      reference_(std::move(reference)) {
    if (!reference_)
        throw Error(ErrorCode::invalid_argument, "a corrected trajectory needs its file reference");
    const CsmVector& x_ref = reference_->vector();
    if (vector.epoch_tt_s != x_ref.epoch_tt_s || vector.central_body != x_ref.central_body) {
        throw Error(ErrorCode::invalid_argument,
                    "a vector corrects a trajectory file at the reference's epoch and center only");
    }
    dx_ = stacked(vector.brcs) - stacked(x_ref.brcs);
    set_span(reference_->prediction().start_tt_s(), reference_->prediction().end_tt_s());
}

StateVector CorrectedTrajectory::central_state_brcs(double tt_s) const {
    StateVector s = reference_->trajectory().central_state_brcs(tt_s);
    if (dx_.isZero(0.0)) return s;
    const Vector6 correction = reference_->prediction().state_transition(tt_s) * dx_;
    s.r_km += correction.head<3>();
    s.v_km_s += correction.tail<3>();
    return s;
}

Eigen::Matrix<double, 6, 6> CorrectedTrajectory::state_transition(double tt_s) const {
    return reference_->prediction().state_transition(tt_s);
}

}  // namespace starhorizon::astro
