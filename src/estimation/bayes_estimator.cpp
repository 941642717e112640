// The estimator's instances the library uses (bayes_estimator.hpp): the star-horizon state's 2
// parameters, and a state of any size. A model of another fixed size instantiates its own.
#include "starhorizon/estimation/bayes_estimator.hpp"

namespace starhorizon::estimation {

template class BayesEstimator<2>;
template class BayesEstimator<Eigen::Dynamic>;

}  // namespace starhorizon::estimation
