#!/usr/bin/env bash
# Builds the radarmap wheel, installs it into a fresh venv outside the checkout and runs the tool as a
# `pip install`ed user would: demo, serve + status + record, gui. The wheel must hold the whole tool (the
# sensor server runs from the extension module), so nothing here may reach back into the checkout.
#   bash scripts/wheel_smoke.sh [WORK_DIR]      (default: a new temporary directory, removed afterwards)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=${1:-$(mktemp -d /tmp/radarmap-wheel.XXXXXX)}
KEEP=${1:+1}
mkdir -p "$WORK"
PY=${PYTHON:-python3}
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  [ -n "$KEEP" ] || rm -rf "$WORK"
}
trap cleanup EXIT
step() { echo "wheel smoke: $*" >&2; }

# Wait until FILE contains PATTERN (a server or GUI printing its address), or fail after 60 s.
wait_for_line() {
  local file=$1 pattern=$2 pid=$3
  for _ in $(seq 600); do
    if grep -q "$pattern" "$file" 2>/dev/null; then return 0; fi
    if ! kill -0 "$pid" 2>/dev/null; then cat "$file" >&2; return 1; fi
    sleep 0.1
  done
  cat "$file" >&2
  return 1
}

step "building the wheel"
"$ROOT/.venv/bin/maturin" build --release -q -m "$ROOT/crates/radarmap-py/Cargo.toml" -o "$WORK/wheels" \
  > "$WORK/maturin.log" 2>&1 || { cat "$WORK/maturin.log" >&2; exit 1; }
WHEEL=$(ls "$WORK"/wheels/radarmap-*.whl)

step "installing $(basename "$WHEEL") into a fresh venv"
"$PY" -m venv "$WORK/venv"
"$WORK/venv/bin/pip" install -q "$WHEEL"
cd "$WORK"  # outside the checkout: no target/, no python/ on the path
BIN="$WORK/venv/bin"
export -n RADARMAP_SERVER_BIN 2>/dev/null || true
unset RADARMAP_SERVER_BIN
export PATH="$BIN:/usr/bin:/bin"  # no cargo, no checkout binaries

step "radarmap demo"
"$BIN/radarmap" demo -o "$WORK/demo" --duration 5 > "$WORK/demo.log" 2>&1 || { cat "$WORK/demo.log" >&2; exit 1; }
for f in map.yaml map.pgm map.png walls.geojson; do
  [ -s "$WORK/demo/$f" ] || { echo "wheel smoke: demo wrote no $f" >&2; ls -R "$WORK/demo" >&2; exit 1; }
done

step "radarmap serve + status + record"
"$BIN/radarmap" serve --scene indoor --bind 127.0.0.1:0 > "$WORK/serve.log" 2>&1 &
PIDS+=($!)
wait_for_line "$WORK/serve.log" "listening on" "${PIDS[-1]}"
ADDR=$(grep -o "listening on [^ ]*" "$WORK/serve.log" | head -1 | awk '{print $3}')
"$BIN/radarmap" status --server "$ADDR" --json > "$WORK/status.json"
grep -q '"health"' "$WORK/status.json" || { cat "$WORK/status.json" >&2; exit 1; }
"$BIN/radarmap" record --server "$ADDR" -o "$WORK/rec.mcap" --count 20 > "$WORK/record.log" 2>&1 \
  || { cat "$WORK/record.log" >&2; exit 1; }
[ -s "$WORK/rec.mcap" ] || { echo "wheel smoke: record wrote nothing" >&2; exit 1; }

step "radarmap gui --server"
"$BIN/radarmap" gui --server "$ADDR" --no-browser --port 0 --output-dir "$WORK/gui" > "$WORK/gui.log" 2>&1 &
PIDS+=($!)
wait_for_line "$WORK/gui.log" "http://127.0.0.1:" "${PIDS[-1]}"
URL=$(grep -o "http://127.0.0.1:[0-9]*/" "$WORK/gui.log" | head -1)
"$BIN/python" - "$URL" <<'PYEOF'
import sys, urllib.request
page = urllib.request.urlopen(sys.argv[1], timeout=10).read().decode()
assert "<html" in page.lower(), page[:200]
PYEOF
step "passed (demo, serve + status + record, gui from $(basename "$WHEEL"))"
