// The general result of a batch's estimate (solution.hpp).

#include "starhorizon/processing/solution.hpp"

#include "starhorizon/error.hpp"

namespace starhorizon::processing {

const std::array<estimation::Parameter, state_size>& state_parameters() {
    static const std::array<estimation::Parameter, state_size> all = {{
        {"h", "h", "km"},
        {"bias", "bT", "mrad"},
        {"x", "x", "km"},
        {"y", "y", "km"},
        {"z", "z", "km"},
        {"vx", "vx", "km/s"},
        {"vy", "vy", "km/s"},
        {"vz", "vz", "km/s"},
    }};
    return all;
}

int state_index(std::string_view name) {
    const auto& all = state_parameters();
    for (int i = 0; i < state_size; ++i) {
        if (all[static_cast<std::size_t>(i)].name == name) return i;
    }
    throw Error(ErrorCode::invalid_argument,
                "no parameter '" + std::string(name) + "' in the state (h, bias, x, y, z, vx, vy, vz)");
}

double convergence_tolerance(int index) {
    if (index == index_h) return 1e-6;          // km
    if (index == index_bias) return 1e-6;       // mrad
    if (index < index_vector + 3) return 1e-6;  // km: 1 mm
    return 1e-9;                                // km/s: 1 um/s
}

astro::CsmVector State::vector() const {
    astro::CsmVector v;
    v.epoch_tt_s = epoch_tt_s;
    v.central_body = central_body;
    v.brcs.r_km = x.segment<3>(index_vector);
    v.brcs.v_km_s = x.segment<3>(index_vector + 3);
    return v;
}

std::vector<int> State::solved_indices() const {
    std::vector<int> out;
    for (int i = 0; i < state_size; ++i) {
        if (solved[static_cast<std::size_t>(i)]) out.push_back(i);
    }
    return out;
}

Eigen::VectorXd State::solved_values() const {
    const std::vector<int> idx = solved_indices();
    Eigen::VectorXd out(static_cast<Eigen::Index>(idx.size()));
    for (std::size_t a = 0; a < idx.size(); ++a) out(static_cast<Eigen::Index>(a)) = x(idx[a]);
    return out;
}

Eigen::MatrixXd State::solved_covariance() const {
    const std::vector<int> idx = solved_indices();
    const auto n = static_cast<Eigen::Index>(idx.size());
    Eigen::MatrixXd out(n, n);
    for (Eigen::Index a = 0; a < n; ++a) {
        for (Eigen::Index b = 0; b < n; ++b)
            out(a, b) = covariance(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
    }
    return out;
}

State iterate_state(const State& apriori, const Eigen::Ref<const Eigen::VectorXd>& x,
                    const Eigen::Ref<const Eigen::MatrixXd>& covariance) {
    const std::vector<int> idx = apriori.solved_indices();
    if (x.size() != static_cast<Eigen::Index>(idx.size()) || covariance.rows() != x.size() ||
        covariance.cols() != x.size()) {
        throw Error(ErrorCode::invalid_argument, "an iterate is not of the solved parameters' size");
    }
    State s = apriori;
    // Held parameters keep B0 among themselves; nothing correlates them with the solved ones.
    for (int i = 0; i < state_size; ++i) {
        for (int k = 0; k < state_size; ++k) {
            if (apriori.solved[static_cast<std::size_t>(i)] || apriori.solved[static_cast<std::size_t>(k)])
                s.covariance(i, k) = 0.0;
        }
    }
    const auto n = static_cast<Eigen::Index>(idx.size());
    for (Eigen::Index a = 0; a < n; ++a) {
        const int i = idx[static_cast<std::size_t>(a)];
        s.x(i) = x(a);
        for (Eigen::Index b = 0; b < n; ++b)
            s.covariance(i, idx[static_cast<std::size_t>(b)]) = 0.5 * (covariance(a, b) + covariance(b, a));
    }
    return s;
}

}  // namespace starhorizon::processing
