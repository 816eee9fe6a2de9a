#!/bin/sh
# BUILD=<build dir> SRC=<source dir> install_consumer.sh: install, move the prefix, use it.
set -u
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
unset DSC_MODEL DSC_DATA

cmake --install "$BUILD" --prefix "$T/first" > "$T/install.log" || { cat "$T/install.log"; fail "cmake --install"; }
mv "$T/first" "$T/prefix"  # nothing may refer to where the tree was installed
P="$T/prefix"
for f in bin/dsc include/dsc/dsc_method.hpp include/dsc/resources.hpp lib/libdsc_model.a \
         lib/cmake/dsc/dscConfig.cmake lib/pkgconfig/dsc.pc share/dsc/models/dsc-default.dscm \
         share/dsc/data/kitti/sequences/07/poses.txt share/dsc/data/kitti/ssc_pairs/neg_100/07.txt; do
  [ -e "$P/$f" ] || fail "not installed: $f"
done
[ ! -e "$P/include/dsc/simulator.hpp" ] || fail "the simulator's header belongs to the tool, not the library"

# A scan rendered by the installed tool along the shipped trajectory of 07 (no data beside it).
mkdir "$T/run" && cd "$T/run" || exit 1
"$P/bin/dsc" simulate --sequence "$P/share/dsc/data/kitti/sequences/07" --frames 0:2 --out "$T/sim" \
  > /dev/null 2>&1 || fail "simulate"
SCAN="$T/sim/velodyne/000000.bin"
"$P/bin/dsc" describe --input "$SCAN" --out "$T/cli.dscd" > /dev/null || fail "describe with the shipped model"

# The evaluation protocol from the installed data alone: SSC's list of 07 is found and used.
"$P/bin/dsc" eval --sim 07 --methods sc --stride 25 --no-plots --no-cache --threads 1 --out "$T/eval" \
  > "$T/eval.log" 2>&1 || { tail -5 "$T/eval.log"; fail "eval --sim 07"; }
grep -q "SSC list $P/share/dsc/data/kitti/ssc_pairs/neg_100/07.txt" "$T/eval.log" ||
  { grep "07:" "$T/eval.log"; fail "eval did not use the installed SSC list"; }

# find_package(dsc) + dsc::dsc.
cmake -S "$SRC/examples/consumer" -B "$T/consumer" -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_PREFIX_PATH=$P;$PREFIX_PATH" > "$T/consumer.log" 2>&1 || { cat "$T/consumer.log"; fail "consumer configure"; }
# The package's paths are the moved prefix's (not those of a dependency's config file).
[ -d "$P/share/dsc/models" ] || fail "no model folder $P/share/dsc/models"
grep -q "shipped models in $P/share/dsc/models\$" "$T/consumer.log" ||
  { grep "shipped models" "$T/consumer.log"; fail "find_package(dsc): dsc_MODEL_DIR is not $P/share/dsc/models"; }
cmake --build "$T/consumer" > "$T/consumer-build.log" 2>&1 || { tail -30 "$T/consumer-build.log"; fail "consumer build"; }
# No MODEL argument: DscMethod::default_model_path() finds the install the program was built
# against (dsc::dsc's DSC_INSTALL_SHARE_DIR), run from a folder outside both trees.
mkdir "$T/elsewhere" && cd "$T/elsewhere" || exit 1
"$T/consumer/dsc_consumer" "$SCAN" "" "$T/lib.dscd" > "$T/out.txt" || fail "consumer run"
grep -q "key norm 1.0000" "$T/out.txt" || { cat "$T/out.txt"; fail "consumer: DSC key not unit length"; }
grep -q "best match frame 7 at 0.000000" "$T/out.txt" || { cat "$T/out.txt"; fail "consumer: database lookup"; }
cmp "$T/cli.dscd" "$T/lib.dscd" || fail "library and CLI descriptors differ"

# dsc::dsc_core: the same bytes, and neither LibTorch nor Embree among the libraries it loads
# (where the install has LibTorch, the dsc::dsc consumer shows it does load it).
cmake -S "$SRC/examples/consumer" -B "$T/core-consumer" -DCMAKE_BUILD_TYPE=Release -DDSC_CONSUMER_TARGET=dsc::dsc_core \
  "-DCMAKE_PREFIX_PATH=$P;$PREFIX_PATH" > "$T/core.log" 2>&1 && cmake --build "$T/core-consumer" >> "$T/core.log" 2>&1 ||
  { tail -30 "$T/core.log"; fail "dsc::dsc_core consumer build"; }
