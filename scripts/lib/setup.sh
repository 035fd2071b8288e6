# shellcheck shell=bash
# Shared install + build steps for scripts/test and scripts/demo. Source it, then call the
# functions; it does nothing when sourced. Works from any working directory.
#
#   granlift_install_packages   Debian packages the build, the tests, the fuzzing (clang with
#                               libFuzzer, scripts/fuzz) and the plotting need
#   granlift_build [cmake args] configure (Release, portable) into build/ and compile
#   granlift_setup [cmake args] both, in that order
#
# Environment:
#   GRANLIFT_TEST_PACKAGES=1  also install the test-only packages (GRANLIFT_TEST_APT_PACKAGES)
#   GRANLIFT_SKIP_APT=1    never call apt-get (e.g. a machine set up by hand)
#   GRANLIFT_FORCE_APT=1   call apt-get even when every package is already installed
#   GRANLIFT_BUILD_DIR     build folder (default: <repo>/build)

GRANLIFT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
GRANLIFT_BUILD_DIR="${GRANLIFT_BUILD_DIR:-$GRANLIFT_ROOT/build}"

# Debian 12 (bookworm) package names.
GRANLIFT_APT_PACKAGES=(
  build-essential cmake g++ libomp-dev
  libcli11-dev libtomlplusplus-dev libfmt-dev libspdlog-dev nlohmann-json3-dev libhdf5-dev
  libxsimd-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy python3-matplotlib python3-h5py
  ca-certificates
)
# Only the tests need these (scripts/test and scripts/fuzz set GRANLIFT_TEST_PACKAGES=1): clang
# and its libFuzzer runtime (a Recommends of clang-14, hence listed), ParaView's Python module and
# a virtual X server for the check that ParaView opens and renders a study's output.
# The SLURM test (tests/slurm) needs slurm-wlm and munge for its throwaway one-node cluster; the
# report test opens the report page in headless chromium. The MPI layer (src/granlift/parallel)
# and its tests under mpirun need OpenMPI (libopenmpi-dev, openmpi-bin); the engine and
# `granlift` build without it.
GRANLIFT_TEST_APT_PACKAGES=(clang libclang-rt-14-dev python3-paraview xvfb slurm-wlm munge chromium
                            libopenmpi-dev openmpi-bin)
if [[ "${GRANLIFT_TEST_PACKAGES:-0}" == 1 ]]; then
  GRANLIFT_APT_PACKAGES+=("${GRANLIFT_TEST_APT_PACKAGES[@]}")
fi

granlift_log() {
  printf '[granlift] %s\n' "$*" >&2
}

# Prints the packages of GRANLIFT_APT_PACKAGES that dpkg does not report as installed.
granlift_missing_packages() {
  local pkg status
  for pkg in "${GRANLIFT_APT_PACKAGES[@]}"; do
    status="$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)"
    [[ "$status" == "install ok installed" ]] || printf '%s\n' "$pkg"
  done
}

granlift_install_packages() {
  if [[ "${GRANLIFT_SKIP_APT:-0}" == 1 ]]; then
    granlift_log "GRANLIFT_SKIP_APT=1: not installing Debian packages"
    return 0
  fi
  if ! command -v apt-get >/dev/null 2>&1; then
    granlift_log "note: no apt-get here; install the equivalents of: ${GRANLIFT_APT_PACKAGES[*]}"
    return 0
  fi
  if [[ "$(id -u)" -ne 0 ]]; then
    granlift_log "note: not root, so not calling apt-get; if the build fails, run as root:"
    granlift_log "  apt-get update && apt-get install -y --no-install-recommends ${GRANLIFT_APT_PACKAGES[*]}"
    return 0
  fi
  local missing
  missing="$(granlift_missing_packages)"
  if [[ -z "$missing" && "${GRANLIFT_FORCE_APT:-0}" != 1 ]]; then
    granlift_log "all ${#GRANLIFT_APT_PACKAGES[@]} Debian packages already installed"
    return 0
  fi
  if [[ -n "$missing" ]]; then
    granlift_log "installing Debian packages (missing: $(tr '\n' ' ' <<<"$missing"))"
  fi
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    "${GRANLIFT_APT_PACKAGES[@]}"
}

granlift_build() {
  local jobs
  jobs="$(nproc 2>/dev/null || echo 2)"
  granlift_log "configuring into $GRANLIFT_BUILD_DIR"
  cmake -S "$GRANLIFT_ROOT" -B "$GRANLIFT_BUILD_DIR" \
    -DCMAKE_BUILD_TYPE=Release -DGRANLIFT_NATIVE=OFF "$@"
  granlift_log "building with $jobs jobs"
  cmake --build "$GRANLIFT_BUILD_DIR" -j "$jobs"
}

granlift_setup() {
  granlift_install_packages
  granlift_build "$@"
}
