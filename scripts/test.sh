#!/usr/bin/env bash
# Runs every test of the workspace. Installs Mesa's OSMesa (the reference OpenGL) when missing:
# the reference tests compare against it live and fail without it.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! ldconfig -p 2>/dev/null | grep -q 'libOSMesa\.so\.8'; then
    echo "installing libosmesa6 (Mesa llvmpipe through OSMesa, the reference OpenGL)"
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libosmesa6
fi

cargo test --workspace --release "$@"
