#!/usr/bin/env bash
# Obtain an optimized SUNDIALS for hlc and record where it is.
#
# usage: scripts/sundials.sh [--out DIR] [--method auto|debian-source|debian-dev|sundials4py] [--force]
#        scripts/sundials.sh --fetch-7x   only unpack the sundials4py wheel (SUNDIALS 7.x headers
#                                         for tests/runtime/test_sundials7.py) into the cache
#
# Methods, tried in this order by `auto` (the default; env HLC_SUNDIALS overrides):
#   debian-source  Debian's `sundials` source package, fetched with `apt-get source` through a PRIVATE
#                  apt configuration (own sources.list with deb-src lines derived from the system's,
#                  own state/cache dirs; the system's apt setup is not touched), built with CMake
#                  Release (-O3), static + PIC, KLU from libsuitesparse-dev, CVODE + IDA + KINSOL,
#                  no MPI/Fortran/examples. Installed once per machine into
#                  ${XDG_CACHE_HOME:-$HOME/.cache}/hlc/sundials-<debian version>/ and reused.
#   debian-dev     Debian's binary libsundials-dev (compiled at -O0 by Debian: 3-4x slower dense LU;
#                  pulls in ~150 packages). Correct, slower.
#   sundials4py    the PyPI sundials4py wheel's static libs (CVODES/IDAS, no KLU; needs stubs for
#                  its Python-glue symbols, generated here). Last resort.
#
# Output (in --out, default .venv/):
#   sundials.json  {"method", "version", "version_major", "prefix", "include_dirs", "defines",
#                   "static_libs" (link order), "system_libs", "klu", "cvodes", "build_seconds", ...}
#   sundials.env   the same as shell variables: HLC_SUNDIALS_CFLAGS, HLC_SUNDIALS_LIBS, ...
# SUNDIALS sources are never copied into the repository: they live only in the cache dir's
# temporary build folder, which is deleted after the install.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="$ROOT/.venv"
METHOD="${HLC_SUNDIALS:-auto}"
FORCE=0
FETCH_7X=0
while (($#)); do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --method) METHOD="$2"; shift 2 ;;
    --force) FORCE=1; shift ;;
    --fetch-7x) FETCH_7X=1; shift ;;
    -h|--help) sed -n '2,27p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "sundials.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"

CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/hlc"
mkdir -p "$CACHE"
JOBS="$(nproc 2>/dev/null || echo 2)"
MULTIARCH="$(gcc -print-multiarch 2>/dev/null || true)"
[[ -n "$MULTIARCH" ]] || MULTIARCH="$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)"
SYSLIB="/usr/lib/$MULTIARCH"
KLU_INC=/usr/include/suitesparse

log() { printf '[sundials] %s\n' "$*"; }
warn() { printf '[sundials] warning: %s\n' "$*" >&2; }
as_root() {
  if [[ $(id -u) -eq 0 ]]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else return 1
  fi
}
PY="$OUT/bin/python"; [[ -x "$PY" ]] || PY=python3

WORK_DIRS=()
cleanup() { local d; for d in "${WORK_DIRS[@]}"; do rm -rf "$d"; done; }
trap cleanup EXIT

# Serialize concurrent runs (two checkouts, make -j) on the shared cache.
exec 9>"$CACHE/sundials.lock"
command -v flock >/dev/null 2>&1 && flock 9

