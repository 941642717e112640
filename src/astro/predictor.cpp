#include "starhorizon/astro/predictor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

// Before odeint: its dense output then takes the binomial coefficients from the table.
#include "astro/binomial_table.hpp"

#include <boost/numeric/odeint.hpp>

#include "starhorizon/astro/chebyshev.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

constexpr long max_steps = 200000;  // a runaway guard, far beyond any cislunar arc

double body_radius_km(Body body) {
    return body == Body::earth ? constants::fischer1960_polar_km : constants::moon_radius_km;
}

void require_finite(const CsmVector& v) {
    if (!(std::isfinite(v.epoch_tt_s) && v.brcs.r_km.allFinite() && v.brcs.v_km_s.allFinite())) {
        throw Error(ErrorCode::non_finite_input, "CSM state vector must be finite");
    }
}

// The force model's third bodies at the instants the stepper evaluates, kept for the instants it
// evaluates again: the midpoint sequences of a Bulirsch-Stoer step meet at many of the same
// times (a quarter of a translunar arc's evaluations), and the ephemeris look-up is most of the
// force model. A time is found by its bits (the same double, the same bodies to the bit), in a
// small table indexed by a hash of them; a miss overwrites its slot.
class ThirdBodyMemo {
public:
    explicit ThirdBodyMemo(const ForceModel& forces) : forces_(forces) {}

    const ForceModel::ThirdBodies& at(double tt_s) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &tt_s, sizeof bits);
        Slot& slot = slots_[(bits * 0x9E3779B97F4A7C15ULL) >> (64 - slot_bits)];
        if (!(slot.filled && slot.tt_bits == bits)) {
            slot.bodies = forces_.third_bodies(tt_s);
            slot.tt_bits = bits;
            slot.filled = true;
        }
        return slot.bodies;
    }

private:
    static constexpr int slot_bits = 6;
    struct Slot {
        std::uint64_t tt_bits = 0;
        bool filled = false;
        ForceModel::ThirdBodies bodies;
    };
    const ForceModel& forces_;
    std::array<Slot, std::size_t{1} << slot_bits> slots_{};
};

}  // namespace

Eigen::Vector3d body_pole_brcs(Body body, const Eigen::Matrix3d& brcs_from_gcrs, double tt_s) {
    if (body == Body::earth) return brcs_from_gcrs * earth_pole_gcrs(tt_s);
    // The body's z axis in GCRS is the third row of fixed_from_gcrs.
    return brcs_from_gcrs * moon_fixed_from_gcrs(tt_s).row(2).transpose();
}

CsmEphemeris::CsmEphemeris(const CsmVector& vector, double start_tt_s, double end_tt_s,
                           const PredictorEnvironment& env, const PredictorSettings& settings)
    : CsmTrajectory(vector.central_body, env), vector_(vector), settings_(settings) {
    require_finite(vector);
    if (!(std::isfinite(start_tt_s) && std::isfinite(end_tt_s) && start_tt_s <= end_tt_s)) {
        throw Error(ErrorCode::invalid_argument, "predictor span must be finite with start <= end");
    }
    if (!(vector.brcs.r_km.norm() > body_radius_km(vector.central_body))) {
        throw Error(ErrorCode::invalid_argument,
                    std::string("CSM vector lies inside the ") + to_string(vector.central_body) +
                        " (|r| = " + std::to_string(vector.brcs.r_km.norm()) + " km)");
    }
    if (settings.chebyshev_points < 4 || settings.chebyshev_points > 40) {
        throw Error(ErrorCode::invalid_argument, "chebyshev_points must be within 4-40");
    }
    const double start_s = std::min(start_tt_s, vector.epoch_tt_s);
    const double end_s = std::max(end_tt_s, vector.epoch_tt_s);
    set_span(start_s, end_s);
    if (env.ephemeris && (start_s < env.ephemeris->start_tt_s() || end_s > env.ephemeris->end_tt_s())) {
        throw Error(ErrorCode::invalid_argument, "predictor span " + format_utc(start_s) + " to " +
                                                     format_utc(end_s) +
                                                     " lies outside the solar-system ephemeris (" +
                                                     format_utc(env.ephemeris->start_tt_s()) + " to " +
                                                     format_utc(env.ephemeris->end_tt_s()) + ")");
    }
    const Eigen::Vector3d pole =
        body_pole_brcs(vector.central_body, env.brcs_from_gcrs, 0.5 * (start_s + end_s));
    const ForceModel forces(vector.central_body, settings.forces, pole, env.ephemeris, env.brcs_from_gcrs);
    components_ = settings.state_transition ? 42 : 6;
    for (const double to_s : {end_s - vector.epoch_tt_s, start_s - vector.epoch_tt_s}) {
        if (to_s == 0.0) continue;
        if (settings.state_transition) {
            integrate<42>(forces, to_s);
        } else {
            integrate<6>(forces, to_s);
        }
    }
    std::sort(segments_.begin(), segments_.end(),
              [](const Segment& a, const Segment& b) { return a.t0_s < b.t0_s; });
}

