// The predictor against independent references: the Kepler solution, the J2 secular nodal rate,
// conserved energy, time reversal, a tighter tolerance, and a committed fixture from an
// independent propagation (scipy DOP853 + jplephem, tools/make_predictor_fixture.py).
#include <stdexcept>

#include "astro/binomial_table.hpp"
#include "starhorizon/astro/chebyshev.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/time.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace a = sh::astro;
using sh::test::to_vector;

namespace {

namespace tol = sh::test::tol;
constexpr double hour = 3600.0;

// The predictor's bars against independent propagations: a centimetre and a micrometre a second
// (a centimetre's drift in three hours), where its Bulirsch-Stoer tolerance (1e-13 relative a
// step) leaves millimetres over 30 h, and a star-horizon mark resolves a kilometre (0.05 mrad at
// 20,000 km).
constexpr double cm_km = 1e-5;
constexpr double um_per_s_km_s = 1e-9;
constexpr double metre_km = 1e-3;
// The J2 nodal rate against the secular formula, relative: the second-order (J2^2) rate, J2 =
// 1.1e-3 of the first, and what the mean elements' averaging leaves of the short-period terms.
constexpr double secular_nodal_rate = 2e-3;
// Energy over 30 h with J2-J4, relative: the integrator's 1e-13 a step, over the arc's steps.
constexpr double energy_drift = 1e-11;
// The CSM relative to the Moon as the difference of positions of up to 400,000 km: rounding in
// their last places (5.8e-11 km), twenty of them.
constexpr double difference_of_positions_km = 1e-9;
// Finite-difference state transition matrices, relative to |Phi|: the predictor's noise (1e-13
// of a 1e5 km position, 1e-8 km) over the 2 x 1e-2 km step, 5e-7; their truncation (O(step^2),
// 1e-8, predictor.hpp) is far below.
constexpr double fd_state_transition = 1e-6;
// Phi' J Phi - J relative to |Phi|^2: Phi's finite-difference errors, ten times their truncation.
constexpr double symplectic_defect = 1e-7;
// Phi at the epoch from the stored dense output: I to the Chebyshev fit of the first step (its
// velocity-column terms of 1e-13 s are the fit's rounding of t - t0 = 0 at a 60 s step).
constexpr double epoch_identity = 1e-11;

const double epoch_1968 = a::tt_from_utc({{1968, 12, 21}, 15 * hour + 47 * 60.0});  // Apollo-8-like TLI

// A translunar coast just after injection: perigee 6,700 km, 10.83 km/s (apogee ~ 500,000 km).
a::CsmVector translunar_vector() {
    a::CsmVector v;
    v.epoch_tt_s = epoch_1968;
    v.central_body = a::Body::earth;
    v.brcs.r_km = Eigen::Vector3d(6700.0, 0.0, 0.0);
    v.brcs.v_km_s = Eigen::Vector3d(0.0, 10.83 * std::cos(0.5), 10.83 * std::sin(0.5));
    return v;
}

// Kepler's problem by f and g functions with the eccentric-anomaly difference dE (elliptic):
//   n dt = dE + sigma0 / sqrt(a) (1 - cos dE) - (1 - r0/a) sin dE,  sigma0 = r0.v0 / sqrt(mu)
a::StateVector kepler(const a::StateVector& s0, double mu, double dt) {
    const double r0 = s0.r_km.norm();
    const double v0 = s0.v_km_s.norm();
    const double sma = 1.0 / (2.0 / r0 - v0 * v0 / mu);
    const double sigma0 = s0.r_km.dot(s0.v_km_s) / std::sqrt(mu);
    const double n = std::sqrt(mu / (sma * sma * sma));
    double de = n * dt;
    for (int i = 0; i < 100; ++i) {
        const double f =
            de + sigma0 / std::sqrt(sma) * (1 - std::cos(de)) - (1 - r0 / sma) * std::sin(de) - n * dt;
        const double df = 1 + sigma0 / std::sqrt(sma) * std::sin(de) - (1 - r0 / sma) * std::cos(de);
        const double step = f / df;
        de -= step;
        if (std::fabs(step) < 1e-16) break;
    }
    const double r = sma + (r0 - sma) * std::cos(de) + sigma0 * std::sqrt(sma) * std::sin(de);
    const double f = 1 - sma / r0 * (1 - std::cos(de));
    const double g = dt - std::sqrt(sma * sma * sma / mu) * (de - std::sin(de));
    const double fdot = -std::sqrt(mu * sma) * std::sin(de) / (r * r0);
    const double gdot = 1 - sma / r * (1 - std::cos(de));
    return {f * s0.r_km + g * s0.v_km_s, fdot * s0.r_km + gdot * s0.v_km_s};
}

}  // namespace