# Bump RECIPE when the CMake options below change: a cached install with another recipe is rebuilt.
RECIPE=1
CMAKE_OPTS=(
  -DCMAKE_BUILD_TYPE=Release
  -DCMAKE_C_FLAGS_RELEASE="-O3 -DNDEBUG"
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON
  -DCMAKE_INSTALL_LIBDIR=lib
  -DBUILD_STATIC_LIBS=ON -DBUILD_SHARED_LIBS=OFF
  -DBUILD_CVODE=ON -DBUILD_IDA=ON -DBUILD_KINSOL=ON
  -DBUILD_ARKODE=OFF -DBUILD_CVODES=OFF -DBUILD_IDAS=OFF
  -DENABLE_MPI=OFF -DENABLE_OPENMP=OFF -DENABLE_PTHREAD=OFF
  -DBUILD_FORTRAN_MODULE_INTERFACE=OFF -DBUILD_BENCHMARKS=OFF
  -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF -DEXAMPLES_ENABLE_F2003=OFF -DEXAMPLES_INSTALL=OFF
  -DSUNDIALS_PRECISION=DOUBLE -DSUNDIALS_INDEX_SIZE=64
  -DENABLE_KLU=ON -DKLU_INCLUDE_DIR="$KLU_INC" -DKLU_LIBRARY_DIR="$SYSLIB"
)
RECIPE_KEY="r$RECIPE $(gcc -dumpfullversion 2>/dev/null) ${CMAKE_OPTS[*]}"

# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------

# KLU and its dependencies, static if the PIC .a files are there, in link order.
klu_libs() {
  local out=() l
  for l in klu amd colamd btf suitesparseconfig; do
    if [[ -f "$SYSLIB/lib$l.a" ]]; then out+=("$SYSLIB/lib$l.a"); else out+=("-l$l"); fi
  done
  printf '%s\n' "${out[@]}"
}

# SUNDIALS libraries present in DIR, in link order (dependents before dependencies).
sundials_libs() {
  local dir="$1" m
  for m in cvode cvodes ida idas kinsol nvecserial sunlinsolklu sunlinsoldense sunlinsolband \
           sunmatrixsparse sunmatrixdense sunmatrixband sunnonlinsolnewton sunnonlinsolfixedpoint \
           core generic; do
    [[ -f "$dir/libsundials_$m.a" ]] && echo "$dir/libsundials_$m.a"
  done
  return 0
}

