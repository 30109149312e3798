#!/usr/bin/env bash
# The installed-package smoke test: install the wheel in DIST_DIR into a fresh venv of
# PYTHON outside the source tree and run the command line and an import tour from
# another folder. Every file that a process of that venv opens inside the source tree
# is recorded (.ci/sitecustomize_guard.py) and fails the test.
#
#   bash .ci/installed.sh PYTHON DIST_DIR
set -euo pipefail
PY=$1
DIST=$(cd "$2" && pwd)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WHEEL=$(ls "$DIST"/featherbond-*.whl)
TMP=$(mktemp -d /tmp/featherbond-installed.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
case "$TMP" in "$ROOT"/*) echo "installed: $TMP is inside the source tree"; exit 1;; esac
ver=$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
t0=$(date +%s)
"$PY" -m venv "$TMP/venv"
V="$TMP/venv/bin"
# a current pip resolves the dependencies faster than the one venv bundles
"$V/python" -m pip install --quiet --upgrade pip > "$TMP/pip.log" 2>&1 || true
"$V/python" -m pip install --quiet "$WHEEL" >> "$TMP/pip.log" 2>&1 \
  || { grep -v "is ignored" "$TMP/pip.log"; echo "installed ($ver): pip could not install the wheel"; exit 1; }
"$V/python" -c 'import featherbond' # the install worked
SITE=$("$V/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
cp "$ROOT/.ci/sitecustomize_guard.py" "$SITE/sitecustomize.py"
t1=$(date +%s)

# the user's folder, with an example model and a small study of their own
W="$TMP/work"
mkdir -p "$W"
cp "$ROOT/examples/models/dc_motor.toml" "$W/"
"$V/python" - "$ROOT/examples/studies/feathers.toml" "$W/small.toml" <<'PYEOF'
import sys, tomllib, tomli_w
spec = tomllib.load(open(sys.argv[1], "rb"))       # the example study, made small
spec["study"]["name"] = "small"
spec["fixed"]["t_end"] = 0.5
spec["fixed"]["gust_start"] = 0.1  # the gust arrives within the short run
spec["fixed"]["warm_up_s"] = 4.0
spec["vary"] = {"feathers_per_wing": [0, 2], "gust_amplitude": [25.0]}
open(sys.argv[2], "wb").write(tomli_w.dumps(spec).encode())
PYEOF
export FEATHERBOND_FORBIDDEN_ROOT="$ROOT" FEATHERBOND_FORBIDDEN_LOG="$TMP/forbidden.log"
export MPLBACKEND=Agg
: > "$FEATHERBOND_FORBIDDEN_LOG"
cd "$W"
unset PYTHONPATH
fail() { echo "installed ($ver): $*"; exit 1; }
# the guard itself: a read of the source tree must be caught
"$V/python" -c "open('$ROOT/pyproject.toml').close()"
[ "$(wc -l < "$FEATHERBOND_FORBIDDEN_LOG")" = 1 ] || fail "the source-tree guard caught nothing"
: > "$FEATHERBOND_FORBIDDEN_LOG"
run() { echo "+ $*" >&2; "$@" || fail "'$*' exited $?"; }

a=$("$V/featherbond" --version); b=$("$V/python" -m featherbond --version)
[ "$a" = "$b" ] || fail "'featherbond --version' says '$a', 'python -m featherbond' says '$b'"
run "$V/featherbond" reproduce --quick --out rq --no-progress --quiet > reproduce.txt
[ -s rq/index.html ] && [ -s rq/headline.json ] || fail "reproduce wrote no report"
run "$V/featherbond" simulate --feathers-per-wing 8 --gust 25 --t-end 1 --out run.csv
[ "$(wc -l < run.csv)" -gt 100 ] || fail "simulate wrote $(wc -l < run.csv) lines"
run "$V/python" -m featherbond model dc_motor.toml --equations --t-end 1 --linearize ss.npz \
    > model.txt
[ -s ss.npz ] || fail "model wrote no ss.npz"
run "$V/featherbond" sweep small.toml --out sweep --workers 1 --no-progress
[ -s sweep/report.html ] && [ -s sweep/results.parquet ] || fail "sweep wrote no report"
"$V/python" -c "import pandas as pd, sys; df = pd.read_parquet('sweep/results.parquet'); \
sys.exit(0 if len(df) == 2 and (df['status'] == 'ok').all() else 1)" \
    || fail "a case of the small sweep failed (sweep/results.parquet)"
if command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1; then
  # the FMU export compiles the packaged C sources and FMI headers
  run "$V/featherbond" fmu dc_motor.toml --out dc_motor.fmu
  "$V/python" -c "import sys, zipfile; sys.exit('modelDescription.xml' not in zipfile.ZipFile('dc_motor.fmu').namelist())" \
    || fail "fmu wrote no FMU"
fi
if command -v dot >/dev/null 2>&1; then
  run "$V/featherbond" draw feather --out feather.svg
  grep -q "<svg" feather.svg || fail "draw wrote no SVG"
fi
"$V/python" - < "$ROOT/.ci/import_tour.py" || fail "the import tour failed"
if [ -s "$FEATHERBOND_FORBIDDEN_LOG" ]; then
  echo "installed ($ver): the installed package read files of the source tree:"
  sort -u -k2 "$FEATHERBOND_FORBIDDEN_LOG" | head -20
  exit 1
fi
t2=$(date +%s)
echo "installed ($ver): wheel installed in $((t1 - t0)) s; commands and import tour passed" \
     "from $W in $((t2 - t1)) s; no file of the source tree was read"
