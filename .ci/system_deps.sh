#!/usr/bin/env bash
# System packages the test suite needs beyond Python (Debian/Ubuntu, apt-get, as root):
#   - a C compiler (the FMU is compiled at export time) and cmake (rebuilding an FMU from its shipped sources),
#   - valgrind (memcheck of a small C driver that loads the FMU),
#   - the TBB runtime that ecospy's native library (a second FMI importer, a test dependency) links against.
# Installs only what is missing; idempotent. The Python test dependencies come with pip install -e '.[test]'.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

need=()
command -v cc >/dev/null 2>&1 || need+=(gcc libc6-dev)
command -v cmake >/dev/null 2>&1 || need+=(cmake)
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
ldconfig -p | grep -q 'libtbb\.so\.12' || need+=(libtbb12)
if [ "${#need[@]}" -gt 0 ]; then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
