#!/usr/bin/env bash
# Take a clone of rins to a working workspace, or check that it still is one.
#
#   tools/bootstrap.sh [--quiet] [--force]
#
# Phases:
#   1. python  find Python 3.11 ($RINS_PYTHON, else python3.11 on PATH)
#   2. venv    create .venv/ with it (kept while it works)
#   3. pip     install tools/requirements.lock into .venv/ (--no-deps: the lock is the whole
#              environment); skipped while the lock's hash matches .venv/.rins-lock.sha256
#   4. build   colcon build --symlink-install of src/ into build/ and install/; skipped
#              while the build inputs (everything under src/ except the Python modules,
#              which the symlink install makes live) hash to build/.rins-build.sha256
#   5. kernels compile every numba kernel once, in this one process, into numba's cache
#              (python -m rins_nav.core.warmup); skipped while the kernel modules (content,
#              mtime, size: what numba checks) and the lock hash to build/.rins-kernels.sha256;
#              otherwise the whole cache is cleared first (numba checks only the file of the
#              kernel it loads, not the modules whose kernels it compiled into it)
#   6. bytecode byte-compile rins's own Python modules (python -m compileall); skipped while
#              their names, mtimes and sizes hash to build/.rins-bytecode.sha256. Where
#              PYTHONDONTWRITEBYTECODE is set (CI containers) no process writes them, so each
#              node, worker and verb would compile the sources again: 0.15 s a process here
#
# Idempotent: a warm run (nothing changed) only hashes a few files. Writes nothing outside
# the repository except pip's download cache.
#   --quiet  print nothing when everything is up to date (phases that do work still print)
#   --force  reinstall the lock and rebuild, even when the stamps match

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
LOCK="$ROOT/tools/requirements.lock"
LOCK_STAMP="$VENV/.rins-lock.sha256"
BUILD_STAMP="$ROOT/build/.rins-build.sha256"

quiet=0
force=0
for arg in "$@"; do
    case "$arg" in
        --quiet) quiet=1 ;;
        --force) force=1 ;;
        -h|--help) sed -n '2,20s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
        *) echo "bootstrap: unknown option: $arg (try --help)" >&2; exit 2 ;;
    esac
done

say() { echo "[bootstrap] $*" >&2; }
note() { [ "$quiet" = 1 ] || say "$@"; }
die() { say "error: $*"; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f s", b - a }'; }

t_start="$(now)"
cd "$ROOT"

# One bootstrap at a time per clone (two `./rins` started together would otherwise race).
mkdir -p "$ROOT/build"
exec 9>"$ROOT/build/.bootstrap.lock"
flock 9

# --- 1. python -------------------------------------------------------------------------
python_ok() {  # python_ok EXE: Python 3.11 with a working venv module
    "$1" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info[:2] != (3, 11))' \
        >/dev/null 2>&1
}

venv_ok() {
    [ -x "$VENV/bin/python" ] && python_ok "$VENV/bin/python" \
        && [ -f "$VENV/pyvenv.cfg" ] && grep -qF "$VENV" "$VENV/bin/activate" 2>/dev/null
}

# --- 2. venv ---------------------------------------------------------------------------
if [ "$force" = 1 ] || ! venv_ok; then
    py="${RINS_PYTHON:-}"
    if [ -z "$py" ]; then
        py="$(command -v python3.11 || true)"
    fi
    [ -n "$py" ] || die "python3.11 not found on PATH (or set RINS_PYTHON=/path/to/python3.11)"
    python_ok "$py" || die "$py is not a Python 3.11 with the venv module"
    if [ -e "$VENV" ] && ! venv_ok; then
        say "venv: $VENV is stale or broken; recreating it"
        rm -rf "$VENV"
    fi
    if [ ! -e "$VENV" ]; then
        t="$(now)"
        say "venv: creating .venv with $("$py" -c 'import sys; print(sys.executable, sys.version.split()[0])')"
        "$py" -m venv "$VENV"
        rm -f "$LOCK_STAMP"
        say "venv: done ($(since "$t"))"
    fi
else
    note "venv: .venv ok ($("$VENV/bin/python" -c 'import sys; print(sys.version.split()[0])'))"
fi

# --- 3. pip ----------------------------------------------------------------------------
lock_hash="$( { cat "$LOCK"; "$VENV/bin/python" -c 'import sys; print(sys.version)'; } \
    | sha256sum | cut -d' ' -f1)"
if [ "$force" = 1 ] || [ "$(cat "$LOCK_STAMP" 2>/dev/null || true)" != "$lock_hash" ]; then
    t="$(now)"
    say "pip: installing tools/requirements.lock into .venv (about half a minute when cold)"
    PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONNOUSERSITE=1 \
        "$VENV/bin/python" -m pip install --require-virtualenv --no-input --no-deps \
        --progress-bar off -q -r "$LOCK"
    "$VENV/bin/python" -m pip check >/dev/null \
        || { "$VENV/bin/python" -m pip check >&2 || true; die "pip check failed: the lock is incomplete"; }
    echo "$lock_hash" > "$LOCK_STAMP"
    rm -f "$BUILD_STAMP"
    say "pip: done ($(since "$t"))"
else
    note "pip: requirements.lock already installed"
