#!/usr/bin/env bash
# Checks that an installed mimesh works for a user: installs the build in BUILD_DIR into a
# temporary prefix, builds examples/ against it with find_package(mimesh CONFIG REQUIRED), runs
# every example, builds one with pkg-config instead, and imports the Python module from there.
#   scripts/check_install.sh [BUILD_DIR]      (default: build; takes well under a minute)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
root="$PWD"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"

cmake --install "$build" --prefix "$prefix" >/dev/null
test -x "$prefix/bin/mimesh"
if find "$prefix/include" -name '*.h' | grep -v -E '/mi/(mimesh|status|version)\.h$'; then
  echo "check_install: internal headers were installed (above)" >&2
  exit 1
fi

cmake -S examples -B "$tmp/examples" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/examples" -j "$(nproc)" >/dev/null
ex="$tmp/examples"
"$ex/resample_in_memory"
"$ex/resample_file" docs/examples/bunny.ply "$tmp/bunny_mi.ply" 64 2>/dev/null
"$prefix/bin/mimesh" check "$tmp/bunny_mi.ply" >/dev/null
"$ex/lod_pyramid" docs/examples/bunny.ply "$tmp/bunny" 3
"$ex/csg_scene" "$tmp/bracket.ply"
"$prefix/bin/mimesh" check "$tmp/bracket.ply" >/dev/null

# pkg-config: the same example from the flags alone.
PKG_CONFIG_PATH="$(dirname "$(find "$prefix" -name mimesh.pc)")" \
  sh -c 'c++ examples/resample_in_memory.cpp -o "$1" $(pkg-config --cflags --libs mimesh)' _ "$tmp/pc_example"
"$tmp/pc_example" >/dev/null

module="$(find "$prefix" -name 'mimesh*.so' | head -n 1)"
if [ -n "$module" ]; then
  # From a folder outside the tree, so that only the installed module can be found.
  (cd "$tmp" && PYTHONPATH="$(dirname "$module")" /usr/bin/python3 - "$root/docs/examples/bunny.ply" "$prefix" <<'PY'
import sys
import mimesh
assert mimesh.__file__.startswith(sys.argv[2]), mimesh.__file__
v, f = mimesh.read_mesh(sys.argv[1])
rv, rf = mimesh.resample(v, f, cells=20000)
print("python: mimesh", mimesh.__version__, "from", mimesh.__file__, "->", rf.shape[0], "triangles")
PY
  )
fi
echo "check_install: the installed package works ($prefix)"
