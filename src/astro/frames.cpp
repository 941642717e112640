#include "starhorizon/astro/frames.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <vector>

#include <erfa.h>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

Eigen::Matrix3d to_eigen(const double r[3][3]) {
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
    return m;
}

void require_finite_time(double tt_s) {
    if (!std::isfinite(tt_s)) throw Error(ErrorCode::non_finite_input, "time must be finite");
}

}  // namespace

const char* to_string(Body body) {
    return body == Body::earth ? "EARTH" : "MOON";
}

Eigen::Matrix3d brcs_from_gcrs(double besselian_year) {
    if (!(std::isfinite(besselian_year) && besselian_year > 1800.0 && besselian_year < 2200.0)) {
        throw Error(ErrorCode::invalid_argument,
                    "BRCS Besselian year must be within 1800-2200, got " + std::to_string(besselian_year));
    }
    double djm0 = 0.0, djm = 0.0;
    eraEpb2jd(besselian_year, &djm0, &djm);
    double rbp[3][3];
    eraPmat06(djm0, djm, rbp);
    return to_eigen(rbp);
}

Eigen::Matrix3d eme2000_from_gcrs() {
    static const Eigen::Matrix3d frame_bias = [] {
        double rb[3][3], rp[3][3], rbp[3][3];
        eraBp06(j2000_jd, 0.0, rb, rp, rbp);  // rb does not depend on the date
        return to_eigen(rb);
    }();
    return frame_bias;
}

Eigen::Matrix3d earth_fixed_from_gcrs(double tt_s, double dut1_s) {
    require_finite_time(tt_s);
    const JulianDate tt = tt_julian_date(tt_s);
    const JulianDate ut1 = ut1_julian_date(tt_s, dut1_s);
    double npb[3][3];
    eraPnm06a(tt.jd1, tt.jd2, npb);
    // eraGst06a(ut1, tt) is eraGst06 with this very eraPnm06a matrix: passing it saves the
    // second IAU 2000A nutation, the costliest step, with the same result to the bit.
    eraRz(eraGst06(ut1.jd1, ut1.jd2, tt.jd1, tt.jd2, npb), npb);
    return to_eigen(npb);
}

namespace {

struct Nutation {
    double dpsi_rad = 0.0;
    double deps_rad = 0.0;
};

// The IAU 2000A nutation (eraNut06a) at the nodes k * nutation_node_spacing_s of TT, for the
// whole process (frames.hpp): a direct-mapped table, node k in slot k mod 8,192, computed when
// first asked for. A node is computed outside the lock (two threads may both compute one, to the
// same doubles).
class NutationNodes {
public:
    static NutationNodes& shared() {
        static NutationNodes nodes;
        return nodes;
    }

    // Nodes first .. first + 3.
    std::array<Nutation, 4> four_from(long first) {
        std::array<Nutation, 4> out;
        std::array<bool, 4> found{};
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            for (std::size_t j = 0; j < 4; ++j) {
                const Slot& slot = slot_of(first + static_cast<long>(j));
                if (slot.filled && slot.index == first + static_cast<long>(j)) {
                    out[j] = slot.nutation;
                    found[j] = true;
                }
            }
        }
        for (std::size_t j = 0; j < 4; ++j) {
            if (found[j]) continue;
            const long index = first + static_cast<long>(j);
            const JulianDate tt =
                tt_julian_date(static_cast<double>(index) * EarthOrientation::nutation_node_spacing_s);
            eraNut06a(tt.jd1, tt.jd2, &out[j].dpsi_rad, &out[j].deps_rad);
            const std::lock_guard<std::mutex> lock(mutex_);
            slot_of(index) = {index, true, out[j]};
        }
        return out;
    }

private:
    static constexpr std::size_t slot_count = 8192;
    struct Slot {
        long index = 0;
        bool filled = false;
        Nutation nutation;
    };
    Slot& slot_of(long index) {
        // The remainder of a negative index is negative: brought into 0 .. slot_count - 1.
        const long n = static_cast<long>(slot_count);
        return slots_[static_cast<std::size_t>(((index % n) + n) % n)];
    }

    std::mutex mutex_;
    std::vector<Slot> slots_ = std::vector<Slot>(slot_count);
};

}  // namespace

namespace {

// earth_pole_gcrs of the last instants asked for, by the bits of the time (frames.hpp).
class EarthPoles {
public:
    static EarthPoles& shared() {
        static EarthPoles poles;
        return poles;
    }
    Eigen::Vector3d at(double tt_s) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &tt_s, sizeof bits);
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            for (const Kept& k : kept_) {
                if (k.filled && k.tt_bits == bits) return k.pole;
            }
        }
        const JulianDate tt = tt_julian_date(tt_s);
        double npb[3][3];
        eraPnm06a(tt.jd1, tt.jd2, npb);
        Eigen::Vector3d pole(npb[2][0], npb[2][1], npb[2][2]);
        const std::lock_guard<std::mutex> lock(mutex_);
        kept_[next_] = {bits, true, pole};
        next_ = (next_ + 1) % kept_.size();
        return pole;
    }

private:
    struct Kept {
        std::uint64_t tt_bits = 0;
        bool filled = false;
        Eigen::Vector3d pole = Eigen::Vector3d::Zero();
    };
    std::mutex mutex_;
    std::array<Kept, 16> kept_{};
    std::size_t next_ = 0;
};

}  // namespace

Eigen::Vector3d earth_pole_gcrs(double tt_s) {
    require_finite_time(tt_s);
    return EarthPoles::shared().at(tt_s);
}

