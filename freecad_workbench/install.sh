#!/bin/sh
# Install the FFC workbench into FreeCAD by symlinking this folder as <Mod>/FFC.
#   <Mod> = $FREECAD_USER_HOME/Mod when FREECAD_USER_HOME is set, else ~/.local/share/FreeCAD/Mod
#   (FreeCAD >= 0.20 on Linux).
# Usage: freecad_workbench/install.sh [--uninstall] [--mod-dir DIR]
set -eu
here=$(cd "$(dirname "$0")" && pwd -P)
if [ -n "${FREECAD_USER_HOME:-}" ]; then
    mod_dir="$FREECAD_USER_HOME/Mod"
else
    mod_dir="$HOME/.local/share/FreeCAD/Mod"
fi
action=install
while [ $# -gt 0 ]; do
    case "$1" in
        --uninstall) action=uninstall ;;
        --mod-dir) shift; mod_dir="$1" ;;
        -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
        *) echo "error: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done
target="$mod_dir/FFC"
if [ "$action" = uninstall ]; then
    if [ -L "$target" ]; then rm "$target"; echo "removed $target"; else echo "nothing to remove at $target"; fi
    exit 0
fi
mkdir -p "$mod_dir"
if [ -e "$target" ] && [ ! -L "$target" ]; then
    echo "error: $target exists and is not a symlink; move it away first" >&2
    exit 2
fi
ln -sfn "$here" "$target"
echo "FFC workbench: $target -> $here"
repo_ffc="$(dirname "$here")/.venv/bin/ffc"
if command -v ffc >/dev/null 2>&1; then
    echo "ffc CLI: $(command -v ffc) (on PATH)"
elif [ -x "$repo_ffc" ]; then
    echo "ffc CLI: $repo_ffc (found by the workbench next to the repository)"
else
    echo "warning: no ffc CLI found yet: install ffc-cad (pip install -e '.[build123d]') or set FFC_EXECUTABLE" >&2
fi