TEST(Chebyshev, InterpolatorIsFitToTheBitAndExactForPolynomials) {
    // A cubic sampled at the 12 nodes: its series is exactly 2 T_0 - 3 T_1 + 0.5 T_3, which
    // the fit gives to rounding; the tabled interpolator gives fit()'s doubles, bit for bit.
    namespace cheb = starhorizon::astro::chebyshev;
    constexpr std::size_t n = 12;
    const cheb::Interpolator interpolator(n);
    double f[n], by_fit[n], by_table[n];
    for (std::size_t k = 0; k < n; ++k) {
        const double x = cheb::node(k, n);
        EXPECT_EQ(interpolator.node_at(k), x);
        f[k] = 2.0 - 3.0 * x + 0.5 * (4.0 * x * x * x - 3.0 * x);
    }
    cheb::fit(f, 1, n, by_fit, 1);
    interpolator.fit(f, 1, by_table, 1);
    for (std::size_t j = 0; j < n; ++j) {
        EXPECT_EQ(by_table[j], by_fit[j]) << j;
        const double exact = j == 0 ? 2.0 : j == 1 ? -3.0 : j == 3 ? 0.5 : 0.0;
        EXPECT_NEAR(by_fit[j], exact, 8 * sh::test::tol::closed_form) << j;
    }
    EXPECT_NEAR(cheb::value(by_fit, 1, n, 0.3), 2.0 - 0.9 + 0.5 * (4 * 0.027 - 0.9),
                8 * sh::test::tol::closed_form);
}

TEST(Chebyshev, InterleavedFitIsTheFitOfEachSeriesToTheBit) {
    // Three series interleaved (as the predictor stores r, v and Phi), fitted side by side, against
    // fit() of each with its stride.
    namespace cheb = starhorizon::astro::chebyshev;
    constexpr std::size_t n = 16, m = 3;
    const cheb::Interpolator interpolator(n);
    double f[n * m], together[n * m], alone[n * m];
    for (std::size_t k = 0; k < n; ++k) {
        const double x = cheb::node(k, n);
        f[k * m] = std::exp(x);
        f[k * m + 1] = 1e5 * std::sin(3.0 * x) - 7.0;
        f[k * m + 2] = 1.0 / (2.0 + x);
    }
    interpolator.fit_interleaved<m>(f, together);
    for (std::size_t i = 0; i < m; ++i) interpolator.fit(f + i, m, alone + i, m);
    for (std::size_t j = 0; j < n * m; ++j) EXPECT_EQ(together[j], alone[j]) << j;
}

TEST(Predictor, BinomialTableIsBoostsCoefficientsToTheBit) {
    // The dense output's coefficients from the table (astro/binomial_table.hpp) against Boost's
    // own computation (the quotient of factorials, rounded), for every row of the table; beyond
    // it, and for k > n, the specialization is Boost's.
    namespace bm = boost::math;
    for (unsigned n = 0; n < a::detail::binomial_table_rows; ++n) {
        for (unsigned k = 0; k <= n; ++k) {
            EXPECT_EQ(bm::binomial_coefficient<double>(n, k),
                      bm::binomial_coefficient<double>(n, k, bm::policies::policy<>()))
                << "C(" << n << ", " << k << ")";
        }
    }
    EXPECT_EQ(bm::binomial_coefficient<double>(17, 8), 24310.0);
    EXPECT_EQ(bm::binomial_coefficient<double>(60, 30),
              bm::binomial_coefficient<double>(60, 30, bm::policies::policy<>()));
    EXPECT_THROW((void)bm::binomial_coefficient<double>(3, 4), std::domain_error);
}