template <std::size_t D>
void CsmEphemeris::integrate(const ForceModel& forces, double to_s) {
    namespace odeint = boost::numeric::odeint;
    // r (km), v (km/s); with D = 42 then Phi (6 x 6, row by row): dPhi/dt = [[0, I], [G, 0]] Phi.
    using State = std::array<double, D>;
    const double epoch = vector_.epoch_tt_s;
    // The stepper always runs forward, in tau = direction * t: odeint's Bulirsch-Stoer step-size
    // control compares signed steps after a rejection, and so crawls when run backward in time.
    const double direction = to_s > 0.0 ? 1.0 : -1.0;
    ThirdBodyMemo third_bodies(forces);
    const auto rhs = [&](const State& x, State& dxdtau, double tau) {
        ++evaluations_;
        const double tt_s = epoch + direction * tau;
        const Eigen::Vector3d r(x[0], x[1], x[2]);
        const ForceModel::ThirdBodies& bodies = third_bodies.at(tt_s);
        Eigen::Vector3d a;
        if constexpr (D == 42) {
            // Phi' = [[0, I], [G, 0]] Phi, the third bodies looked up once for a and G.
            const auto [acceleration, g] = forces.acceleration_and_gradient(bodies, r);
            a = acceleration;
            const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> phi(x.data() + 6);
            Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> dphi(dxdtau.data() + 6);
            dphi.topRows<3>() = direction * phi.bottomRows<3>();
            dphi.bottomRows<3>() = direction * (g * phi.topRows<3>());
        } else {
            a = forces.acceleration(bodies, r);
        }
        dxdtau[0] = direction * x[3];
        dxdtau[1] = direction * x[4];
        dxdtau[2] = direction * x[5];
        dxdtau[3] = direction * a.x();
        dxdtau[4] = direction * a.y();
        dxdtau[5] = direction * a.z();
    };
    State x0{};
    x0[0] = vector_.brcs.r_km.x();
    x0[1] = vector_.brcs.r_km.y();
    x0[2] = vector_.brcs.r_km.z();
    x0[3] = vector_.brcs.v_km_s.x();
    x0[4] = vector_.brcs.v_km_s.y();
    x0[5] = vector_.brcs.v_km_s.z();
    if constexpr (D == 42) {
        for (std::size_t i = 0; i < 6; ++i) x0[6 + 7 * i] = 1.0;  // Phi(t0, t0) = I
    }
    odeint::bulirsch_stoer_dense_out<State> stepper(settings_.absolute_tolerance,
                                                    settings_.relative_tolerance, 1.0, 1.0, 0.0, true);
    const double tau_end = std::fabs(to_s);
    stepper.initialize(x0, 0.0, 60.0);

    const auto n = static_cast<std::size_t>(settings_.chebyshev_points);
    const chebyshev::Interpolator interpolator(n);
    std::vector<double> samples(D * n);
    State x{};
    long taken = 0;
    while (stepper.current_time() < tau_end) {
        if (++taken > max_steps) {
            throw Error(ErrorCode::not_converged,
                        "predictor exceeded " + std::to_string(max_steps) + " steps");
        }
        const auto [tau_old, tau_new] = stepper.do_step(rhs);
        const double t_new = direction * tau_new;
        Segment seg{std::min(direction * tau_old, t_new), std::max(direction * tau_old, t_new),
                    std::vector<double>(D * n)};
        const double mid = 0.5 * (seg.t0_s + seg.t1_s), half = 0.5 * (seg.t1_s - seg.t0_s);
        for (std::size_t k = 0; k < n; ++k) {
            stepper.calc_state(direction * (mid + half * interpolator.node_at(k)), x);
            std::copy(x.begin(), x.end(), samples.begin() + static_cast<long>(D * k));
        }
        interpolator.fit_interleaved<D>(samples.data(), seg.coeffs.data());
        if (!std::all_of(seg.coeffs.begin(), seg.coeffs.end(), [](double v) { return std::isfinite(v); })) {
            throw Error(ErrorCode::not_converged,
                        "predictor state became non-finite at " + format_utc(epoch + t_new));
        }
        segments_.push_back(std::move(seg));
    }
}

std::pair<const CsmEphemeris::Segment*, double> CsmEphemeris::segment_at(double tt_s) const {
    if (!(tt_s >= start_tt_s() && tt_s <= end_tt_s())) {
        throw Error(ErrorCode::invalid_argument,
                    "time " + format_utc(tt_s) + " is outside the predicted span " +
                        format_utc(start_tt_s()) + " to " + format_utc(end_tt_s()));
    }
    if (segments_.empty()) return {nullptr, 0.0};  // zero-length span at the epoch
    const double t = tt_s - vector_.epoch_tt_s;
    auto it = std::lower_bound(segments_.begin(), segments_.end(), t,
                               [](const Segment& s, double value) { return s.t1_s < value; });
    if (it == segments_.end()) --it;
    return {&*it, std::clamp((2.0 * t - (it->t0_s + it->t1_s)) / (it->t1_s - it->t0_s), -1.0, 1.0)};
}

