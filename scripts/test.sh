#!/usr/bin/env bash
# Runs every test of the workspace. Installs what the tests need when missing: Mesa's OSMesa (the
# reference OpenGL; the reference tests compare against it live and fail without it), and Xvfb with
# libX11 and libXtst (the viewer's tests start `softgpu view` under Xvfb and type into it with XTest;
# the viewer loads libX11.so.6 at run time).
set -euo pipefail
cd "$(dirname "$0")/.."

MISSING=()
if ! ldconfig -p 2>/dev/null | grep -q 'libOSMesa\.so\.8'; then
    echo "installing libosmesa6 (Mesa llvmpipe through OSMesa, the reference OpenGL)"
    MISSING+=(libosmesa6)
fi
if ! command -v Xvfb >/dev/null 2>&1 || ! ldconfig -p 2>/dev/null | grep -q 'libX11\.so\.6' \
    || ! ldconfig -p 2>/dev/null | grep -q 'libXtst\.so\.6'; then
    echo "installing xvfb, libx11-6 and libxtst6 (the X server and libraries of the viewer's tests)"
    MISSING+=(xvfb libx11-6 libxtst6)
fi
if [ ${#MISSING[@]} -gt 0 ]; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${MISSING[@]}"
fi

cargo test --workspace --release "$@"
