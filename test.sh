#!/usr/bin/env bash
# Install missing packages, build (Release, Ninja) and run every test.
# Extra arguments go to ctest, e.g. ./test.sh -R sim
source "$(dirname "$0")/scripts/common.sh"
cotilt_install_packages
# CI's build: a warning is an error (docs/architecture.md, "Habits").
COTILT_CMAKE_ARGS="-DCOTILT_WERROR=ON ${COTILT_CMAKE_ARGS:-}" cotilt_build
cd "$COTILT_BUILD"
# GL tests need an X server; give them one when this machine has no display.
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
    exec xvfb-run -a -s "-screen 0 1280x1024x24 -nolisten tcp" ctest --output-on-failure "$@"
fi
exec ctest --output-on-failure "$@"