TEST(Predictor, TwoBodyMatchesKeplerOver30Hours) {
    a::PredictorSettings two_body;
    two_body.forces = a::ForceModelOptions::two_body();
    a::PredictorEnvironment env;  // no ephemeris needed
    const a::CsmVector v = translunar_vector();
    const a::CsmEphemeris eph(v, v.epoch_tt_s - 5 * hour, v.epoch_tt_s + 30 * hour, env, two_body);
    double worst = 0.0;
    for (double t = -5 * hour; t <= 30 * hour; t += 0.25 * hour) {
        const a::StateVector s = eph.central_state_brcs(v.epoch_tt_s + t);
        const a::StateVector k = kepler(v.brcs, sh::constants::gm_earth_km3_s2, t);
        worst = std::max(worst, (s.r_km - k.r_km).norm());
        EXPECT_LE((s.r_km - k.r_km).norm(), cm_km) << "t = " << t / hour << " h";
        EXPECT_LE((s.v_km_s - k.v_km_s).norm(), um_per_s_km_s) << "t = " << t / hour << " h";
    }
    std::cout << "two-body vs Kepler over -5..30 h: worst " << worst * 1e6 << " mm; " << eph.steps()
              << " steps, " << eph.evaluations() << " evaluations\n";
}

TEST(Predictor, MoonCentredTwoBodyMatchesKepler) {
    a::PredictorSettings two_body;
    two_body.forces = a::ForceModelOptions::two_body();
    a::CsmVector v;
    v.epoch_tt_s = epoch_1968;
    v.central_body = a::Body::moon;
    const double r = 1738.0 + 110.0;
    v.brcs.r_km = Eigen::Vector3d(r, 0.0, 0.0);
    v.brcs.v_km_s =
        Eigen::Vector3d(0.0, 0.3, 1.0).normalized() * std::sqrt(sh::constants::gm_moon_km3_s2 / r) * 1.01;
    const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, {}, two_body);
    for (double t = 0; t <= 30 * hour; t += 0.5 * hour) {
        const a::StateVector k = kepler(v.brcs, sh::constants::gm_moon_km3_s2, t);
        EXPECT_LE((eph.central_state_brcs(v.epoch_tt_s + t).r_km - k.r_km).norm(), cm_km) << t / hour;
    }
}

TEST(Predictor, J2NodalRegressionMatchesTheSecularRate) {
    // dOmega/dt = -3/2 n J2 (R/p)^2 cos i (the secular J2 rate), measured between ascending-node
    // crossings (which removes the short-period terms to first order) over 3 days of a low orbit.
    a::PredictorSettings j2;
    j2.forces = {2, false, false};
    a::CsmVector v;
    v.epoch_tt_s = epoch_1968;
    v.central_body = a::Body::earth;
    const Eigen::Vector3d k = a::body_pole_brcs(a::Body::earth, Eigen::Matrix3d::Identity(), v.epoch_tt_s);
    const Eigen::Vector3d e1 = k.unitOrthogonal(), e2 = k.cross(e1);
    const double sma = 7000.0, inc = 51.6 * sh::constants::deg_to_rad;
    const double speed = std::sqrt(sh::constants::gm_earth_km3_s2 / sma);
    v.brcs.r_km = sma * e1;  // at the ascending node
    v.brcs.v_km_s = speed * (std::cos(inc) * e2 + std::sin(inc) * k);
    a::PredictorEnvironment env;
    const double span = 3 * 86400.0;
    const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + span + 2 * hour, env, j2);
    const auto z = [&](double t) { return eph.central_state_brcs(v.epoch_tt_s + t).r_km.dot(k); };
    // Node crossings: z goes from - to +. Refine by bisection.
    std::vector<double> nodes;
    for (double t = 60.0; t < span + hour; t += 60.0) {
        if (z(t - 60.0) < 0.0 && z(t) >= 0.0) {
            double lo = t - 60.0, hi = t;
            for (int i = 0; i < 60; ++i) (z(0.5 * (lo + hi)) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
            nodes.push_back(0.5 * (lo + hi));
        }
    }
    ASSERT_GE(nodes.size(), 40U);
    const auto node_longitude = [&](double t) {
        const Eigen::Vector3d r = eph.central_state_brcs(v.epoch_tt_s + t).r_km;
        return std::atan2(r.dot(e2), r.dot(e1));
    };
    const double t0 = nodes.front(), t1 = nodes.back();
    double d_omega = node_longitude(t1) - node_longitude(t0);
    const double measured = std::remainder(d_omega, 2 * sh::constants::pi) / (t1 - t0);
    // The formula takes mean elements: average the osculating a, e, i over the span (J2's
    // short-period terms shift the osculating a by ~10 km, 0.5 % of the rate).
    double mean_a = 0.0, mean_e = 0.0, mean_cos_i = 0.0;
    int count = 0;
    const double mu = sh::constants::gm_earth_km3_s2;
    for (double t = t0; t < t1; t += 30.0, ++count) {
        const a::StateVector s = eph.central_state_brcs(v.epoch_tt_s + t);
        const Eigen::Vector3d h = s.r_km.cross(s.v_km_s);
        const Eigen::Vector3d e_vec = s.v_km_s.cross(h) / mu - s.r_km.normalized();
        mean_a += 1.0 / (2.0 / s.r_km.norm() - s.v_km_s.squaredNorm() / mu);
        mean_e += e_vec.norm();
        mean_cos_i += h.normalized().dot(k);
    }
    mean_a /= count;
    mean_e /= count;
    mean_cos_i /= count;
    const double n = std::sqrt(mu / (mean_a * mean_a * mean_a));
    const double ratio = sh::constants::earth_gravity_radius_km / (mean_a * (1.0 - mean_e * mean_e));
    const double secular = -1.5 * n * sh::constants::earth_j2 * ratio * ratio * mean_cos_i;
    std::cout << "nodal rate: measured " << measured * sh::constants::rad_to_deg * 86400
              << " deg/day, secular formula " << secular * sh::constants::rad_to_deg * 86400 << " deg/day\n";
    EXPECT_NEAR(measured / secular, 1.0, secular_nodal_rate);
}