StateVector CsmEphemeris::central_state_brcs(double tt_s) const {
    const auto [segment, x] = segment_at(tt_s);
    if (segment == nullptr) return vector_.brcs;
    const auto n = static_cast<std::size_t>(settings_.chebyshev_points);
    double out[6];
    for (std::size_t c = 0; c < 6; ++c)
        out[c] = chebyshev::value(segment->coeffs.data() + c, components_, n, x);
    return {Eigen::Vector3d(out[0], out[1], out[2]), Eigen::Vector3d(out[3], out[4], out[5])};
}

Eigen::Matrix<double, 6, 6> CsmEphemeris::state_transition(double tt_s) const {
    if (components_ != 42) {
        throw Error(ErrorCode::invalid_argument,
                    "this CSM ephemeris was predicted without its state transition matrix "
                    "(PredictorSettings::state_transition)");
    }
    const auto [segment, x] = segment_at(tt_s);
    if (segment == nullptr) return Eigen::Matrix<double, 6, 6>::Identity();
    const auto n = static_cast<std::size_t>(settings_.chebyshev_points);
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> phi;
    for (std::size_t c = 0; c < 36; ++c) {
        phi.data()[c] = chebyshev::value(segment->coeffs.data() + 6 + c, components_, n, x);
    }
    return phi;
}

CsmTrajectory::CsmTrajectory(Body central_body, const PredictorEnvironment& env)
    : central_body_(central_body),
      env_(env),
      earth_orientation_(std::make_shared<const EarthOrientation>(env.dut1_s)) {}

StateVector CsmTrajectory::state_brcs(Body body, double tt_s) const {
    StateVector s = central_state_brcs(tt_s);
    if (body == central_body_) return s;
    if (!env_.ephemeris) {
        throw Error(ErrorCode::invalid_argument, std::string("the CSM relative to the ") + to_string(body) +
                                                     " needs a solar-system ephemeris");
    }
    const StateVector b = env_.ephemeris->state(solar_body(body), solar_body(central_body_), tt_s);
    s.r_km -= env_.brcs_from_gcrs * b.r_km;
    s.v_km_s -= env_.brcs_from_gcrs * b.v_km_s;
    return s;
}

Eigen::Matrix3d CsmTrajectory::body_fixed_from_brcs(Body body, double tt_s) const {
    const Eigen::Matrix3d fixed_from_gcrs =
        body == Body::earth ? earth_orientation_->fixed_from_gcrs(tt_s) : moon_fixed_from_gcrs(tt_s);
    return fixed_from_gcrs * env_.brcs_from_gcrs.transpose();
}

PerturbedEphemerides::PerturbedEphemerides(const CsmVector& vector, double start_tt_s, double end_tt_s,
                                           const PredictorEnvironment& env, const PredictorSettings& settings,
                                           double position_step_km, double velocity_step_km_s)
    : position_step_km_(position_step_km), velocity_step_km_s_(velocity_step_km_s) {
    if (!(position_step_km > 0.0 && velocity_step_km_s > 0.0)) {
        throw Error(ErrorCode::invalid_argument, "finite-difference steps must be > 0");
    }
    for (int i = 0; i < 6; ++i) {
        for (const int sign : {1, -1}) {
            CsmVector v = vector;
            (i < 3 ? v.brcs.r_km[i] : v.brcs.v_km_s[i - 3]) += sign * step(i);
            (sign > 0 ? plus_ : minus_).emplace_back(v, start_tt_s, end_tt_s, env, settings);
        }
    }
}

const CsmEphemeris& PerturbedEphemerides::perturbed(int i, int sign) const {
    return (sign > 0 ? plus_ : minus_).at(static_cast<std::size_t>(i));
}

Eigen::Matrix<double, 6, 6> PerturbedEphemerides::state_transition(double tt_s) const {
    Eigen::Matrix<double, 6, 6> phi;
    for (int i = 0; i < 6; ++i) {
        const StateVector p = plus_[static_cast<std::size_t>(i)].central_state_brcs(tt_s);
        const StateVector m = minus_[static_cast<std::size_t>(i)].central_state_brcs(tt_s);
        phi.col(i).head<3>() = (p.r_km - m.r_km) / (2.0 * step(i));
        phi.col(i).tail<3>() = (p.v_km_s - m.v_km_s) / (2.0 * step(i));
    }
    return phi;
}

StateVector CsmTrajectory::state_body_fixed(Body body, double tt_s) const {
    const StateVector s = state_brcs(body, tt_s);
    const Eigen::Matrix3d theta = body_fixed_from_brcs(body, tt_s);
    return {theta * s.r_km, theta * s.v_km_s};
}

}  // namespace starhorizon::astro
