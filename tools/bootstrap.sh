#!/usr/bin/env bash
# Take a clone of rins to a working workspace, or check that it still is one.
#
#   tools/bootstrap.sh [--quiet] [--force]
#
# Phases:
#   1. python   find Python 3.11 ($RINS_PYTHON, else python3.11 on PATH)
#   2. venv     create .venv/ with it (kept while it works): with uv when uv is at hand
#               (a fraction of a second), else with `python -m venv`
#   3. install  install tools/requirements.lock into .venv/ (--no-deps: the lock is the whole
#               environment); skipped while the lock's hash matches .venv/.rins-lock.sha256.
#               With uv (version $UV_VERSION below, put into build/uv/ by the interpreter's
#               own pip, or one on PATH of that version): parallel downloads and its own
#               cache, 5-10x faster than pip from an empty cache. pip is the fallback when uv
#               cannot be had or fails (RINS_NO_UV=1 forces it)
#   Then, side by side (two cores: each of these leaves the other core mostly free):
#   4. build    colcon build --symlink-install of src/ into build/ and install/ (CMake with
#               Ninja when it is installed: half the time of make for the interfaces);
#               skipped while the build inputs (everything under src/ except the Python
#               modules, which the symlink install makes live) hash to build/.rins-build.sha256
#   5. kernels  compile every numba kernel once, in this one process, into numba's cache
#               (python -m rins_nav.core.warmup, from src/: it needs neither the build nor
#               ROS); skipped while the kernel modules (content, mtime, size: what numba
#               checks) and the lock hash to build/.rins-kernels.sha256; otherwise the whole
#               cache is cleared first (numba checks only the file of the kernel it loads, not
#               the modules whose kernels it compiled into it)
#   6. bytecode byte-compile rins's own Python modules and, after an install, the venv's
#               (python -m compileall); skipped while their names, mtimes and sizes hash to
#               build/.rins-bytecode.sha256. Where PYTHONDONTWRITEBYTECODE is set (CI
#               containers) no process writes them, so each node, worker and verb would
#               compile the sources again: 0.15 s a process here for rins's own modules
#
# Idempotent: a warm run (nothing changed) only hashes a few files. Writes nothing outside
# the repository except the download caches of uv and pip (their usual per-user folders).
#   --quiet  print nothing when everything is up to date (phases that do work still print)
#   --force  reinstall the lock and rebuild, even when the stamps match

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
LOCK="$ROOT/tools/requirements.lock"
LOCK_STAMP="$VENV/.rins-lock.sha256"
BUILD_STAMP="$ROOT/build/.rins-build.sha256"
# uv, the installer tried first (a PyPI wheel with one static binary; see the README's
# dependency list). Pinned here, not in the lock: the lock is what .venv holds.
UV_VERSION=0.13.8
UV_DIR="$ROOT/build/uv"

quiet=0
force=0
for arg in "$@"; do
    case "$arg" in
        --quiet) quiet=1 ;;
        --force) force=1 ;;
        -h|--help) sed -n '2,36s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; exit 0 ;;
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

base_python() {  # the interpreter the venv is made from
    local py="${RINS_PYTHON:-}"
    if [ -z "$py" ]; then
        py="$(command -v python3.11 || true)"
    fi
    [ -n "$py" ] || die "python3.11 not found on PATH (or set RINS_PYTHON=/path/to/python3.11)"
    python_ok "$py" || die "$py is not a Python 3.11 with the venv module"
    echo "$py"
}

# uv: build/uv/bin/uv of the pinned version, else one on PATH of that version, else put
# into build/uv by the base interpreter's pip (a 20 MB wheel). Prints its path, or nothing
# (then pip installs the lock, as it did before uv).
UV=""
find_uv() {
    [ "${RINS_NO_UV:-}" = 1 ] && return 0
    local want="uv $UV_VERSION" cand
    for cand in "$UV_DIR/bin/uv" "$(command -v uv || true)"; do
        if [ -n "$cand" ] && [ -x "$cand" ] \
                && [ "$("$cand" --version 2>/dev/null | cut -d' ' -f1,2)" = "$want" ]; then
            UV="$cand"
            return 0
        fi
    done
    local t
    t="$(now)"
    rm -rf "$UV_DIR"
    if PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONNOUSERSITE=1 "$1" -m pip install --no-input -q \
            --no-deps --root-user-action=ignore --target "$UV_DIR" "uv==$UV_VERSION" \
            >"$ROOT/build/uv-install.log" 2>&1 && [ -x "$UV_DIR/bin/uv" ]; then
        UV="$UV_DIR/bin/uv"
        say "uv: $UV_VERSION put into build/uv ($(since "$t"))"
    else
        say "uv: could not be installed (build/uv-install.log); pip installs the lock instead"
        rm -rf "$UV_DIR"
    fi
}

uv_env() {  # uv's settings for every call: no interpreter downloads, the system's CAs
    env UV_PYTHON_DOWNLOADS=never UV_NO_PROGRESS=1 UV_SYSTEM_CERTS=1 "$@"
}