# write_info METHOD VERSION PREFIX INCDIR LIBDIR KLU(0/1) CVODES(0/1) BUILD_SECONDS [EXTRA_LIB...]
write_info() {
  local method="$1" version="$2" prefix="$3" incdir="$4" libdir="$5" klu="$6" cvodes="$7" secs="$8"
  shift 8
  local extra=("$@")
  local libs=() sys=()
  mapfile -t libs < <(sundials_libs "$libdir")
  if [[ "$klu" == 1 ]]; then
    mapfile -t kl < <(klu_libs)
    for l in "${kl[@]}"; do if [[ "$l" == -l* ]]; then sys+=("$l"); else libs+=("$l"); fi; done
  else
    libs=("${libs[@]/*sunlinsolklu*}"); local tmp=(); for l in "${libs[@]}"; do [[ -n "$l" ]] && tmp+=("$l"); done; libs=("${tmp[@]}")
  fi
  libs+=("${extra[@]}")
  sys+=(-lm)
  local incs=("$incdir")
  [[ "$klu" == 1 ]] && incs+=("$KLU_INC")
  HLC_J_METHOD="$method" HLC_J_VERSION="$version" HLC_J_PREFIX="$prefix" HLC_J_LIBDIR="$libdir" \
  HLC_J_KLU="$klu" HLC_J_CVODES="$cvodes" HLC_J_SECS="$secs" HLC_J_OUT="$OUT" \
  HLC_J_INCS="$(printf '%s\n' "${incs[@]}")" HLC_J_LIBS="$(printf '%s\n' "${libs[@]}")" \
  HLC_J_SYS="$(printf '%s\n' "${sys[@]}")" HLC_J_RECIPE="$RECIPE_KEY" \
  "$PY" - <<'EOF'
import json, os, re, shlex
e = os.environ
lines = lambda k: [s for s in e[k].split("\n") if s]
incs = lines("HLC_J_INCS")
cfg = open(os.path.join(incs[0], "sundials", "sundials_config.h")).read()
m = re.search(r'#define\s+SUNDIALS_VERSION\s+"([^"]+)"', cfg)
upstream = m.group(1) if m else e["HLC_J_VERSION"]
defines = []
if e["HLC_J_KLU"] == "1":
    defines.append("HLC_HAVE_KLU=1")
if e["HLC_J_CVODES"] == "1":
    defines.append("HLC_USE_CVODES=1")
info = {
    "method": e["HLC_J_METHOD"],
    "version": upstream,
    "version_major": int(upstream.split(".")[0]),
    "package_version": e["HLC_J_VERSION"],
    "prefix": e["HLC_J_PREFIX"],
    "include_dirs": incs,
    "lib_dir": e["HLC_J_LIBDIR"],
    "defines": defines,
    "static_libs": lines("HLC_J_LIBS"),
    "system_libs": lines("HLC_J_SYS"),
    "klu": e["HLC_J_KLU"] == "1",
    "cvodes": e["HLC_J_CVODES"] == "1",
    "mpi_enabled": bool(re.search(r"^#define\s+SUNDIALS_MPI_ENABLED\s+1", cfg, re.M)),
    # For shared objects (cffi library, FMU): hide the static SUNDIALS/KLU symbols. This is also
    # what makes Debian's non-PIC-clean SuiteSparse archives (R_X86_64_PC32 to global data) link.
    "shared_ldflags": ["-Wl,--exclude-libs," + ":".join(
        os.path.basename(p) for p in lines("HLC_J_LIBS") if p.endswith(".a"))],
    "build_seconds": float(e["HLC_J_SECS"]),
    "recipe": e["HLC_J_RECIPE"] if e["HLC_J_METHOD"] == "debian-source" else None,
}
out = e["HLC_J_OUT"]
with open(os.path.join(out, "sundials.json"), "w") as f:
    json.dump(info, f, indent=2)
    f.write("\n")
cflags = ["-I" + d for d in incs] + ["-D" + d for d in defines]
libs = info["static_libs"] + info["system_libs"]
summary = "%s SUNDIALS %s (%s)%s" % (info["method"], upstream, info["prefix"], ", KLU" if info["klu"] else ", no KLU")
with open(os.path.join(out, "sundials.env"), "w") as f:
    f.write("# generated by scripts/sundials.sh; source it or read sundials.json\n")
    for k, v in [("HLC_SUNDIALS_METHOD", info["method"]), ("HLC_SUNDIALS_VERSION", upstream),
                 ("HLC_SUNDIALS_PREFIX", info["prefix"]),
                 ("HLC_SUNDIALS_CFLAGS", " ".join(cflags)), ("HLC_SUNDIALS_LIBS", " ".join(libs)),
                 ("HLC_SUNDIALS_SHARED_LDFLAGS", " ".join(info["shared_ldflags"])),
                 ("HLC_SUNDIALS_SUMMARY", summary)]:
        f.write("%s=%s\n" % (k, shlex.quote(v)))
print("[sundials] chosen: " + summary)
print("[sundials] wrote %s/sundials.json and sundials.env" % out)
EOF
}

