#!/usr/bin/env bash
# PedNav quick start (README): sets up everything a fresh Debian 12 machine
# lacks, builds, then either opens the review window on a bundled sample walk
# ("run") or runs the whole test suite headless ("test").
#   bash cmake/quickstart.sh run [FILE]   # build and open FILE (default: the parking-loop sample)
#   bash cmake/quickstart.sh test         # build and run every test except benchmarks
#   bash cmake/quickstart.sh bench        # build and run the benchmarks
# Environment: BUILD_DIR (default ./build), PEDNAV_SHARED_DATA (default ../shared/data).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode="${1:-test}"
build="${BUILD_DIR:-$here/build}"
packages=(cmake ninja-build g++ pkg-config qtbase5-dev libqt5serialport5-dev libqt5svg5-dev
          libeigen3-dev libqwt-qt5-dev nlohmann-json3-dev)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "== installing: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

shared="${PEDNAV_SHARED_DATA:-$here/../shared/data}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPEDNAV_SHARED_DATA="$shared"
fi
jobs="$(nproc 2>/dev/null || echo 2)"

case "$mode" in
  run)
    cmake --build "$build" --target pednav pednav-cli -j "$jobs"
    file="${2:-$here/samples/parking-loop/recording.csv}"
    if [ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ -z "${QT_QPA_PLATFORM:-}" ]; then
      out="$build/pednav-screenshot.png"
      echo "== no display: rendering the review window offscreen to $out"
      QT_QPA_PLATFORM=offscreen "$build/app/pednav" --screenshot "$out" "$file"
      echo "== open $out to see it, or run with a display: $build/app/pednav $file"
    else
      exec "$build/app/pednav" "$file"
    fi
    ;;
  test)
    cmake --build "$build" -j "$jobs"
    cd "$build"
    ctest -LE bench --output-on-failure -j "$jobs"
    ;;
  bench)
    cmake --build "$build" -j "$jobs"
    cd "$build"
    ctest -L bench --output-on-failure -V
    ;;
  *)
    echo "usage: bash cmake/quickstart.sh run [FILE] | test | bench" >&2
    exit 1
    ;;
esac
