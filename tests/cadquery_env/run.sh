#!/usr/bin/env bash
# `make test-cq`: ffc-cad in a CadQuery 2.8 environment (cadquery's OCP 7.9, no build123d).
#
# Builds $CQ_VENV the way a CadQuery user would: `pip install cadquery==2.8.0`, then
# `pip install -e '.[cadquery,test]'`, and runs tests/cadquery_env (+ the OCP compatibility test) in it.
# Wheels are kept in a wheelhouse under ~/.cache (CI clones fresh, the machine keeps ~/.cache): a warm
# wheelhouse installs offline. With a cold wheelhouse and no registry the run is skipped, saying why.
# The venv is reused while it is newer than pyproject.toml.
set -euo pipefail
cd "$(dirname "$0")/../.."

PYTHON=${PYTHON:-python3}
VENV=${CQ_VENV:-.venv-cq}
WHEELHOUSE=${FFC_WHEELHOUSE:-${XDG_CACHE_HOME:-$HOME/.cache}/ffc-cad/wheelhouse-cq}
CADQUERY=cadquery==2.8.0
STAMP=$VENV/.installed

pip_offline() { "$VENV/bin/pip" install --quiet --no-index --find-links "$WHEELHOUSE" "$@"; }

install() {
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
    mkdir -p "$WHEELHOUSE"
    # what the two installs need, as wheels: cadquery and its deps, ffc-cad's deps, the build backend
    local reqs
    reqs=$("$PYTHON" - <<'EOF'
import tomllib
p = tomllib.load(open("pyproject.toml", "rb"))
extras = p["project"]["optional-dependencies"]
print("\n".join(p["project"]["dependencies"] + extras["cadquery"] + extras["test"] + p["build-system"]["requires"]))
EOF
)
    printf '%s\n' "$CADQUERY" "$reqs" > "$VENV/requirements.txt"
    if ! pip_offline --dry-run -r "$VENV/requirements.txt" >/dev/null 2>&1; then  # wheelhouse incomplete
        echo "test-cq: filling the wheelhouse $WHEELHOUSE"
        if ! "$VENV/bin/pip" download --quiet -d "$WHEELHOUSE" -r "$VENV/requirements.txt"; then
            local probe reachable=1
            probe=$(mktemp -d)
            "$VENV/bin/pip" download --quiet --no-deps --no-cache-dir --timeout 20 --retries 1 \
                -d "$probe" "$CADQUERY" >/dev/null 2>&1 || reachable=0
            rm -rf "$probe"
            if [ "$reachable" = 0 ]; then
                echo "test-cq SKIPPED: the package registry is unreachable and $WHEELHOUSE lacks wheels for $CADQUERY"
                rm -rf "$VENV"
                exit 0
            fi
            echo "test-cq: pip download failed with the registry reachable" >&2
            exit 1
        fi
    fi
    # the user's order: CadQuery first, then ffc-cad with the extra that must keep CadQuery's OCP
    pip_offline "$CADQUERY"
    pip_offline -e '.[cadquery,test]'
    touch "$STAMP"
}

if [ ! -f "$STAMP" ] || [ pyproject.toml -nt "$STAMP" ]; then
    t0=$(date +%s)
    install
    echo "test-cq: $VENV installed in $(( $(date +%s) - t0 )) s"
fi
"$VENV/bin/python" -m pytest -q -p no:cacheprovider tests/cadquery_env tests/test_occt_compat.py