# Link a tiny CVODE program against the candidate; fail if it does not build and run.
smoke_test() {   # smoke_test  (reads $OUT/sundials.env)
  local d; d="$(mktemp -d)"
  # shellcheck disable=SC1091
  ( set -e; source "$OUT/sundials.env"
    cat >"$d/t.c" <<'EOF'
#include <stdio.h>
#include <sundials/sundials_config.h>
#ifdef HLC_USE_CVODES
#include <cvodes/cvodes.h>
#else
#include <cvode/cvode.h>
#endif
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunlinsol/sunlinsol_dense.h>
#ifdef HLC_HAVE_KLU
#include <sunlinsol/sunlinsol_klu.h>
#endif
static int f(sunrealtype t, N_Vector y, N_Vector yd, void *u) { (void)t; (void)u;
  NV_Ith_S(yd, 0) = -NV_Ith_S(y, 0); return 0; }
int main(void) {
  SUNContext ctx;
#if SUNDIALS_VERSION_MAJOR >= 7
  if (SUNContext_Create(SUN_COMM_NULL, &ctx)) return 1;
#else
  if (SUNContext_Create(NULL, &ctx)) return 1;
#endif
  N_Vector y = N_VNew_Serial(1, ctx); NV_Ith_S(y, 0) = 1.0;
  void *mem = CVodeCreate(CV_BDF, ctx);
  CVodeInit(mem, f, 0.0, y); CVodeSStolerances(mem, 1e-8, 1e-10);
  SUNMatrix A = SUNDenseMatrix(1, 1, ctx); SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
  CVodeSetLinearSolver(mem, LS, A);
  sunrealtype t; CVode(mem, 1.0, y, &t, CV_NORMAL);
#ifdef HLC_HAVE_KLU
  { SUNMatrix S = SUNSparseMatrix(1, 1, 1, CSC_MAT, ctx); SUNLinearSolver K = SUNLinSol_KLU(y, S, ctx);
    SUNLinSolFree(K); SUNMatDestroy(S); }
#endif
  printf("%.6f\n", (double)NV_Ith_S(y, 0));
  return (NV_Ith_S(y, 0) > 0.3678 && NV_Ith_S(y, 0) < 0.3680) ? 0 : 1;
}
EOF
    # shellcheck disable=SC2086
    gcc -O1 -Wall $HLC_SUNDIALS_CFLAGS "$d/t.c" -o "$d/t" $HLC_SUNDIALS_LIBS
    "$d/t" >/dev/null )
  local rc=$?
  rm -rf "$d"
  return $rc
}

# ---------------------------------------------------------------------------------------------
# method: debian-source
# ---------------------------------------------------------------------------------------------

# A private sources.list with deb-src lines for the distribution's own archives, derived from the
# system's (scripts/apt_private_sources.py); the system's apt configuration is only read.
private_sources() { "$PY" "$ROOT/scripts/apt_private_sources.py" "${1:-deb-src}"; }

# private_apt_opts DIR: apt-get options that use DIR for sources, state and cache.
private_apt_opts() {
  local apt="$1"
  APTOPTS=(
    -o Dir::Etc::SourceList="$apt/etc/sources.list"
    -o Dir::Etc::SourceParts="$apt/etc/sources.list.d"
    -o Dir::Etc::PreferencesParts="$apt/etc/preferences.d"
    -o Dir::State="$apt/state"
    -o Dir::State::status=/var/lib/dpkg/status
    -o Dir::Cache="$apt/cache"
    -o APT::Sandbox::User="$(id -un)"
    -o Debug::NoLocking=1
  )
}

# private_apt_setup DIR deb|deb-src: write the private sources list and run apt-get update.
private_apt_setup() {
  local apt="$1"
  mkdir -p "$apt/etc/sources.list.d" "$apt/etc/preferences.d" "$apt/state/lists/partial" "$apt/cache/archives/partial"
  private_sources "$2" >"$apt/etc/sources.list"
  if [[ ! -s "$apt/etc/sources.list" ]]; then warn "no distribution apt sources found"; return 1; fi
  log "private apt sources ($apt/etc/sources.list):"; sed 's/^/    /' "$apt/etc/sources.list"
  private_apt_opts "$apt"
  apt-get -q "${APTOPTS[@]}" update >"$apt/update.log" 2>&1 \
    || warn "apt-get update reported errors (see $apt/update.log); trying anyway"
}

find_cached() {   # newest complete cached build with the current recipe
  local d best=""
  for d in "$CACHE"/sundials-*/; do
    d="${d%/}"
    [[ -f "$d/.hlc-complete" && "$(cat "$d/.hlc-complete")" == "$RECIPE_KEY" ]] && best="$d"
  done
  [[ -n "$best" ]] && echo "$best"
  return 0
}