TEST(Predictor, EnergyWithZonalsIsConserved) {
    // With the pole fixed and no third body, E = v^2/2 - mu/r + (mu/r) sum J_n (R/r)^n P_n(s).
    a::PredictorSettings zonals;
    zonals.forces = {4, false, false};
    a::CsmVector v;
    v.epoch_tt_s = epoch_1968;
    v.brcs.r_km = Eigen::Vector3d(6800.0, 1000.0, 500.0);
    v.brcs.v_km_s = Eigen::Vector3d(-1.0, 5.5, 5.0);
    const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, {}, zonals);
    const Eigen::Vector3d k =
        a::body_pole_brcs(a::Body::earth, Eigen::Matrix3d::Identity(), v.epoch_tt_s + 15 * hour);
    const a::ZonalField field = a::ZonalField::of(a::Body::earth);
    const auto energy = [&](const a::StateVector& s) {
        const double r = s.r_km.norm(), sl = s.r_km.dot(k) / r;
        const double p2 = 0.5 * (3 * sl * sl - 1), p3 = 0.5 * (5 * sl * sl * sl - 3 * sl);
        const double p4 = (35 * std::pow(sl, 4) - 30 * sl * sl + 3) / 8.0;
        const double q = field.radius_km / r;
        const double mu = field.gm_km3_s2;
        return 0.5 * s.v_km_s.squaredNorm() - mu / r +
               mu / r *
                   (field.j[2] * q * q * p2 + field.j[3] * q * q * q * p3 + field.j[4] * std::pow(q, 4) * p4);
    };
    const double e0 = energy(v.brcs);
    double worst = 0.0;
    for (double t = 0; t <= 30 * hour; t += 0.1 * hour) {
        worst = std::max(worst, std::fabs(energy(eph.central_state_brcs(v.epoch_tt_s + t)) / e0 - 1.0));
    }
    std::cout << "relative energy drift over 30 h (J2-J4): " << worst << "\n";
    EXPECT_LT(worst, energy_drift);
}

