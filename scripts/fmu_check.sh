#!/bin/bash
# The FMI Compliance Checker (modelica-tools/FMUComplianceChecker, fmuCheck) on every FMU in
# target/fmu: builds it into target/fmucheck from the sources of the two repositories (cloned
# from GitHub, or from local clones given as arguments) with FMI Library 2.0.3 (the version it
# pins) and cmake from PyPI, then checks each FMU (2 s at 10 ms steps) and fails if any log
# reports a warning or an error, or no summary.
#
# Usage: scripts/fmu_check.sh [CHECKER_GIT FMIL_GIT]
#   the two git sources (URLs or local clones; default: the GitHub repositories)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FCC_GIT=${1:-https://github.com/modelica-tools/FMUComplianceChecker}
FMIL_GIT=${2:-https://github.com/modelon-community/fmi-library}
B=$ROOT/target/fmucheck
CHECK=$B/install/fmuCheck.linux64
mkdir -p "$B"
if [ ! -x "$CHECK" ]; then
  cd "$B"
  rm -rf fcc-src fmil-src fmil-build fcc-build
  git clone -q "$FCC_GIT" fcc-src
  git clone -q "$FMIL_GIT" fmil-src
  git -C fmil-src checkout -q 2.0.3
  [ -x venv/bin/cmake ] || { python3 -m venv venv && venv/bin/pip install -q "cmake<4"; }
  export PATH=$B/venv/bin:$PATH
  mkdir fmil-build && cd fmil-build
  cmake ../fmil-src -DFMILIB_INSTALL_PREFIX="$B/fmil" -DFMILIB_FMI_STANDARD_HEADERS="$B/fmil-src/ThirdParty/FMI/default" \
    -DFMILIB_FMI_PLATFORM=linux64 -DFMILIB_DEFAULT_BUILD_TYPE_RELEASE=ON -DCMAKE_BUILD_TYPE=Release \
    -DFMILIB_BUILD_STATIC_LIB=ON -DFMILIB_BUILD_SHARED_LIB=OFF -DFMILIB_INSTALL_SUBLIBS=OFF \
    -DFMILIB_GENERATE_DOXYGEN_DOC=OFF -DFMILIB_BUILD_TESTS=OFF -DFMILIB_GENERATE_BUILD_STAMP=OFF >/dev/null
  make -j2 install >/dev/null
  # the checker's CMakeLists fetches FMIL as an ExternalProject: use the one just built instead
  cd "$B/fcc-src"
  python3 - <<'EOF'
p = "CMakeLists.txt"
s = open(p, newline="").read()
a = s.index("# Add FMIL as imported library")
b = s.index("add_dependencies(fmilib fmil)") + len("add_dependencies(fmilib fmil)")
nl = "\r\n" if "\r\n" in s else "\n"
s = s[:a] + nl.join([
    'set(FMUCHK_FMIL_INSTALL_DIR "" CACHE PATH "Installed FMIL prefix")',
    "add_library(fmilib STATIC IMPORTED)",
    'set_target_properties(fmilib PROPERTIES IMPORTED_LOCATION "${FMUCHK_FMIL_INSTALL_DIR}/lib/${CMAKE_STATIC_LIBRARY_PREFIX}fmilib${CMAKE_STATIC_LIBRARY_SUFFIX}")',
]) + s[b:]
s = s.replace("${FMUCHK_BUILD}/FMIL/install/include/", "${FMUCHK_FMIL_INSTALL_DIR}/include/")
open(p, "w", newline="").write(s)
EOF
  mkdir "$B/fcc-build" && cd "$B/fcc-build"
  cmake ../fcc-src -DCMAKE_BUILD_TYPE=Release -DFMUCHK_FMIL_INSTALL_DIR="$B/fmil" -DFMUCHK_INSTALL_PREFIX="$B/install" >/dev/null
  make -j2 install >/dev/null
fi

status=0
for fmu in "$ROOT"/target/fmu/*.fmu; do
  name=$(basename "$fmu" .fmu)
  rm -f "$B/$name.log"
  "$CHECK" -h 0.01 -s 2 -o "$B/$name.csv" -e "$B/$name.log" "$fmu" >/dev/null 2>&1 || true
  summary=$(sed -n '/FMU check summary/,$p' "$B/$name.log" 2>/dev/null | tr -s ' \t\n' ' ' || true)
  echo "$name: ${summary:-no summary (see $B/$name.log)}"
  case "$summary" in
    *"0 warning(s) and error(s) Checker reported: 0 Warning(s) 0 Error(s)"*) ;;
    *) status=1 ;;
  esac
done
exit $status