method_debian_source() {
  local cached
  cached="$(find_cached)"
  if [[ -n "$cached" && "$FORCE" != 1 ]]; then
    log "reusing cached build $cached"
    write_info debian-source "$(cat "$cached/.hlc-version")" "$cached" "$cached/include" "$cached/lib" 1 0 \
      "$(cat "$cached/.hlc-build-seconds")"
    return 0
  fi
  command -v cmake >/dev/null && command -v dpkg-source >/dev/null && command -v apt-get >/dev/null \
    || { warn "need cmake, dpkg-source and apt-get"; return 1; }
  [[ -f "$KLU_INC/klu.h" ]] || { warn "no $KLU_INC/klu.h (install libsuitesparse-dev)"; return 1; }

  local t0 t1
  t0=$(date +%s.%N)
  private_apt_setup "$CACHE/apt" deb-src || return 1
  local work; work="$(mktemp -d "$CACHE/build.XXXXXX")"
  WORK_DIRS+=("$work")
  ( cd "$work" && apt-get -q "${APTOPTS[@]}" source --download-only sundials ) >"$work/source.log" 2>&1 \
    || { warn "apt-get source sundials failed:"; tail -5 "$work/source.log" >&2; return 1; }
  local dsc; dsc="$(ls "$work"/sundials_*.dsc 2>/dev/null | head -1)"
  [[ -f "$dsc" ]] || { warn "no .dsc downloaded"; return 1; }
  local debver; debver="$(sed -n 's/^Version: *//p' "$dsc")"
  log "got Debian source package sundials $debver"
  ( cd "$work" && dpkg-source -x "$dsc" src ) >"$work/unpack.log" 2>&1 \
    || { warn "dpkg-source -x failed:"; tail -5 "$work/unpack.log" >&2; return 1; }
  local prefix="$CACHE/sundials-$debver"
  rm -rf "$prefix.tmp"
  log "configuring (CMake Release, static+PIC, CVODE/IDA/KINSOL, KLU)"
  cmake -S "$work/src" -B "$work/build" -DCMAKE_INSTALL_PREFIX="$prefix" "${CMAKE_OPTS[@]}" \
    >"$work/cmake.log" 2>&1 || { warn "cmake failed:"; tail -20 "$work/cmake.log" >&2; return 1; }
  log "building with $JOBS jobs"
  cmake --build "$work/build" --parallel "$JOBS" >"$work/build.log" 2>&1 \
    || { warn "build failed:"; tail -20 "$work/build.log" >&2; return 1; }
  rm -rf "$prefix"
  DESTDIR="" cmake --install "$work/build" >"$work/install.log" 2>&1 \
    || { warn "install failed:"; tail -20 "$work/install.log" >&2; return 1; }
  t1=$(date +%s.%N)
  local secs; secs="$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}')"
  cp "$work/cmake.log" "$work/build.log" "$prefix/" 2>/dev/null || true
  echo "$debver" >"$prefix/.hlc-version"
  echo "$secs" >"$prefix/.hlc-build-seconds"
  log "built and installed into $prefix in $secs s (fetch + unpack + configure + build + install)"
  write_info debian-source "$debver" "$prefix" "$prefix/include" "$prefix/lib" 1 0 "$secs"
  if smoke_test; then
    echo "$RECIPE_KEY" >"$prefix/.hlc-complete"
    cp "$OUT/sundials.json" "$prefix/hlc-sundials.json"
  else
    warn "smoke test failed for $prefix"; return 1
  fi
}

# ---------------------------------------------------------------------------------------------
# method: debian-dev
# ---------------------------------------------------------------------------------------------
method_debian_dev() {
  if ! dpkg-query -W -f='${Status}' libsundials-dev 2>/dev/null | grep -q 'install ok installed'; then
    log "installing Debian's libsundials-dev (large: MPI, PETSc, hypre come with it)"
    export DEBIAN_FRONTEND=noninteractive
    as_root apt-get update -qq && as_root apt-get install -y -q libsundials-dev libsuitesparse-dev >/dev/null \
      || { warn "apt-get install libsundials-dev failed"; return 1; }
  fi
  local ver; ver="$(dpkg-query -W -f='${Version}' libsundials-dev)"
  local klu=0; [[ -f "$SYSLIB/libsundials_sunlinsolklu.a" && -f "$KLU_INC/klu.h" ]] && klu=1
  write_info debian-dev "$ver" /usr /usr/include "$SYSLIB" "$klu" 0 0
  smoke_test || { warn "smoke test failed for libsundials-dev"; return 1; }
}

