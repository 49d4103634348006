# SPDX-License-Identifier: BSD-3-Clause
# Shared by scripts/demo, scripts/test and scripts/bench: install what is missing,
# configure and build. Source it; do not run it.
set -euo pipefail

TSM_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TSM_JOBS=${TSM_JOBS:-2}

# Debian 12 packages the build and the tests need.
TSM_PACKAGES=(cmake make g++ libeigen3-dev libcli11-dev nlohmann-json3-dev libyaml-cpp-dev catch2
              libbenchmark-dev liblbfgspp-dev liborocos-kdl-dev help2man python3 python3-jsonschema python3-yaml
              python3-sklearn python3-numpy pybind11-dev python3-pybind11 python3-pytest groff-base gnuplot-nox
              slurmctld slurmd slurm-client munge ccache)
# (slurm and munge: tests/slurm runs the batch experiments as a Slurm job array on a
# one-node cluster it starts itself; no daemon is started by installing them here.)

# The main job needs nothing more (the plots' gnuplot is tested, so it is above).
TSM_DEMO_PACKAGES=()

# The sanitizer build (scripts/test's second pass): -O1 with line tables (-g1), the
# usual setting for ASan: readable reports, a shorter build than -O2 -g. The line
# tables name files relative to the source tree (-fdebug-prefix-map), so that ccache
# (below) serves a fresh clone elsewhere from an earlier clone's objects.
TSM_SANITIZE_OPTIONS=(-DTSM_TESTS=ON -DTSM_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
                      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -fdebug-prefix-map=$TSM_ROOT=.")

# tsm_install_missing [extra packages...]
tsm_install_missing() {
  local missing=() p
  for p in "${TSM_PACKAGES[@]}" "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ]; then
    echo "tsm: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "tsm: missing Debian packages: ${missing[*]}" >&2
    echo "tsm: install them with:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
    exit 1
  fi
}

# tsm_build DIR [cmake options...]
# Compiles through ccache (Debian's, above) unless TSM_CCACHE=0: a rebuild of sources
# already compiled, in this tree or in another clone (CCACHE_BASEDIR makes the paths
# relative to the tree), takes seconds instead of minutes. The cache is ccache's own
# (~/.cache/ccache, at most 5 GB); results are the compiler's, byte for byte.
tsm_build() {
  local dir=$1
  shift
  local launcher=()
  if [ "${TSM_CCACHE:-1}" != 0 ] && command -v ccache >/dev/null; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    export CCACHE_BASEDIR=$TSM_ROOT
  fi
  cmake -S "$TSM_ROOT" -B "$dir" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
  cmake --build "$dir" -j "$TSM_JOBS"
}
