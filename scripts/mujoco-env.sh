# Source this to build and run gaitlab's MuJoCo engine (`--features mujoco`):
#   source scripts/mujoco-env.sh && cargo test --features mujoco
# It installs MuJoCo 3.17.0 from PyPI's wheel when it is missing (the version mujoco-rs 7.0.0
# binds), links the library under the name the linker looks for (a wheel holds no symlinks), and
# points the build and the loader at it.
_gaitlab_mujoco() {
    local site lib dir
    site="$(python3 -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))' 2>/dev/null || true)"
    if [ -z "$site" ] || ! python3 -c 'import mujoco, sys; sys.exit(mujoco.__version__ != "3.17.0")' 2>/dev/null; then
        python3 -m pip install -q "mujoco==3.17.0" || return 1
        site="$(python3 -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')" || return 1
    fi
    lib="$site/libmujoco.so.3.17.0"
    [ -f "$lib" ] || { echo "mujoco-env: $lib is missing" >&2; return 1; }
    dir="${XDG_CACHE_HOME:-$HOME/.cache}/gaitlab-mujoco"
    mkdir -p "$dir"
    ln -sf "$lib" "$dir/libmujoco.so"
    ln -sf "$lib" "$dir/libmujoco.so.3.17.0"
    export MUJOCO_DYNAMIC_LINK_DIR="$dir"
    export LD_LIBRARY_PATH="$dir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
}
_gaitlab_mujoco