fi

# --- 4. build --------------------------------------------------------------------------
# Build inputs: every file under src/ except the modules inside each Python package
# (src/<pkg>/<pkg>/**.py are live through the symlink install), plus this script.
build_inputs() {
    find src -type f ! -path '*/__pycache__/*' ! -path '*.egg-info/*' ! -name '*.pyc' \
            ! -name '.*' ! -name '*~' | LC_ALL=C sort \
        | grep -vE '^src/([^/]+)/\1/.*\.py$' || true
}
build_hash="$( { echo "$lock_hash"; build_inputs; build_inputs | xargs -r sha256sum;
    sha256sum < "${BASH_SOURCE[0]}"; } | sha256sum | cut -d" " -f1)"
if [ "$force" = 1 ] || [ ! -f "$ROOT/install/setup.sh" ] \
        || [ "$(cat "$BUILD_STAMP" 2>/dev/null || true)" != "$build_hash" ]; then
    t="$(now)"
    say "build: colcon build --symlink-install (rins_msgs, rins_sim, rins_nav)"
    rm -f "$BUILD_STAMP"
    # The venv is the ROS underlay; colcon warns about an AMENT_PREFIX_PATH entry without a
    # local_setup file, so give it one (its environment is set by tools/env.sh).
    [ -f "$VENV/local_setup.sh" ] \
        || echo "# ROS 2 Jazzy prefix from wheels; tools/env.sh sets its environment." \
            > "$VENV/local_setup.sh"
    (
        set +u
        RINS_ENV_NO_WORKSPACE=1 . "$ROOT/tools/env.sh"
        # Configure against the venv's ROS prefix, with the venv's interpreter.
        colcon --log-base "$ROOT/log" build \
            --base-paths "$ROOT/src" \
            --build-base "$ROOT/build" \
            --install-base "$ROOT/install" \
            --symlink-install \
            --event-handlers console_direct- console_start_end+ \
            --cmake-args \
                "-DPython3_EXECUTABLE=$VENV/bin/python" \
                -DBUILD_TESTING=OFF \
                -DCMAKE_BUILD_TYPE=Release
    ) >&2 || die "colcon build failed (logs in log/latest_build/)"
    echo "$build_hash" > "$BUILD_STAMP"
    say "build: done ($(since "$t"))"
else
    note "build: install/ up to date"
fi

# --- 5. kernels ------------------------------------------------------------------------
# Compiled here once, so that the nodes of the first `rins run` load them instead of each
# compiling them at the same time (tens of seconds on two cores, while data flows).
KERNEL_STAMP="$ROOT/build/.rins-kernels.sha256"
kernel_sources=(src/rins_nav/rins_nav/core/mechanization.py src/rins_nav/rins_nav/core/kalman.py
                src/rins_sim/rins_sim/world/imu_model.py src/rins_sim/rins_sim/world/normals.py
                src/rins_nav/rins_nav/core/warmup.py)
kernel_hash="$( { echo "$build_hash"; stat -c '%n %Y %s' "${kernel_sources[@]}";
    sha256sum "${kernel_sources[@]}"; } | sha256sum | cut -d" " -f1)"
if [ "$force" = 1 ] || [ "$(cat "$KERNEL_STAMP" 2>/dev/null || true)" != "$kernel_hash" ] \
        || ! compgen -G "src/rins_nav/rins_nav/core/__pycache__/mechanization._navigate-*.nbi" \
            >/dev/null; then
    t="$(now)"
    say "kernels: compiling the numba kernels into their cache (about 10 s when cold)"
    rm -f "$KERNEL_STAMP"
    # a kernel that inlines another module's kernel (imu_model._measure draws with
    # normals.standard_normal) would be loaded stale if only that other module changed
    find src -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' \) -delete
    ( set +u; . "$ROOT/tools/env.sh"; python -m rins_nav.core.warmup ) >&2 \
        || die "compiling the numba kernels failed"
    echo "$kernel_hash" > "$KERNEL_STAMP"
    say "kernels: done ($(since "$t"))"
else
    note "kernels: numba cache up to date"
fi

# --- 6. bytecode -----------------------------------------------------------------------
BYTECODE_STAMP="$ROOT/build/.rins-bytecode.sha256"
py_dirs=(src/rins_sim/rins_sim src/rins_nav/rins_nav test/rins_testing)
bytecode_hash="$( { echo "$build_hash"; find "${py_dirs[@]}" -name '*.py' -printf '%p %T@ %s\n' \
    | LC_ALL=C sort; } | sha256sum | cut -d" " -f1)"
if [ "$force" = 1 ] || [ "$(cat "$BYTECODE_STAMP" 2>/dev/null || true)" != "$bytecode_hash" ]; then
    t="$(now)"
    ( set +u; . "$ROOT/tools/env.sh"; python -m compileall -q "${py_dirs[@]}" ) >/dev/null \
        || die "byte-compiling the Python modules failed (python -m compileall ${py_dirs[*]})"
    echo "$bytecode_hash" > "$BYTECODE_STAMP"
    say "bytecode: done ($(since "$t"))"
else
    note "bytecode: up to date"
fi

note "ready in $(since "$t_start"): source tools/env.sh, or use ./rins and ./run-tests"
