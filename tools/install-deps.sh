#!/usr/bin/env bash
# Installs the Debian packages starhorizon builds and tests with, and only those that are missing.
# Does nothing (and needs no network) when everything is already installed.
#   tools/install-deps.sh          the build and test dependencies
#   tools/install-deps.sh --fuzz   clang and libFuzzer's runtime, for `make fuzz`
#   tools/install-deps.sh --lint   clang-format and clang-tidy, for `make lint`
#   tools/install-deps.sh --python what the Python package's build and tests need beyond pip:
#                                  Python's venv and headers where the python3 found lacks them,
#                                  and Chromium (the HTML report's browser test)
set -euo pipefail

if [ "${1:-}" = "--fuzz" ]; then
  # clang (the clang/clang++ names) and libclang-rt-14-dev, which holds libclang_rt.fuzzer and
  # which clang-14 only recommends.
  packages=(clang libclang-rt-14-dev)
elif [ "${1:-}" = "--lint" ]; then
  # clang-tidy 22 (Debian bookworm-security): it skips the system headers' code (make lint 5 min, 8.4 with 14).
  packages=(clang-format clang-tidy-22)
elif [ "${1:-}" = "--python" ]; then
  packages=(chromium)
  python=${PYTHON:-python3}
  if ! command -v "$python" >/dev/null 2>&1; then
    packages+=(python3 python3-venv python3-dev)
  else
    "$python" -c 'import venv, ensurepip' 2>/dev/null || packages+=(python3-venv)
    "$python" -c 'import os, sysconfig; assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))' \
      2>/dev/null || packages+=(python3-dev)
  fi
else
packages=(
  cmake g++ make pkg-config
  libeigen3-dev        # linear algebra (geometry core)
  libgeographiclib-dev # ellipsoids, geodetic conversions, spherical harmonics
  liberfa-dev          # time scales, precession-nutation, sidereal time, star space motion
  libboost-dev         # Boost.Odeint (predictor integration)
  libcli11-dev         # command-line arguments
  nlohmann-json3-dev   # JSON output and test fixtures
  nettle-dev           # SHA-256 of the bundled data (GNU Nettle; check-ephemeris)
  libfmt-dev           # report and message formatting (the fmt library)
  libgtest-dev libgmock-dev # unit tests
  libbenchmark-dev     # benchmarks
)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=()
if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