TEST(Predictor, ForwardThenBackwardReturnsWithinOneCentimetre) {
    const a::CsmVector v = translunar_vector();
    const a::CsmEphemeris forward(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, sh::test::bundled_environment());
    a::CsmVector end = v;
    end.epoch_tt_s = v.epoch_tt_s + 30 * hour;
    end.brcs = forward.central_state_brcs(end.epoch_tt_s);
    const a::CsmEphemeris backward(end, v.epoch_tt_s, end.epoch_tt_s, sh::test::bundled_environment());
    const a::StateVector back = backward.central_state_brcs(v.epoch_tt_s);
    std::cout << "forward-backward closure over 30 h: " << (back.r_km - v.brcs.r_km).norm() * 1e6 << " mm\n";
    EXPECT_LE((back.r_km - v.brcs.r_km).norm(), cm_km);
    EXPECT_LE((back.v_km_s - v.brcs.v_km_s).norm(), um_per_s_km_s);
}

TEST(Predictor, TenTimesTighterToleranceAgreesWithinOneMetre) {
    const a::CsmVector v = translunar_vector();
    a::PredictorSettings tight;
    tight.relative_tolerance /= 10.0;
    tight.absolute_tolerance /= 10.0;
    const a::CsmEphemeris normal(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, sh::test::bundled_environment());
    const a::CsmEphemeris finer(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, sh::test::bundled_environment(),
                                tight);
    double worst = 0.0;
    for (double t = 0; t <= 30 * hour; t += 0.5 * hour) {
        worst = std::max(worst, (normal.central_state_brcs(v.epoch_tt_s + t).r_km -
                                 finer.central_state_brcs(v.epoch_tt_s + t).r_km)
                                    .norm());
    }
    std::cout << "default vs 10x tighter tolerance: " << worst * 1e6 << " mm (" << normal.steps() << " vs "
              << finer.steps() << " steps)\n";
    EXPECT_LE(worst, metre_km);
}

TEST(Predictor, RelativeToTheOtherBodyAndBodyFixed) {
    // The CSM relative to the Moon = relative to the Earth - Moon relative to the Earth.
    const a::CsmVector v = translunar_vector();
    const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + 30 * hour, sh::test::bundled_environment());
    const double t = v.epoch_tt_s + 20 * hour;
    const a::StateVector earth = eph.state_brcs(a::Body::earth, t);
    const a::StateVector moon = eph.state_brcs(a::Body::moon, t);
    const a::StateVector moon_from_earth =
        sh::test::bundled_environment().ephemeris->state(a::SolarBody::moon, a::SolarBody::earth, t);
    EXPECT_LE((earth.r_km - moon.r_km - sh::test::bundled_environment().brcs_from_gcrs * moon_from_earth.r_km)
                  .norm(),
              difference_of_positions_km);
    // Body-fixed: same length, and theta' brings it back.
    const a::StateVector bf = eph.state_body_fixed(a::Body::earth, t);
    EXPECT_NEAR(bf.r_km.norm(), earth.r_km.norm(), tol::rotation_matrix * earth.r_km.norm());
    EXPECT_LE((eph.body_fixed_from_brcs(a::Body::earth, t).transpose() * bf.v_km_s - earth.v_km_s).norm(),
              tol::rotation_matrix * earth.v_km_s.norm());
    // Outside the span: a clear error.
    EXPECT_THROW((void)eph.state_brcs(a::Body::earth, v.epoch_tt_s + 31 * hour), sh::Error);
}

TEST(Predictor, BadInput) {
    a::CsmVector v = translunar_vector();
    v.brcs.r_km = Eigen::Vector3d(6000.0, 0, 0);  // inside the Earth
    EXPECT_THROW(a::CsmEphemeris(v, v.epoch_tt_s, v.epoch_tt_s + hour, sh::test::bundled_environment()),
                 sh::Error);
    v = translunar_vector();
    v.brcs.v_km_s.x() = std::nan("");
    EXPECT_THROW(a::CsmEphemeris(v, v.epoch_tt_s, v.epoch_tt_s + hour, sh::test::bundled_environment()),
                 sh::Error);
    v = translunar_vector();
    v.epoch_tt_s = a::tt_from_utc({{2045, 1, 1}, 0.0});  // beyond the bundled ephemeris
    EXPECT_THROW(a::CsmEphemeris(v, v.epoch_tt_s, v.epoch_tt_s + hour, sh::test::bundled_environment()),
                 sh::Error);
    // Third bodies without an ephemeris.
    EXPECT_THROW(
        a::CsmEphemeris(translunar_vector(), epoch_1968, epoch_1968 + hour, a::PredictorEnvironment{}),
        sh::Error);
}

