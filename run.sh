#!/usr/bin/env bash
# Install missing packages, build (Release, Ninja) and start the main job:
# the GUI where a display exists, otherwise a headless exp1 study with a
# simulated partner. Extra arguments go to the program that is started.
source "$(dirname "$0")/scripts/common.sh"
cotilt_install_packages
cotilt_build
bin="$COTILT_BUILD/bin"
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ -x "$bin/cotilt" ]; then
    exec "$bin/cotilt" "$@"
fi
if [ -x "$bin/cotilt-run" ]; then
    out="${COTILT_OUT:-$COTILT_ROOT/out/run-$(date +%Y%m%d-%H%M%S)}"
    mkdir -p "$out"
    echo "cotilt: no display; running the exp1 protocol headless with a simulated partner." >&2
    echo "cotilt: database: $out/study.sqlite   CSVs: $out/csv/" >&2
    exec "$bin/cotilt-run" --protocol exp1 --partner intermediate --seed 1 \
        --db "$out/study.sqlite" --csv-dir "$out/csv" "$@"
fi
echo "cotilt: the headless study runner is not built yet; running the tray benchmark instead." >&2
exec "$bin/cotilt-bench" sim "$@"