"$T/core-consumer/dsc_consumer" "$SCAN" "" "$T/core.dscd" > /dev/null || fail "dsc::dsc_core consumer run"
cmp "$T/cli.dscd" "$T/core.dscd" || fail "dsc::dsc_core consumer and CLI descriptors differ"
ldd "$T/core-consumer/dsc_consumer" > "$T/core.ldd" || fail "ldd of the dsc::dsc_core consumer"
if grep -E "libtorch|libc10|libembree" "$T/core.ldd"; then fail "the dsc::dsc_core consumer loads LibTorch or Embree"; fi
if grep -q "^set(dsc_WITH_TRAINING ON)" "$P/lib/cmake/dsc/dscConfig.cmake"; then
  ldd "$T/consumer/dsc_consumer" | grep -q "libtorch_cpu" || fail "the dsc::dsc consumer of a LibTorch install loads no libtorch_cpu"
fi
# A shared build (-DBUILD_SHARED_LIBS=ON): versioned libraries with SONAMEs, loaded by the
# consumer and the CLI from the moved prefix.
if [ -e "$P/lib/libdsc_core.so" ]; then
  readelf -d "$P/lib/libdsc_core.so" | grep -q "SONAME.*\[libdsc_core\.so\.0\.1\]" || fail "libdsc_core.so: no SONAME libdsc_core.so.0.1"
  ldd "$T/consumer/dsc_consumer" | grep -q "=> $P/lib/libdsc_core\.so\.0\.1 " || fail "the consumer does not load the install's libdsc_core"
  ldd "$P/bin/dsc" | grep -q "=> $P/lib/libdsc_core\.so\.0\.1 " || fail "the CLI does not load the install's libdsc_core"
fi
echo "dsc::dsc_core consumer: $(wc -l < "$T/core.ldd") shared libraries, dsc::dsc consumer: $(ldd "$T/consumer/dsc_consumer" | wc -l)"

# pkg-config.
PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --exists dsc || fail "pkg-config does not know dsc"
# shellcheck disable=SC2046
SHARE=$(PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --variable=datadir dsc)
c++ -std=c++17 -O1 "$SRC/examples/consumer/main.cpp" -DDSC_INSTALL_SHARE_DIR="\"$SHARE\"" \
  $(PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --cflags --libs dsc) \
  -o "$T/pc_consumer" 2> "$T/pc.log" || { tail -20 "$T/pc.log"; fail "pkg-config build"; }
"$T/pc_consumer" "$SCAN" "" "$T/pc.dscd" > /dev/null || fail "pkg-config consumer run"
cmp "$T/cli.dscd" "$T/pc.dscd" || fail "pkg-config consumer descriptors differ"
# The C++ snippets of README.md ("The library") and docs/install.md ("Using the library from
# CMake"), as written, built against the install with find_package(dsc) and run.
snippet() {  # snippet FILE HEADING: the first cpp block after the heading
  awk -v h="$2" '$0 == h {in_s = 1; next} in_s && /^## / {exit} in_s && /^```cpp$/ {code = 1; next}
                 code && /^```$/ {exit} code {print}' "$1"
}
mkdir "$T/snippets" || exit 1
snippet "$SRC/README.md" "## The library" > "$T/snippets/readme.cpp"
snippet "$SRC/docs/install.md" "## Using the library from CMake" > "$T/snippets/install_md.cpp"
grep -q "int main" "$T/snippets/readme.cpp" && grep -q "int main" "$T/snippets/install_md.cpp" || fail "snippets not found"
cat > "$T/snippets/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.18)
project(snippets LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(dsc 0.1 REQUIRED)
foreach(s readme install_md)
  add_executable(${s} ${s}.cpp)
  target_link_libraries(${s} PRIVATE dsc::dsc)
endforeach()
EOF
cmake -S "$T/snippets" -B "$T/snippets/build" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=$P;$PREFIX_PATH" \
  > "$T/snippets.log" 2>&1 && cmake --build "$T/snippets/build" >> "$T/snippets.log" 2>&1 ||
  { tail -30 "$T/snippets.log"; fail "snippets build"; }
"$T/snippets/build/readme" "$SCAN" "$T/sim/velodyne/000001.bin" > "$T/readme.txt" || fail "README snippet run"
grep -q "^similarity -0\.[0-9]*$" "$T/readme.txt" || { cat "$T/readme.txt"; fail "README snippet: no similarity in (-1, 0]"; }
# 32 scans at 1..32 s, all the same: only the last two have an older place outside the 30 s window.
set --
i=0
while [ $i -lt 32 ]; do set -- "$@" "$SCAN"; i=$((i + 1)); done
"$T/snippets/build/install_md" "$@" > "$T/install_md.txt" || fail "install.md snippet run"
[ "$(grep -c " at 0.0000$" "$T/install_md.txt")" -eq 2 ] && [ "$(wc -l < "$T/install_md.txt")" -eq 2 ] ||
  { cat "$T/install_md.txt"; fail "install.md snippet: not two matches at distance 0"; }
echo "install_consumer: ok"
