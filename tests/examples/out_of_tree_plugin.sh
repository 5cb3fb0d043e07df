#!/usr/bin/env bash
# Installs slvnav from the build tree into a temporary prefix, builds examples/baro_height against it with
# find_package(slvnav), runs its unit test (written with the installed SDK test kit, slvnav::testing), checks that it
# exports only the two manifest functions, loads the plugin into the installed engine, and checks that fusing the
# barometer bounds the INS height error on the EuRoC replay.
set -euo pipefail
src=$1 build=$2 cxx=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/examples/baro_height" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" \
      -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" >/dev/null
test -f "$work/build/slvnav_baro_height.so"
ctest --test-dir "$work/build" --output-on-failure >/dev/null
# The installed slvnav_add_plugin() gives it the in-tree defaults: only the two manifest functions are exported.
exports=$(nm -D --defined-only "$work/build/slvnav_baro_height.so" | awk '{print $3}' | sort | tr '\n' ' ')
[ "$exports" = "slvnav_plugin_abi slvnav_plugin_manifest " ] || { echo "exports: $exports" >&2; exit 1; }
"$work/prefix/bin/slvnav" plugins baro_height --plugin-path "$work/build" | grep -q "baro_height (source, slvnav_baro_height 1.0.0)"
"$work/prefix/bin/slvnav" compare "$src/examples/baro_height/euroc_baro.yaml" --plugin-path "$work/build" \
      --out "$work/out" --quiet
python3 - "$work/out/summary.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["methods"]
ins, baro = m["ins_only"]["metrics"]["height"]["rmse"], m["ins_baro"]["metrics"]["height"]["rmse"]
print(f"height RMSE: ins_only {ins:.3f} m, ins_baro {baro:.3f} m")
assert baro < 0.5 and baro < ins / 50, "the barometer did not bound the height"
assert m["ins_baro"]["updates_accepted"] > 1000
PY
echo "out-of-tree plugin: ok"
