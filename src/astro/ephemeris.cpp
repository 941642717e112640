#include "starhorizon/astro/ephemeris.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/spk.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

// The tree of the DE files: every body but the SSB hangs from a parent by one SPK segment.
//     SSB [0] <- Sun [10], SSB [0] <- EMB [3] <- Earth [399], EMB [3] <- Moon [301]
struct Node {
    int naif_id;
    int parent;  // index in nodes, -1 for the root
    int depth;
};
constexpr Node nodes[] = {
    {naif_id::solar_system_barycenter, -1, 0},  // SolarBody::solar_system_barycenter
    {naif_id::sun, 0, 1},                       // SolarBody::sun
    {naif_id::earth_moon_barycenter, 0, 1},     // SolarBody::earth_moon_barycenter
    {naif_id::earth, 2, 2},                     // SolarBody::earth
    {naif_id::moon, 2, 2},                      // SolarBody::moon
};
constexpr int node_count = sizeof nodes / sizeof nodes[0];

[[noreturn]] void not_a_body(int i) {
    throw Error(ErrorCode::invalid_argument,
                "solar-system body " + std::to_string(i) + " is not one of the five");
}

std::size_t index_of(SolarBody body) {
    const int i = static_cast<int>(body);
    if (i < 0 || i >= node_count) not_a_body(i);
    return static_cast<std::size_t>(i);
}

std::vector<SpkBodyPair> needed_pairs() {
    std::vector<SpkBodyPair> pairs;
    for (const Node& n : nodes) {
        if (n.parent >= 0) pairs.push_back({n.naif_id, nodes[n.parent].naif_id});
    }
    return pairs;
}

std::string utc_or_seconds(double tt_s) {
    char buf[64];
    std::snprintf(buf, sizeof buf,
                  std::fabs(tt_s) < 1e15 ? "TT %.3f s since J2000.0" : "TT %.17g s since J2000.0", tt_s);
    if (!std::isfinite(tt_s)) return buf;
    try {
        return format_utc(tt_s) + " (" + buf + ")";
    } catch (const Error&) {
        return buf;  // beyond ERFA's calendar
    }
}

// Sums a chain's links from zero, in its order: + the target's, - the center's.
template <typename Value, typename Link>
Value sum_of(const SolarSystemEphemeris::Chain& chain, Value sum, const Link& link) {
    for (std::size_t k = 0; k < chain.size; ++k) {
        const SolarSystemEphemeris::ChainLink& l = chain.links[k];
        if (l.add) {
            sum += link(l.node);
        } else {
            sum -= link(l.node);
        }
    }
    return sum;
}

struct StateSum {
    Eigen::Vector3d r_km = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_km_s = Eigen::Vector3d::Zero();
    StateSum& operator+=(const StateVector& s) {
        r_km += s.r_km, v_km_s += s.v_km_s;
        return *this;
    }
    StateSum& operator-=(const StateVector& s) {
        r_km -= s.r_km, v_km_s -= s.v_km_s;
        return *this;
    }
};

}  // namespace

// Walks target and center up the tree to their common ancestor, adding the target's links and
// subtracting the center's: Moon - Earth is (Moon - EMB) - (Earth - EMB), never a difference of
// barycentric vectors.
SolarSystemEphemeris::Chain SolarSystemEphemeris::chain_of(int target, int center) {
    Chain chain;
    while (target != center) {
        if (nodes[target].depth >= nodes[center].depth) {
            chain.links[chain.size++] = {static_cast<std::size_t>(target), true};
            target = nodes[target].parent;
        } else {
            chain.links[chain.size++] = {static_cast<std::size_t>(center), false};
            center = nodes[center].parent;
        }
    }
    return chain;
}

SolarSystemEphemeris::SolarSystemEphemeris(const std::string& spk_path)
    : spk_(std::make_shared<const SpkFile>(spk_path, needed_pairs())), path_(spk_path) {
    start_tt_s_ = -HUGE_VAL;
    end_tt_s_ = HUGE_VAL;
    for (int i = 0; i < node_count; ++i) {
        if (nodes[i].parent < 0) continue;
        const SpkTrajectory& t = spk_->trajectory(nodes[i].naif_id, nodes[nodes[i].parent].naif_id);
        links_[static_cast<std::size_t>(i)] = &t;
        start_tt_s_ = std::max(start_tt_s_, t.start_tdb_s());  // TDB = TT (docs/model.md §3)
        end_tt_s_ = std::min(end_tt_s_, t.end_tdb_s());
    }
    if (!(start_tt_s_ <= end_tt_s_)) {
        throw Error(
            ErrorCode::bad_input,
            "SPK file '" + spk_path + "': the Sun, EMB, Earth and Moon segments have no time in common");
    }
    for (int t = 0; t < node_count; ++t) {
        for (int c = 0; c < node_count; ++c) {
            chains_[static_cast<std::size_t>(t)][static_cast<std::size_t>(c)] = chain_of(t, c);
        }
    }
}

SolarSystemEphemeris SolarSystemEphemeris::bundled() {
    return SolarSystemEphemeris(data_file(bundled_file_name));
}

