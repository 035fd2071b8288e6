#!/bin/bash
# In-process A/B of the engine against an older commit's: both engines linked into one driver
# (the old one's namespace renamed granlift_old), the benchmark bed run on each in turn, so that
# the machine's drift between separate runs (up to 35 % here) falls on both alike.
#
#   bench/ab/ab.sh OLD_COMMIT [--threads N] [--rounds R] [--steps S] [--sizes "TX TY ZCUT ..."]
#
# Sizes are the benchmark bed tiled TX x TY and cut at ZCUT metres (0.08: the whole bed); the
# default is the 16k bed. Each round runs each engine for S steps (at least as many
# particle-steps as the 16k bed in S steps). Prints the median ns per particle-step of each,
# in how many rounds the new one was faster, and whether both followed the same trajectory.
# The working tree is the new engine; builds go to build-ab/ (GRANLIFT_AB_DIR to change it).
set -euo pipefail
if [ $# -lt 1 ] || [ "${1#-}" != "$1" ]; then
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
old=$1
shift
threads=1 rounds=9 steps=200 sizes="1 1 0.08"
while [ $# -gt 0 ]; do
  case $1 in
    --threads) threads=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --sizes) sizes=$2; shift 2 ;;
    *) echo "ab.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
work=${GRANLIFT_AB_DIR:-$root/build-ab}
git -C "$root" rev-parse --verify --quiet "$old^{commit}" > /dev/null ||
  { echo "ab.sh: '$old' is not a commit" >&2; exit 1; }
rm -rf "$work/old-src"
mkdir -p "$work/old-src"
git -C "$root" archive "$old" | tar -x -C "$work/old-src"
echo "ab.sh: building the engine of $(git -C "$root" rev-parse --short "$old") and of the working tree" >&2
cmake -S "$work/old-src" -B "$work/old-build" -DCMAKE_BUILD_TYPE=Release \
  -DGRANLIFT_BUILD_TESTS=OFF -DGRANLIFT_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="-Dgranlift=granlift_old" > "$work/old-cmake.log"
cmake --build "$work/old-build" --target granlift_engine -j"$(nproc)" > "$work/old-build.log"
cmake -S "$root" -B "$work/new-build" -DCMAKE_BUILD_TYPE=Release \
  -DGRANLIFT_BUILD_TESTS=OFF -DGRANLIFT_BUILD_BENCHMARKS=OFF > "$work/new-cmake.log"
cmake --build "$work/new-build" --target granlift_engine -j"$(nproc)" > "$work/new-build.log"
flags=(-O3 -DNDEBUG -std=c++20 -fopenmp -ffp-contract=off -fno-math-errno
       -isystem /usr/include/hdf5/serial)
here=$root/bench/ab
g++ "${flags[@]}" -Dgranlift=granlift_old -DSIDE=old -I"$work/old-src/src" \
  -c "$here/side.cpp" -o "$work/side_old.o"
g++ "${flags[@]}" -DSIDE=new -I"$root/src" -c "$here/side.cpp" -o "$work/side_new.o"
g++ "${flags[@]}" "$here/main.cpp" "$work/side_old.o" "$work/side_new.o" \
  "$work/old-build/libgranlift_engine.a" "$work/new-build/libgranlift_engine.a" \
  -lfmt -ltomlplusplus -lhdf5_serial -o "$work/ab"
# The bench bed, made by the working tree's granlift (once; cached in its build folder).
cmake --build "$work/new-build" --target granlift -j"$(nproc)" > "$work/new-build-app.log"
bed=$work/bench-bed.csv
"$work/new-build/granlift" bench-bed --out "$bed" > /dev/null
# shellcheck disable=SC2086
"$work/ab" "$bed" "$steps" "$rounds" "$threads" $sizes
