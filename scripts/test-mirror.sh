#!/usr/bin/env bash
# Lays out the tests' mirror (tests/support/data.rs) from a folder of the recordings:
#   scripts/test-mirror.sh DATA MIRROR
# MIRROR/<OWNER>/<REPO>/<path> holds the catalogue's files as their source repositories
# publish them (links into DATA), served to `terrabench fetch` over loopback HTTP by the
# tests; MIRROR/fixtures/ holds recordings the catalogue does not offer (ROS 2 bags, the
# spectral libraries, textures), read by the importer tests directly.
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 DATA MIRROR" >&2; exit 2; }
data=$(cd "$1" && pwd)
m=$2
mkdir -p "$m/norlab-ulaval/BorealTC/data" "$m/cra-ros-pkg/robot_localization/test" "$m/fixtures"
ln -sfn "$data/vulpi" "$m/norlab-ulaval/BorealTC/data/vulpi"
ln -sfn "$data/bags/husky-robot-localization/test1.bag" "$m/cra-ros-pkg/robot_localization/test/test1.bag"
for d in vulpi-mcap bags spectra textures; do
    ln -sfn "$data/$d" "$m/fixtures/$d"
done
