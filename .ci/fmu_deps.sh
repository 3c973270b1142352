#!/usr/bin/env bash
# System and Python packages the FMU tests need, beyond the project's own dependencies:
#   - a C compiler (the FMU is compiled at export time) and cmake (rebuilding it from its shipped sources),
#   - valgrind (memcheck of a small C driver that loads the FMU),
#   - two FMI importers that are not FMPy: libcosimpy (libcosim, FMI 2.0 CS) and ecospy (Vico/ecos, CS),
#     and the TBB runtime that ecospy's native library links against.
# Run it with the project's venv active (.ci/run does); it is idempotent.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

need=()
command -v cc >/dev/null 2>&1 || need+=(gcc libc6-dev)
command -v cmake >/dev/null 2>&1 || need+=(cmake)
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
ldconfig -p 2>/dev/null | grep 'libtbb\.so\.12' >/dev/null || need+=(libtbb12)
if [ "${#need[@]}" -gt 0 ]; then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

python -m pip install -q libcosimpy ecospy