TEST(Predictor, AgreesWithTheIndependentFixture) {
    // tools/make_predictor_fixture.py: the same force model, integrated by scipy's DOP853
    // (rtol 1e-13) with DE440 through jplephem, in ICRF axes.
    const auto fixture = sh::test::load_json("predictor-fixture.json");
    for (const auto& arc : fixture.at("arcs")) {
        SCOPED_TRACE(arc.at("name").get<std::string>());
        a::PredictorEnvironment env = sh::test::bundled_environment();
        env.brcs_from_gcrs = Eigen::Matrix3d::Identity();  // the fixture is in ICRF axes
        a::CsmVector v;
        v.epoch_tt_s = arc.at("epoch_tt_s");
        v.central_body = arc.at("central_body") == "EARTH" ? a::Body::earth : a::Body::moon;
        v.brcs = {to_vector(arc.at("r_km")), to_vector(arc.at("v_km_s"))};
        const double end = arc.at("end_tt_s");
        const a::CsmEphemeris eph(v, v.epoch_tt_s, end, env);
        double worst = 0.0;
        for (const auto& sample : arc.at("samples")) {
            const a::StateVector s = eph.central_state_brcs(sample.at("tt_s"));
            const double d = (s.r_km - to_vector(sample.at("r_km"))).norm();
            worst = std::max(worst, d);
            EXPECT_LE(d, cm_km) << "at " << sample.at("tt_s");
        }
        std::cout << arc.at("name").get<std::string>() << ": worst difference from the fixture "
                  << worst * 1e3 << " m\n";
    }
}

TEST(Predictor, FiniteDifferenceStateTransitionMatrix) {
    // Two-body: Phi from the predictor's perturbed ephemerides against central differences of the
    // Kepler solution (an independent propagation); then, with the full force model, Phi must be
    // symplectic (the flow is Hamiltonian): Phi' J Phi = J.
    a::PredictorSettings two_body;
    two_body.forces = a::ForceModelOptions::two_body();
    const a::CsmVector v = translunar_vector();
    const double t = v.epoch_tt_s + 20 * hour;
    const a::PerturbedEphemerides fd(v, v.epoch_tt_s, t, {}, two_body);
    const Eigen::Matrix<double, 6, 6> phi = fd.state_transition(t);
    Eigen::Matrix<double, 6, 6> kepler_phi;
    for (int i = 0; i < 6; ++i) {
        a::StateVector plus = v.brcs, minus = v.brcs;
        (i < 3 ? plus.r_km[i] : plus.v_km_s[i - 3]) += fd.step(i);
        (i < 3 ? minus.r_km[i] : minus.v_km_s[i - 3]) -= fd.step(i);
        const a::StateVector kp = kepler(plus, sh::constants::gm_earth_km3_s2, t - v.epoch_tt_s);
        const a::StateVector km = kepler(minus, sh::constants::gm_earth_km3_s2, t - v.epoch_tt_s);
        kepler_phi.col(i).head<3>() = (kp.r_km - km.r_km) / (2 * fd.step(i));
        kepler_phi.col(i).tail<3>() = (kp.v_km_s - km.v_km_s) / (2 * fd.step(i));
    }
    EXPECT_LE((phi - kepler_phi).norm(), fd_state_transition * kepler_phi.norm());
    const a::PerturbedEphemerides full(v, v.epoch_tt_s, t, sh::test::bundled_environment());
    const Eigen::Matrix<double, 6, 6> p = full.state_transition(t);
    Eigen::Matrix<double, 6, 6> j = Eigen::Matrix<double, 6, 6>::Zero();
    j.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity();
    j.bottomLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
    const double symplectic_error = (p.transpose() * j * p - j).norm() / (p.norm() * p.norm());
    std::cout << "FD state transition: vs Kepler " << (phi - kepler_phi).norm() / kepler_phi.norm()
              << " relative; symplectic defect " << symplectic_error << "\n";
    EXPECT_LT(symplectic_error, symplectic_defect);
    // Halving the steps changes Phi by the O(step^2) truncation only.
    const a::PerturbedEphemerides half(v, v.epoch_tt_s, t, sh::test::bundled_environment(), {}, 5e-3, 5e-6);
    EXPECT_LE((half.state_transition(t) - p).norm(), fd_state_transition * p.norm());
}

