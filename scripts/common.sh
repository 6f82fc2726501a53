# Shared by run.sh and test.sh: install what is missing, configure and build.
# shellcheck shell=bash
set -euo pipefail

COTILT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
COTILT_BUILD="${COTILT_BUILD:-$COTILT_ROOT/build/release}"

cotilt_install_packages() {
    local wanted missing=()
    mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$COTILT_ROOT/scripts/packages.txt" | grep -v '^$')
    for p in "${wanted[@]}"; do
        if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
            missing+=("$p")
        fi
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "cotilt: installing missing Debian packages: ${missing[*]}" >&2
    local sudo=()
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null; then sudo=(sudo); else
            echo "cotilt: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
        fi
    fi
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
}

cotilt_build() {
    # COTILT_CMAKE_ARGS: further cache settings (test.sh: warnings as errors).
    # shellcheck disable=SC2086
    cmake -S "$COTILT_ROOT" -B "$COTILT_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        ${COTILT_CMAKE_ARGS:-} >/dev/null
    cmake --build "$COTILT_BUILD" "$@"
}
