#!/usr/bin/env bash
# The demo: runs the main job on data the repository carries. Called by `make demo`.
set -euo pipefail
BUILD=${1:-build}
"$BUILD"/apps/dsc/dsc info
