#include "starhorizon/version.hpp"

namespace starhorizon {

std::string version() {
    return STARHORIZON_VERSION;
}

}  // namespace starhorizon