TEST(Predictor, ForceModelFromItsThirdBodiesIsTheSameToTheBit) {
    // What the predictor keeps of a time (third_bodies) gives the acceleration and the gradient
    // that the time itself gives, for each combination of third bodies, Earth- and Moon-centred.
    const auto& env = sh::test::bundled_environment();
    const double t = epoch_1968 + 7 * hour;
    for (const a::Body body : {a::Body::earth, a::Body::moon}) {
        for (const bool sun : {false, true}) {
            for (const bool other : {false, true}) {
                a::ForceModelOptions options;
                options.sun = sun;
                options.other_body = other;
                const a::ForceModel forces(body, options, a::body_pole_brcs(body, env.brcs_from_gcrs, t),
                                           env.ephemeris, env.brcs_from_gcrs);
                const a::ForceModel::ThirdBodies bodies = forces.third_bodies(t);
                EXPECT_EQ(bodies.size, static_cast<std::size_t>(sun) + static_cast<std::size_t>(other));
                const Eigen::Vector3d r = Eigen::Vector3d(0.6, -0.48, 0.64) * 20000.0;
                const Eigen::Vector3d a_t = forces.acceleration(t, r), a_b = forces.acceleration(bodies, r);
                const auto [a2_t, g_t] = forces.acceleration_and_gradient(t, r);
                const auto [a2_b, g_b] = forces.acceleration_and_gradient(bodies, r);
                for (int i = 0; i < 3; ++i) {
                    EXPECT_EQ(a_t[i], a_b[i]);
                    EXPECT_EQ(a2_t[i], a2_b[i]);
                    for (int j = 0; j < 3; ++j) EXPECT_EQ(g_t(i, j), g_b(i, j));
                }
            }
        }
    }
}

TEST(Predictor, GravityGradientAgainstCentralDifferences) {
    // G = d(acceleration)/dr of the full force model (point mass, zonals, Sun and Moon or Earth)
    // against central differences of the acceleration, Earth and Moon, low orbit to cislunar.
    const auto& env = sh::test::bundled_environment();
    for (const a::Body body : {a::Body::earth, a::Body::moon}) {
        const double t = epoch_1968 + 5 * hour;
        const a::ForceModel forces(body, {}, a::body_pole_brcs(body, env.brcs_from_gcrs, t), env.ephemeris,
                                   env.brcs_from_gcrs);
        const double radius = body == a::Body::earth ? 6378.0 : 1738.0;
        for (const double range : {1.05, 3.0, 40.0}) {
            const Eigen::Vector3d r = Eigen::Vector3d(0.6, -0.48, 0.64).normalized() * radius * range;
            const Eigen::Matrix3d g = forces.gravity_gradient(t, r);
            Eigen::Matrix3d fd;
            const double step = 1e-3 * r.norm() * 1e-3;  // truncation (step/r)^2 ~ 1e-12, rounding 1e-10
            for (int i = 0; i < 3; ++i) {
                Eigen::Vector3d plus = r, minus = r;
                plus[i] += step;
                minus[i] -= step;
                fd.col(i) = (forces.acceleration(t, plus) - forces.acceleration(t, minus)) / (2 * step);
            }
            EXPECT_LE((g - fd).norm(), tol::finite_difference * g.norm())
                << a::to_string(body) << " at " << range << " radii";
            // The zonal part alone is traceless (Laplace's equation outside the body) and
            // symmetric (a gradient of a potential).
            const Eigen::Matrix3d z =
                a::zonal_gradient(forces.field(), 4 < static_cast<int>(forces.field().j.size()) ? 4 : 2, r,
                                  a::body_pole_brcs(body, env.brcs_from_gcrs, t));
            EXPECT_LE(std::fabs(z.trace()), tol::few_roundings * 10 * z.norm());
            EXPECT_LE((z - z.transpose()).norm(), tol::few_roundings * 10 * z.norm());
        }
    }
}