EarthOrientation::EarthOrientation(double dut1_s) : dut1_s_(dut1_s) {}

std::pair<double, double> EarthOrientation::nutation_rad(double tt_s) const {
    require_finite_time(tt_s);
    const double x = tt_s / nutation_node_spacing_s;
    const double k = std::floor(x);
    if (!(std::fabs(k) < 1e15)) throw Error(ErrorCode::invalid_argument, "time outside any nutation table");
    const auto i = static_cast<long>(k);
    const double u = x - k;  // in [0, 1): between nodes i and i + 1
    // Lagrange weights of the nodes i - 1, i, i + 1, i + 2 at i + u.
    const double w[4] = {-u * (u - 1.0) * (u - 2.0) / 6.0, (u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0,
                         -(u + 1.0) * u * (u - 2.0) / 2.0, (u + 1.0) * u * (u - 1.0) / 6.0};
    const std::array<Nutation, 4> nodes = NutationNodes::shared().four_from(i - 1);
    double dpsi = 0.0, deps = 0.0;
    for (std::size_t j = 0; j < 4; ++j) {
        dpsi += w[j] * nodes[j].dpsi_rad;
        deps += w[j] * nodes[j].deps_rad;
    }
    return {dpsi, deps};
}

Eigen::Matrix3d EarthOrientation::fixed_from_gcrs(double tt_s) const {
    const auto [dpsi, deps] = nutation_rad(tt_s);
    const JulianDate tt = tt_julian_date(tt_s);
    const JulianDate ut1 = ut1_julian_date(tt_s, dut1_s_);
    // eraPnm06a with the interpolated nutation: bias-precession angles, then the rotation.
    double gamb = 0.0, phib = 0.0, psib = 0.0, epsa = 0.0;
    eraPfw06(tt.jd1, tt.jd2, &gamb, &phib, &psib, &epsa);
    double npb[3][3];
    eraFw2m(gamb, phib, psib + dpsi, epsa + deps, npb);
    eraRz(eraGst06(ut1.jd1, ut1.jd2, tt.jd1, tt.jd2, npb), npb);
    return to_eigen(npb);
}

LunarOrientation lunar_orientation(double tt_s) {
    require_finite_time(tt_s);
    const double d = tt_s / seconds_per_day;  // days since J2000.0
    const double t = d / 36525.0;             // Julian centuries
    const double deg = constants::deg_to_rad;
    const double e1 = (125.045 - 0.0529921 * d) * deg;
    const double e2 = (250.089 - 0.1059842 * d) * deg;
    const double e3 = (260.008 + 13.0120009 * d) * deg;
    const double e4 = (176.625 + 13.3407154 * d) * deg;
    const double e5 = (357.529 + 0.9856003 * d) * deg;
    const double e6 = (311.589 + 26.4057084 * d) * deg;
    const double e7 = (134.963 + 13.0649930 * d) * deg;
    const double e8 = (276.617 + 0.3287146 * d) * deg;
    const double e9 = (34.226 + 1.7484877 * d) * deg;
    const double e10 = (15.134 - 0.1589763 * d) * deg;
    const double e11 = (119.743 + 0.0036096 * d) * deg;
    const double e12 = (239.961 + 0.1643573 * d) * deg;
    const double e13 = (25.053 + 12.9590088 * d) * deg;
    using std::cos;
    using std::sin;
    LunarOrientation o;
    o.pole_ra_rad = (269.9949 + 0.0031 * t - 3.8787 * sin(e1) - 0.1204 * sin(e2) + 0.0700 * sin(e3) -
                     0.0172 * sin(e4) + 0.0072 * sin(e6) - 0.0052 * sin(e10) + 0.0043 * sin(e13)) *
                    deg;
    o.pole_dec_rad =
        (66.5392 + 0.0130 * t + 1.5419 * cos(e1) + 0.0239 * cos(e2) - 0.0278 * cos(e3) + 0.0068 * cos(e4) -
         0.0029 * cos(e6) + 0.0009 * cos(e7) + 0.0008 * cos(e10) - 0.0009 * cos(e13)) *
        deg;
    o.prime_meridian_rad = (38.3213 + 13.17635815 * d - 1.4e-12 * d * d + 3.5610 * sin(e1) +
                            0.1208 * sin(e2) - 0.0642 * sin(e3) + 0.0158 * sin(e4) + 0.0252 * sin(e5) -
                            0.0066 * sin(e6) - 0.0047 * sin(e7) - 0.0046 * sin(e8) + 0.0028 * sin(e9) +
                            0.0052 * sin(e10) + 0.0040 * sin(e11) + 0.0019 * sin(e12) - 0.0044 * sin(e13)) *
                           deg;
    return o;
}

Eigen::Matrix3d moon_fixed_from_gcrs(double tt_s) {
    const LunarOrientation o = lunar_orientation(tt_s);
    double r[3][3];
    eraIr(r);
    eraRz(constants::pi / 2.0 + o.pole_ra_rad, r);
    eraRx(constants::pi / 2.0 - o.pole_dec_rad, r);
    eraRz(o.prime_meridian_rad, r);
    return to_eigen(r);
}

Eigen::Matrix3d body_fixed_from_brcs(Body body, const Eigen::Matrix3d& brcs_from_gcrs_matrix, double tt_s,
                                     double dut1_s) {
    const Eigen::Matrix3d fixed_from_gcrs =
        body == Body::earth ? earth_fixed_from_gcrs(tt_s, dut1_s) : moon_fixed_from_gcrs(tt_s);
    return fixed_from_gcrs * brcs_from_gcrs_matrix.transpose();
}

}  // namespace starhorizon::astro
