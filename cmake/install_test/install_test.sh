#!/usr/bin/env bash
# ctest vilc_install_test (label slow): installs the build tree into a
# temporary prefix and checks that
#   - the prefix has the program, the configurations, the public headers
#     (not the test helpers) and the CMake package;
#   - a project outside the tree builds against it with find_package(vilc)
#     and vilc::odometry, and its result is right (consumer/consumer.cc);
#   - the installed vilc, moved with its prefix and run from another
#     directory, reads the configurations of that prefix, and
#     VILC_CONFIG_DIR overrides them.
# Usage: install_test.sh BUILD_DIR CXX_COMPILER [LAUNCHER] [CXX_FLAGS]
set -euo pipefail
build=$1 cxx=$2 launcher=${3:-} cxx_flags=${4:-}
consumer_src="$(cd "$(dirname "$0")" && pwd)/consumer"
work=$(mktemp -d "${TMPDIR:-/tmp}/vilc_install_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
unset VILC_CONFIG_DIR

fail() { echo "install_test: FAILED: $*" >&2; exit 1; }
# Width x height of a PNG from its IHDR chunk (bytes 16-23, big-endian).
png_size() {
  local b
  read -r -a b < <(od -An -tu1 -j16 -N8 "$1")
  echo "$(( (b[0] << 24) | (b[1] << 16) | (b[2] << 8) | b[3] ))x$(( (b[4] << 24) | (b[5] << 16) | (b[6] << 8) | b[7] ))"
}

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in bin/vilc share/vilc/configs/scenarios/thesis.yaml share/vilc/configs/cameras/photonfocus.yaml \
         include/vilc/odometry/pose_solver.h include/vilc/util/config_dir.h \
         lib/libvilc_odometry.a lib/cmake/vilc/vilcConfig.cmake lib/cmake/vilc/vilcConfigVersion.cmake \
         lib/cmake/vilc/vilcTargets.cmake; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
if find "$prefix/include" -name '*_testing.h' -o -name '*_test.cc' -o -name '*_test_util.h' | grep .; then
  fail "test helpers are installed"
fi
echo "install_test: installed $(wc -l <"$build/install_manifest.txt") files"

cmake -S "$consumer_src" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_CXX_FLAGS="$cxx_flags" >"$work/configure.log" \
  || { cat "$work/configure.log"; fail "find_package(vilc)"; }
cmake --build "$work/consumer" >"$work/build.log" || { cat "$work/build.log"; fail "consumer build"; }
"$work/consumer/vilc_consumer" || fail "consumer result"

# Moved prefix, another working directory: the configurations come from the
# prefix. Its thesis camera is replaced by the 4x4-binned one, so the image
# `vilc sim render` makes with the default camera shows which file was read.
mv "$prefix" "$work/moved"
prefix="$work/moved"
cp "$prefix/share/vilc/configs/cameras/photonfocus_binned4.yaml" \
   "$prefix/share/vilc/configs/cameras/photonfocus.yaml"
mkdir "$work/elsewhere"
cd "$work/elsewhere"
"$prefix/bin/vilc" sim render --waypoint 0 --out image.png >/dev/null
size=$(png_size image.png)
[ "$size" = 512x272 ] || fail "rendered $size, not 512x272: configurations not read from $prefix"
echo "install_test: the moved prefix's vilc rendered $size with its own configurations"

if VILC_CONFIG_DIR="$work/nowhere" "$prefix/bin/vilc" sim render --waypoint 0 --out other.png 2>"$work/err.txt"; then
  fail "VILC_CONFIG_DIR=$work/nowhere was not used"
fi
grep -q "$work/nowhere" "$work/err.txt" || { cat "$work/err.txt"; fail "the error does not name VILC_CONFIG_DIR"; }
echo "install_test: VILC_CONFIG_DIR overrides: $(head -1 "$work/err.txt")"
echo "install_test: ok"