# --- 2. venv ---------------------------------------------------------------------------
if [ "$force" = 1 ] || ! venv_ok; then
    py="$(base_python)"
    if [ -e "$VENV" ] && ! venv_ok; then
        say "venv: $VENV is stale or broken; recreating it"
        rm -rf "$VENV"
    fi
    if [ ! -e "$VENV" ]; then
        find_uv "$py"
        t="$(now)"
        say "venv: creating .venv with $("$py" -c 'import sys; print(sys.executable, sys.version.split()[0])')"
        if [ -n "$UV" ] && uv_env "$UV" venv -q --python "$py" "$VENV" >&2; then
            :
        else
            rm -rf "$VENV"
            "$py" -m venv "$VENV"
        fi
        rm -f "$LOCK_STAMP"
        say "venv: done ($(since "$t"))"
    fi
else
    note "venv: .venv ok ($("$VENV/bin/python" -c 'import sys; print(sys.version.split()[0])'))"
fi

# --- 3. install ------------------------------------------------------------------------
lock_hash="$( { cat "$LOCK"; "$VENV/bin/python" -c 'import sys; print(sys.version)'; } \
    | sha256sum | cut -d' ' -f1)"
installed=0
pip_install() {
    if ! "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
        "$VENV/bin/python" -m ensurepip -q >&2 || die "the venv has no pip and ensurepip failed"
    fi
    PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONNOUSERSITE=1 \
        "$VENV/bin/python" -m pip install --require-virtualenv --no-input --no-deps \
        --no-compile --progress-bar off -q -r "$LOCK"  # phase 6 compiles, beside the build
    "$VENV/bin/python" -m pip check >/dev/null \
        || { "$VENV/bin/python" -m pip check >&2 || true; die "pip check failed: the lock is incomplete"; }
}
if [ "$force" = 1 ] || [ "$(cat "$LOCK_STAMP" 2>/dev/null || true)" != "$lock_hash" ]; then
    [ -n "$UV" ] || find_uv "$(base_python)"
    t="$(now)"
    if [ -n "$UV" ]; then
        say "install: tools/requirements.lock into .venv with uv $UV_VERSION"
        if uv_env "$UV" pip install -q --python "$VENV/bin/python" --no-deps -r "$LOCK" >&2 \
                && uv_env "$UV" pip check -q --python "$VENV/bin/python" >&2; then
            :
        else
            say "install: uv failed (above); installing with pip instead"
            pip_install
        fi
    else
        say "install: tools/requirements.lock into .venv with pip (about a minute when cold)"
        pip_install
    fi
    echo "$lock_hash" > "$LOCK_STAMP"
    rm -f "$BUILD_STAMP"
    installed=1
    say "install: done ($(since "$t"))"
else
    note "install: requirements.lock already installed"
fi

# --- 4-6: build, kernels and bytecode, side by side ------------------------------------
# Each runs in the background with its output in build/bootstrap-<phase>.log; the script
# waits for all of them and prints each one's outcome (a failed phase's log tail too).
pids=()
phases=()
run_phase() {  # run_phase NAME COMMAND...: start a phase in the background
    local name="$1"
    shift
    rm -f "$ROOT/build/bootstrap-$name.time"
    (
        t0="$(now)"
        "$@"
        since "$t0" > "$ROOT/build/bootstrap-$name.time"
    ) >"$ROOT/build/bootstrap-$name.log" 2>&1 &
    pids+=("$!")
    phases+=("$name")
}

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
generator="Unix Makefiles"
command -v ninja >/dev/null 2>&1 && generator="Ninja"
do_build() {
    set +u
    RINS_ENV_NO_WORKSPACE=1 . "$ROOT/tools/env.sh"
    # A build folder configured with another generator is refused by CMake: start it anew.
    local cache="$ROOT/build/rins_msgs/CMakeCache.txt"
    if [ -f "$cache" ] && ! grep -qx "CMAKE_GENERATOR:INTERNAL=$generator" "$cache"; then
        rm -rf "$ROOT/build/rins_msgs"
    fi
    # colcon passes make/ninja "-jN -lN" unless MAKEFLAGS has a -j: the load limit starves
    # the build while the kernels compile beside it, so give -j alone.
    MAKEFLAGS="-j$(nproc)" colcon --log-base "$ROOT/log" build \
        --base-paths "$ROOT/src" \
        --build-base "$ROOT/build" \
        --install-base "$ROOT/install" \
        --symlink-install \
        --event-handlers console_direct- console_start_end+ \
        --cmake-args \
            -G "$generator" \
            "-DPython3_EXECUTABLE=$VENV/bin/python" \
            -DBUILD_TESTING=OFF \
            -DCMAKE_BUILD_TYPE=Release
}
if [ "$force" = 1 ] || [ ! -f "$ROOT/install/setup.sh" ] \
        || [ "$(cat "$BUILD_STAMP" 2>/dev/null || true)" != "$build_hash" ]; then
    say "build: colcon build --symlink-install (rins_msgs, rins_sim, rins_nav; $generator)"
    rm -f "$BUILD_STAMP"
    # The venv is the ROS underlay; colcon warns about an AMENT_PREFIX_PATH entry without a
    # local_setup file, so give it one (its environment is set by tools/env.sh).
    [ -f "$VENV/local_setup.sh" ] \
        || echo "# ROS 2 Jazzy prefix from wheels; tools/env.sh sets its environment." \
            > "$VENV/local_setup.sh"
    run_phase build do_build
