#!/bin/sh
# SRC=<source dir> PYTHON=<python3> BUILD_MODULE=<folder of the build's module> pip_install.sh:
# `pip wheel --no-build-isolation` of the source tree offline, the wheel installed into a fresh
# venv; its module finds the shipped model and data in the venv and describes as the build's does.
set -u
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
unset DSC_MODEL DSC_DATA PYTHONPATH
"$PYTHON" -c "import ensurepip, setuptools, wheel, numpy" 2> /dev/null ||
  { echo "needs python3-venv, python3-setuptools, python3-wheel and python3-numpy: skipped"; exit 77; }
# A copy of the tree without its build folders: setup.py builds in the tree (build-pip/).
mkdir "$T/src" && (cd "$SRC" && tar cf - --exclude=./build --exclude='./build-*' --exclude=./.git .) |
  (cd "$T/src" && tar xf -) || fail "copy of the source tree"
"$PYTHON" -m venv --system-site-packages "$T/venv" || fail "venv"
CMAKE_BUILD_PARALLEL_LEVEL=${JOBS:-2} "$T/venv/bin/pip" wheel --no-build-isolation --no-index --no-deps \
  -w "$T/wheel" "$T/src" > "$T/pip.log" 2>&1 || { tail -30 "$T/pip.log"; fail "pip wheel"; }
W=$(ls "$T"/wheel/dsc-*.whl) || fail "no wheel"
"$T/venv/bin/pip" install --no-index "$W" > "$T/install.log" 2>&1 || { cat "$T/install.log"; fail "pip install"; }
echo "wheel $(basename "$W"): $(du -k "$W" | cut -f1) kB"
mkdir "$T/elsewhere" && cd "$T/elsewhere" || exit 1
PROBE='
import sys, numpy as np, dsc
pts = np.random.default_rng(7).normal(size=(30000, 4)).astype(np.float32) * np.float32([15, 15, 1, 0.2])
d = dsc.DSC().describe(pts)
print(dsc.__file__); print(dsc.model_path()); print(dsc.data_dir())
np.save(sys.argv[1], d)
'
"$T/venv/bin/python" -c "$PROBE" "$T/wheel.npy" > "$T/wheel.txt" || fail "import dsc; dsc.DSC() in the venv"
V=$(cd "$T/venv" && pwd -P)
sed -n 1p "$T/wheel.txt" | grep -q "^$V/lib/python3[.0-9]*/site-packages/dsc" || { cat "$T/wheel.txt"; fail "module not in the venv"; }
[ "$(sed -n 2p "$T/wheel.txt")" = "$V/share/dsc/models/dsc-default.dscm" ] || { cat "$T/wheel.txt"; fail "model not the venv's"; }
[ "$(sed -n 3p "$T/wheel.txt")" = "$V/share/dsc/data" ] && [ -f "$V/share/dsc/data/kitti/sequences/07/poses.txt" ] ||
  { cat "$T/wheel.txt"; fail "data not the venv's"; }
PYTHONPATH="$BUILD_MODULE" "$PYTHON" -c "$PROBE" "$T/build.npy" > /dev/null || fail "the build's module"
"$PYTHON" -c "import sys, numpy as np; sys.exit(0 if np.array_equal(np.load(sys.argv[1]), np.load(sys.argv[2])) else 1)" \
  "$T/wheel.npy" "$T/build.npy" || fail "the wheel's descriptor differs from the build's"
echo "pip_install: ok"
