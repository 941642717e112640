#pragma once
/// @file measurement_model.hpp
/// The interface between a measurement model and the iterative Bayes estimator
/// (bayes_estimator.hpp): the model names the parameters of the state, and for each of its
/// measurements gives, at a state, the computed value, the residual and the row of partials.
/// The star-horizon model (star_horizon_model.hpp) is one; any other plugs in the same way
/// (examples/line_fit.cpp fits a straight line).
///
/// N is the state's dimension, fixed at compile time where speed matters (the star-horizon
/// model's 2), or Eigen::Dynamic.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace starhorizon::estimation {

/// A parameter of the state.
struct Parameter {
    std::string name;    ///< for machines: "h", "bias"
    std::string symbol;  ///< for messages: "h", "bT"
    std::string unit;    ///< "km", "mrad"
};

template <int N>
using Vector = Eigen::Matrix<double, N, 1>;
template <int N>
using Matrix = Eigen::Matrix<double, N, N>;
template <int N>
using Row = Eigen::Matrix<double, 1, N>;

/// One measurement at a state.
template <int N>
struct Evaluation {
    double computed = 0.0;  ///< the model's value of the measurement (the measurement's unit)
    double residual = 0.0;  ///< measured - computed
    Row<N> partials;        ///< d computed / d x, one a parameter (measurement unit / parameter unit)
};

/// A measurement model: size() measurements of a state of parameters().size() parameters.
template <int N>
class MeasurementModel {
public:
    virtual ~MeasurementModel() = default;

    /// The state's parameters, in order (their count is N when N is fixed).
    [[nodiscard]] virtual std::vector<Parameter> parameters() const = 0;

    /// The number of measurements.
    [[nodiscard]] virtual std::size_t size() const = 0;

    /// Measurement j's weight scale factor K_j >= 0: its weight is K_j / sigma^2 (sigma the
    /// estimator's sigma of a measurement of K = 1); 0 carries the measurement without using it.
    [[nodiscard]] virtual double weight_scale(std::size_t j) const = 0;

    /// What one measurement is called in messages ("mark": "no marks used").
    [[nodiscard]] virtual std::string measurement_name() const { return "measurement"; }

    /// The unit of the measurements and their residuals ("mrad"), for messages.
    [[nodiscard]] virtual std::string measurement_unit() const { return ""; }

    /// Measurement j at state x: its computed value, its residual and its partials.
    /// @throws Error when the model cannot be evaluated there (e.g. a star occulted): the
    ///     estimator reports the reason for that measurement and leaves it out of that iterate.
    virtual void evaluate(const Vector<N>& x, std::size_t j, Evaluation<N>& out) const = 0;
};

}  // namespace starhorizon::estimation
