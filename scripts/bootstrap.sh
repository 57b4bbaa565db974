#!/usr/bin/env bash
# Bootstrap an hlc checkout on a Debian/Ubuntu machine.
#
#   1. install the missing apt packages (only those missing; sudo when not root),
#   2. create .venv/ with `pip install -e '.[test]'` (versions pinned in pyproject.toml),
#   3. obtain an optimized SUNDIALS (scripts/sundials.sh) and record it in .venv/sundials.json,
#   4. unpack SUNDIALS 7.x headers (PyPI's sundials4py wheel, cached per machine) for the test
#      that compiles the runtime against 7.x too; offline, a warning and that test skips.
#
# Idempotent and fast on re-run: every step has a stamp under .venv/.stamps/ that records what it
# was built from (pyproject.toml hash, script hash); a step whose stamp matches is skipped.
# The Makefile target .venv/.bootstrap.stamp runs this script.
#
# Environment (all optional):
#   PYTHON=python3            interpreter for the venv
#   HLC_SUNDIALS=auto|debian-source|debian-dev|sundials4py   forwarded to scripts/sundials.sh
#   HLC_BOOTSTRAP_FORCE=1     ignore every stamp
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PYTHON="${PYTHON:-python3}"
VENV="$ROOT/.venv"
STAMPS="$VENV/.stamps"
T0=$(date +%s)

log() { printf '[bootstrap] %s\n' "$*"; }
die() { printf '[bootstrap] error: %s\n' "$*" >&2; exit 1; }

sha() { sha256sum "$@" | sha256sum | cut -c1-16; }

stamp_ok() {   # stamp_ok NAME VALUE
  [[ "${HLC_BOOTSTRAP_FORCE:-0}" != 1 && -f "$STAMPS/$1" && "$(cat "$STAMPS/$1")" == "$2" ]]
}
stamp_set() { mkdir -p "$STAMPS"; printf '%s\n' "$2" >"$STAMPS/$1"; }

# ---------------------------------------------------------------------------------------------
# 1. apt packages
# ---------------------------------------------------------------------------------------------
as_root() {
  if [[ $(id -u) -eq 0 ]]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else die "need root (or sudo) to run: $*"
  fi
}

pkg_installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }

python_has_venv() { "$PYTHON" -c 'import venv, ensurepip' >/dev/null 2>&1; }

# What building and running hlc needs:
#   gcc make           compile generated C and the runtime
#   cmake              build SUNDIALS from Debian's source package
#   libsuitesparse-dev KLU sparse direct solver (headers in /usr/include/suitesparse, PIC .a)
#   dpkg-dev           dpkg-source, to unpack Debian's source package (pulls patch, xz-utils)
#   ca-certificates    https package mirrors
#   chromium           headless browser: the test that opens a campaign's report.html
need_pkgs=(gcc libc6-dev make cmake libsuitesparse-dev dpkg-dev xz-utils ca-certificates chromium)
if command -v dpkg-query >/dev/null 2>&1; then
  if ! python_has_venv; then
    pyver=$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null || echo 3)
    # Debian ships ensurepip in python3.X-venv; python3-venv is the meta package.
    need_pkgs+=(python3-venv "python${pyver}-venv")
  fi
  missing=()
  for p in "${need_pkgs[@]}"; do pkg_installed "$p" || missing+=("$p"); done
  if ((${#missing[@]})); then
    log "installing apt packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    as_root apt-get update -qq
    # python3.X-venv may not exist under that name on every release; install what exists.
    avail=()
    for p in "${missing[@]}"; do
      if apt-cache show "$p" >/dev/null 2>&1; then avail+=("$p"); else log "note: no apt package $p"; fi
    done
    ((${#avail[@]})) && as_root apt-get install -y -q --no-install-recommends "${avail[@]}" >/dev/null
  else
    log "apt packages: all present"
  fi
else
  log "warning: not a dpkg-based system; skipping apt, assuming gcc/make/cmake/KLU are installed"
fi
python_has_venv || die "$PYTHON has no working venv/ensurepip (install python3-venv)"

# ---------------------------------------------------------------------------------------------
# 2. virtual environment
# ---------------------------------------------------------------------------------------------
venv_key="$(sha pyproject.toml) $("$PYTHON" -c 'import sys; print(sys.version.split()[0])')"
if [[ -x "$VENV/bin/python" ]] && "$VENV/bin/python" -c 'pass' 2>/dev/null && stamp_ok venv "$venv_key"; then
  log "venv: up to date"
else
  if [[ ! -x "$VENV/bin/python" ]] || ! "$VENV/bin/python" -c 'pass' 2>/dev/null; then
    log "creating $VENV"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
  fi
  log "pip install -e '.[test]'"
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check -e '.[test]'
  stamp_set venv "$venv_key"
fi

# ---------------------------------------------------------------------------------------------
# 3. SUNDIALS
# ---------------------------------------------------------------------------------------------
sun_key="$(sha scripts/sundials.sh) ${HLC_SUNDIALS:-auto}"
if stamp_ok sundials "$sun_key" && [[ -f "$VENV/sundials.json" ]] \
   && "$VENV/bin/python" - "$VENV/sundials.json" <<'EOF'
import json, os, sys
info = json.load(open(sys.argv[1]))
sys.exit(0 if all(os.path.exists(p) for p in info["include_dirs"] + info["static_libs"]) else 1)
EOF
then
  log "sundials: $(cat "$VENV/sundials.env" | sed -n 's/^HLC_SUNDIALS_SUMMARY=//p' | tr -d "'")"
else
  bash "$ROOT/scripts/sundials.sh" --out "$VENV"
  stamp_set sundials "$sun_key"
fi

# ---------------------------------------------------------------------------------------------
# 4. SUNDIALS 7.x headers (the runtime's C must compile against 6.x and 7.x)
# ---------------------------------------------------------------------------------------------
if stamp_ok sundials7 "$sun_key" && [[ -f "${XDG_CACHE_HOME:-$HOME/.cache}/hlc/sundials4py/.hlc-complete" ]]; then
  log "sundials 7.x headers: present"
elif bash "$ROOT/scripts/sundials.sh" --out "$VENV" --fetch-7x; then
  stamp_set sundials7 "$sun_key"
else
  log "warning: no SUNDIALS 7.x headers (offline?): tests/runtime/test_sundials7.py will skip"
fi

log "done in $(( $(date +%s) - T0 )) s"