TEST(Predictor, VariationalStateTransitionMatrix) {
    // Phi from the variational equations: two-body against central differences of the closed-form
    // Kepler solution; full force model against the finite-difference Phi of perturbed
    // trajectories, symplectic (Phi' J Phi = J) and with det Phi = 1; Phi(t0) = I.
    const a::CsmVector v = translunar_vector();
    const double t = v.epoch_tt_s + 20 * hour;
    Eigen::Matrix<double, 6, 6> j = Eigen::Matrix<double, 6, 6>::Zero();
    j.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity();
    j.bottomLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();

    a::PredictorSettings two_body;
    two_body.forces = a::ForceModelOptions::two_body();
    two_body.state_transition = true;
    const a::CsmEphemeris kepler_arc(v, v.epoch_tt_s, t, {}, two_body);
    const Eigen::Matrix<double, 6, 6> phi_2b = kepler_arc.state_transition(t);
    Eigen::Matrix<double, 6, 6> kepler_phi;
    const double steps[6] = {1e-2, 1e-2, 1e-2, 1e-5, 1e-5, 1e-5};
    for (int i = 0; i < 6; ++i) {
        a::StateVector plus = v.brcs, minus = v.brcs;
        (i < 3 ? plus.r_km[i] : plus.v_km_s[i - 3]) += steps[i];
        (i < 3 ? minus.r_km[i] : minus.v_km_s[i - 3]) -= steps[i];
        const a::StateVector kp = kepler(plus, sh::constants::gm_earth_km3_s2, t - v.epoch_tt_s);
        const a::StateVector km = kepler(minus, sh::constants::gm_earth_km3_s2, t - v.epoch_tt_s);
        kepler_phi.col(i).head<3>() = (kp.r_km - km.r_km) / (2 * steps[i]);
        kepler_phi.col(i).tail<3>() = (kp.v_km_s - km.v_km_s) / (2 * steps[i]);
    }
    EXPECT_LE((phi_2b - kepler_phi).norm(), fd_state_transition * kepler_phi.norm());
    // At the epoch: I, to the dense output's fit (the Chebyshev series of the first step).
    EXPECT_LE((kepler_arc.state_transition(v.epoch_tt_s) - Eigen::Matrix<double, 6, 6>::Identity()).norm(),
              epoch_identity);

    a::PredictorSettings full;
    full.state_transition = true;
    const a::CsmEphemeris arc(v, v.epoch_tt_s, t, sh::test::bundled_environment(), full);
    const a::PerturbedEphemerides fd(v, v.epoch_tt_s, t, sh::test::bundled_environment());
    const a::CsmEphemeris plain(v, v.epoch_tt_s, t, sh::test::bundled_environment());
    for (const double at : {v.epoch_tt_s + 1 * hour, v.epoch_tt_s + 7.3 * hour, t}) {
        const Eigen::Matrix<double, 6, 6> phi = arc.state_transition(at);
        const Eigen::Matrix<double, 6, 6> fd_phi = fd.state_transition(at);
        EXPECT_LE((phi - fd_phi).norm(), fd_state_transition * fd_phi.norm()) << (at - v.epoch_tt_s) / hour;
        const double symplectic_error = (phi.transpose() * j * phi - j).norm() / (phi.norm() * phi.norm());
        EXPECT_LT(symplectic_error, symplectic_defect);
        EXPECT_NEAR(phi.determinant(), 1.0, symplectic_defect * phi.norm());
        // The trajectory integrated with Phi is the trajectory integrated alone, to the
        // integrator's tolerance (the steps differ).
        EXPECT_LE((arc.central_state_brcs(at).r_km - plain.central_state_brcs(at).r_km).norm(), cm_km);
    }
    std::cout << "variational Phi: vs Kepler " << (phi_2b - kepler_phi).norm() / kepler_phi.norm()
              << " relative; vs finite differences "
              << (arc.state_transition(t) - fd.state_transition(t)).norm() / fd.state_transition(t).norm()
              << "; " << arc.evaluations() << " evaluations with Phi\n";
    // Without the setting there is no Phi.
    EXPECT_THROW((void)plain.state_transition(t), sh::Error);
}