double SolarSystemEphemeris::start_tt_s() const {
    return start_tt_s_;
}
double SolarSystemEphemeris::end_tt_s() const {
    return end_tt_s_;
}
const std::string& SolarSystemEphemeris::path() const {
    return path_;
}

void SolarSystemEphemeris::check_records(double start_tt_s, double end_tt_s) const {
    for (const SpkTrajectory* t : links_) {
        if (t != nullptr) t->check_records(start_tt_s, end_tt_s);  // TDB = TT (docs/model.md §3)
    }
}

const SolarSystemEphemeris::Chain& SolarSystemEphemeris::chain_between(SolarBody target,
                                                                       SolarBody center) const {
    return chains_[index_of(target)][index_of(center)];
}

void SolarSystemEphemeris::require_covered(double tt_s) const {
    if (!(tt_s >= start_tt_s_ && tt_s <= end_tt_s_)) not_covered(tt_s);
}

void SolarSystemEphemeris::not_covered(double tt_s) const {
    throw Error(ErrorCode::bad_input, "ephemeris '" + path_ + "': time " + utc_or_seconds(tt_s) +
                                          " is outside its coverage " + utc_or_seconds(start_tt_s_) + " to " +
                                          utc_or_seconds(end_tt_s_));
}

StateVector SolarSystemEphemeris::state(SolarBody target, SolarBody center, double tt_s) const {
    const Chain& chain = chain_between(target, center);
    require_covered(tt_s);
    const StateSum sum =
        sum_of(chain, StateSum{}, [&](std::size_t node) { return links_[node]->state(tt_s); });
    StateVector out;
    out.r_km = sum.r_km;
    out.v_km_s = sum.v_km_s;
    return out;
}

Eigen::Vector3d SolarSystemEphemeris::position(SolarBody target, SolarBody center, double tt_s) const {
    const Chain& chain = chain_between(target, center);
    require_covered(tt_s);
    return sum_of(chain, Eigen::Vector3d::Zero().eval(),
                  [&](std::size_t node) -> Eigen::Vector3d { return links_[node]->position_km(tt_s); });
}

SolarSystemEphemeris::TwoTargets SolarSystemEphemeris::two_targets(SolarBody first, SolarBody second,
                                                                   SolarBody center) const {
    TwoTargets q;
    q.first = chain_between(first, center);
    q.second = chain_between(second, center);
    // The links either chain needs, each once.
    unsigned listed = 0;  // bit i: link i is in q.needed
    for (const Chain* chain : {&q.first, &q.second}) {
        for (std::size_t k = 0; k < chain->size; ++k) {
            const std::size_t node = chain->links[k].node;
            if ((listed & (1U << node)) == 0) {
                listed |= 1U << node;
                q.needed[q.count++] = node;
            }
        }
    }
    return q;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> SolarSystemEphemeris::positions(SolarBody first, SolarBody second,
                                                                            SolarBody center,
                                                                            double tt_s) const {
    return positions(two_targets(first, second, center), tt_s);
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> SolarSystemEphemeris::positions(const TwoTargets& q,
                                                                            double tt_s) const {
    require_covered(tt_s);
    // The links the two need, evaluated two at a time (spk_positions).
    std::array<Eigen::Vector3d, node_count> at;
    std::size_t k = 0;
    for (; k + 1 < q.count; k += 2) {
        const auto [p, r] =
            spk_positions(links_[q.needed[k]]->series(tt_s), links_[q.needed[k + 1]]->series(tt_s));
        at[q.needed[k]] = p;
        at[q.needed[k + 1]] = r;
    }
    if (k < q.count) at[q.needed[k]] = spk_position(links_[q.needed[k]]->series(tt_s));
    // Each target's links summed in the order position() sums them.
    const auto link = [&](std::size_t i) -> const Eigen::Vector3d& { return at[i]; };
    Eigen::Vector3d p1 = sum_of(q.first, Eigen::Vector3d::Zero().eval(), link);
    Eigen::Vector3d p2 = sum_of(q.second, Eigen::Vector3d::Zero().eval(), link);
    return {p1, p2};
}

std::string SolarSystemEphemeris::describe() const {
    std::string s = path_ + " (DAF/SPK " + spk_->binary_format() + ", '" + spk_->internal_name() + "'):";
    for (int i = 0; i < node_count; ++i) {
        if (nodes[i].parent < 0) continue;
        const SpkTrajectory& t = *links_[static_cast<std::size_t>(i)];
        const SpkType2Segment& first = t.segments().front();
        char buf[96];
        std::snprintf(buf, sizeof buf, " %d/%d (type 2, degree %d, %g-day records%s)", t.target_id(),
                      t.center_id(), first.degree(), first.record_span_s() / seconds_per_day,
                      t.segments().size() > 1 ? ", several segments" : "");
        s += buf;
    }
    return s + "; coverage " + utc_or_seconds(start_tt_s_) + " to " + utc_or_seconds(end_tt_s_);
}

SolarBody solar_body(Body body) {
    return body == Body::earth ? SolarBody::earth : SolarBody::moon;
}

}  // namespace starhorizon::astro
