#!/usr/bin/env bash
# Build the Debian package for other machines: installs missing packages,
# builds in build/package/ (Release, COTILT_ISA=portable, so the programs run
# on any x86-64 processor), then cpack -G DEB. The .deb lands in
# build/package/package/; install it with
#   sudo apt install ./build/package/package/cotilt_<version>_amd64.deb
# (docs/install.md). Extra arguments go to cpack.
COTILT_BUILD="${COTILT_BUILD:-$(cd "$(dirname "$0")" && pwd)/build/package}"
source "$(dirname "$0")/scripts/common.sh"
cotilt_install_packages
cmake -S "$COTILT_ROOT" -B "$COTILT_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCOTILT_ISA=portable >/dev/null
cmake --build "$COTILT_BUILD"
cd "$COTILT_BUILD"
cpack -G DEB "$@"
ls -l "$COTILT_BUILD"/package/cotilt_*.deb