else
    note "build: install/ up to date"
fi

# --- 5. kernels ------------------------------------------------------------------------
# Compiled here once, so that the nodes of the first `rins run` load them instead of each
# compiling them at the same time (tens of seconds on two cores, while data flows). The
# warm-up imports only the numpy/numba core, so it runs from src/ while colcon builds;
# numba's cache sits beside each module, which the symlink install shares.
KERNEL_STAMP="$ROOT/build/.rins-kernels.sha256"
kernel_sources=(src/rins_nav/rins_nav/core/mechanization.py src/rins_nav/rins_nav/core/kalman.py
                src/rins_sim/rins_sim/world/imu_model.py src/rins_sim/rins_sim/world/normals.py
                src/rins_nav/rins_nav/core/warmup.py)
kernel_hash="$( { echo "$build_hash"; stat -c '%n %Y %s' "${kernel_sources[@]}";
    sha256sum "${kernel_sources[@]}"; } | sha256sum | cut -d" " -f1)"
do_kernels() {
    set +u
    # a kernel that inlines another module's kernel (imu_model._measure draws with
    # normals.standard_normal) would be loaded stale if only that other module changed
    find src -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' \) -delete
    RINS_ENV_NO_WORKSPACE=1 . "$ROOT/tools/env.sh"
    PYTHONPATH="$ROOT/src/rins_sim:$ROOT/src/rins_nav${PYTHONPATH:+:$PYTHONPATH}" \
        python -m rins_nav.core.warmup
}
if [ "$force" = 1 ] || [ "$(cat "$KERNEL_STAMP" 2>/dev/null || true)" != "$kernel_hash" ] \
        || ! compgen -G "src/rins_nav/rins_nav/core/__pycache__/mechanization._navigate-*.nbi" \
            >/dev/null; then
    say "kernels: compiling the numba kernels into their cache (about 20 s when cold)"
    rm -f "$KERNEL_STAMP"
    run_phase kernels do_kernels
else
    note "kernels: numba cache up to date"
fi

# --- 6. bytecode -----------------------------------------------------------------------
BYTECODE_STAMP="$ROOT/build/.rins-bytecode.sha256"
py_dirs=(src/rins_sim/rins_sim src/rins_nav/rins_nav test/rins_testing)
bytecode_hash="$( { echo "$build_hash"; find "${py_dirs[@]}" -name '*.py' -printf '%p %T@ %s\n' \
    | LC_ALL=C sort; } | sha256sum | cut -d" " -f1)"
do_bytecode() {
    set +u
    RINS_ENV_NO_WORKSPACE=1 . "$ROOT/tools/env.sh"
    if [ "$installed" = 1 ] || [ "$force" = 1 ]; then
        # what pip does while installing and uv does not, less the packages' own test
        # suites (a third of the files; nothing imports them); some packages ship files
        # that are not Python 3.11 (templates, test data), which compileall reports
        python -m compileall -q -j 0 -x '/tests?/' "$VENV/lib/python3.11/site-packages" \
            >/dev/null 2>&1 || true
    fi
    python -m compileall -q "${py_dirs[@]}" \
        || { echo "python -m compileall ${py_dirs[*]} failed"; return 1; }
}
if [ "$force" = 1 ] || [ "$installed" = 1 ] \
        || [ "$(cat "$BYTECODE_STAMP" 2>/dev/null || true)" != "$bytecode_hash" ]; then
    rm -f "$BYTECODE_STAMP"
    run_phase bytecode do_bytecode
else
    note "bytecode: up to date"
fi

failed=""
for i in "${!pids[@]}"; do
    name="${phases[$i]}"
    if wait "${pids[$i]}"; then
        case "$name" in
            build) echo "$build_hash" > "$BUILD_STAMP" ;;
            kernels) echo "$kernel_hash" > "$KERNEL_STAMP"
                     tail -n 1 "$ROOT/build/bootstrap-kernels.log" >&2 ;;
            bytecode) echo "$bytecode_hash" > "$BYTECODE_STAMP" ;;
        esac
        say "$name: done ($(cat "$ROOT/build/bootstrap-$name.time"))"
    else
        tail -n 40 "$ROOT/build/bootstrap-$name.log" >&2
        say "$name: failed (its whole output: build/bootstrap-$name.log)"
        failed="$failed $name"
    fi
done
[ -z "$failed" ] || die "phase(s)$failed failed"

note "ready in $(since "$t_start"): source tools/env.sh, or use ./rins and ./run-tests"
