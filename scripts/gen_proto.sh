#!/usr/bin/env bash
# Regenerates the Python protobuf modules for every .proto under proto/ into
# python/radarmap/proto_gen/ (or into $1, used by the test that checks the
# committed files are current). Files that declare a `service` also get gRPC
# stubs (*_pb2_grpc.py).
#
#   scripts/gen_proto.sh            # regenerate in place, then commit the result
#   scripts/gen_proto.sh /tmp/out   # generate elsewhere
#
# protoc writes imports as `from radarmap.v1 import x_pb2`, which would resolve
# to the radarmap package itself; they are rewritten to radarmap.proto_gen.radarmap.v1.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/python/radarmap/proto_gen}
PY=${PYTHON:-$ROOT/.venv/bin/python}
cd "$ROOT/proto"

mapfile -t PROTOS < <(find . -name '*.proto' | sed 's|^\./||' | LC_ALL=C sort)
mapfile -t SERVICES < <(grep -l -E '^[[:space:]]*service[[:space:]]' "${PROTOS[@]}" | LC_ALL=C sort || true)

mkdir -p "$OUT"
"$PY" -m grpc_tools.protoc -I . --python_out="$OUT" --pyi_out="$OUT" "${PROTOS[@]}"
if [ "${#SERVICES[@]}" -gt 0 ]; then
  "$PY" -m grpc_tools.protoc -I . --grpc_python_out="$OUT" "${SERVICES[@]}"
fi

# Package markers and absolute imports under radarmap.proto_gen.
find "$OUT" -type d -exec sh -c 'for d; do [ -f "$d/__init__.py" ] || : > "$d/__init__.py"; done' _ {} +
printf '"""Generated protobuf modules (scripts/gen_proto.sh); do not edit."""\n' > "$OUT/__init__.py"
find "$OUT" -name '*_pb2*.py' -o -name '*_pb2.pyi' | while read -r f; do
  sed -i -E 's/^from radarmap\.([A-Za-z0-9_.]+) import /from radarmap.proto_gen.radarmap.\1 import /' "$f"
done