# ---------------------------------------------------------------------------------------------
# method: sundials4py (PyPI wheel; cp312-abi3 only, so fetched for --python-version 3.12 and unzipped)
# ---------------------------------------------------------------------------------------------
# fetch_sundials4py: download and unpack the wheel into the cache (once), with the stubs
fetch_sundials4py() {
  local dir="$CACHE/sundials4py"
  if [[ ! -f "$dir/.hlc-complete" || "$FORCE" == 1 ]]; then
    rm -rf "$dir"; mkdir -p "$dir/whl"
    "$PY" -m pip download -q --disable-pip-version-check --no-deps --python-version 3.12 \
      --only-binary=:all: -d "$dir/whl" sundials4py || { warn "pip download sundials4py failed"; return 1; }
    "$PY" -c 'import sys, zipfile, glob; zipfile.ZipFile(glob.glob(sys.argv[1] + "/*.whl")[0]).extractall(sys.argv[2])' \
      "$dir/whl" "$dir/unpacked"
    local inc lib
    inc="$(dirname "$(find "$dir/unpacked" -path '*include/sundials/sundials_config.h' | head -1)")"
    lib="$(dirname "$(find "$dir/unpacked" -name 'libsundials_cvodes.a' | head -1)")"
    [[ -d "$inc" && -d "$lib" ]] || { warn "sundials4py wheel has no include/ or static libs"; return 1; }
    ln -sfn "$(dirname "$inc")" "$dir/include"
    ln -sfn "$lib" "$dir/lib"
    # The static libs reference a few Python-glue symbols; define no-op stubs for them.
    local t; t="$(mktemp -d)"
    printf 'int main(void){return 0;}\n' >"$t/m.c"
    mapfile -t libs < <(sundials_libs "$dir/lib")
    gcc "$t/m.c" -o "$t/m" -Wl,--whole-archive "${libs[@]}" -Wl,--no-whole-archive -lm 2>"$t/err" || true
    sed -n "s/.*undefined reference to \`\([A-Za-z_][A-Za-z0-9_]*\)'.*/\1/p" "$t/err" | sort -u \
      | awk '{print "void " $1 "(void);\nvoid " $1 "(void) {}"}' >"$dir/hlc_s4py_stubs.c"
    gcc -O1 -fPIC -c "$dir/hlc_s4py_stubs.c" -o "$t/stubs.o" && ar rcs "$dir/libhlc_s4py_stubs.a" "$t/stubs.o"
    rm -rf "$t"
    touch "$dir/.hlc-complete"
  fi
}

method_sundials4py() {
  local dir="$CACHE/sundials4py"
  fetch_sundials4py || return 1
  local ver; ver="$(ls "$dir/whl" | sed -n 's/^sundials4py-\([^-]*\)-.*/\1/p' | head -1)"
  write_info sundials4py "$ver" "$dir" "$dir/include" "$dir/lib" 0 1 0 "$dir/libhlc_s4py_stubs.a"
  smoke_test || { warn "smoke test failed for sundials4py"; return 1; }
}

# ---------------------------------------------------------------------------------------------
if [[ "$FETCH_7X" == 1 ]]; then
  fetch_sundials4py && log "SUNDIALS 7.x headers: $CACHE/sundials4py/include" && exit 0
  exit 1
fi
case "$METHOD" in
  auto) order=(debian-source debian-dev sundials4py) ;;
  debian-source|debian-dev|sundials4py) order=("$METHOD") ;;
  *) echo "sundials.sh: unknown method $METHOD" >&2; exit 2 ;;
esac
for m in "${order[@]}"; do
  log "trying $m"
  if "method_${m//-/_}"; then exit 0; fi
  warn "$m did not work"
done
echo "[sundials] error: no SUNDIALS could be obtained (tried: ${order[*]})" >&2
exit 1
