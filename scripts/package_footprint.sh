#!/usr/bin/env bash
# scripts/package_footprint.sh PKG...: how many Debian packages PKG... pull in beyond the toolchain
# (build-essential, cmake, pkg-config) through Depends / Pre-Depends, and their installed size.
# docs/install.md lists what it printed for each configuration.
set -euo pipefail
closure() {
  apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces \
    --no-enhances "$@" 2>/dev/null | grep -v "^ " | grep -v "^<" | sort -u
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
closure build-essential cmake pkg-config > "$tmp/base"
closure "$@" > "$tmp/set"
comm -23 "$tmp/set" "$tmp/base" > "$tmp/extra"
kb=0
while read -r p; do
  s=$(dpkg-query -W -f='${Installed-Size}' "$p" 2>/dev/null ||
      apt-cache show --no-all-versions "$p" 2>/dev/null | awk '/^Installed-Size/{print $2; exit}')
  kb=$((kb + ${s:-0}))
done < "$tmp/extra"
echo "$(wc -l < "$tmp/extra") packages, $((kb / 1024)) MB"
