#!/usr/bin/env bash
# The Debian package on a clean machine (issue 11): builds the .deb with CPack from BUILD_DIR,
# makes a minimal Debian 12 root with debootstrap (only Debian's own packages, nothing of this
# machine's), installs the package there with apt, which must find every dependency it declares,
# and runs what it installed: `mimesh --version`, a resample of the bundled bunny checked closed
# by the installed `mimesh check`, and the Python module on the same sample.
#
#   scripts/check_deb.sh [BUILD_DIR] [ROOT]     (defaults: build, a fresh folder under /work/tmp or /tmp)
#
# Needs root (debootstrap, chroot) and Debian's mirror; takes about 2 minutes and 400 MB for a
# fresh ROOT, which is removed at the end unless KEEP=1 (a kept ROOT is reused: only the
# package is reinstalled). Not part of .ci/run: it downloads a whole base system.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
ROOT=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-deb.XXXXXX")}
MIRROR=${MIRROR:-http://deb.debian.org/debian}
[[ ${KEEP:-0} == 1 ]] || trap 'umount "$ROOT/proc" 2>/dev/null || true; rm -rf "$ROOT"' EXIT

command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >&2
(cd "$BUILD" && cpack -G DEB >/dev/null)
deb=$(ls -t "$BUILD"/mimesh_*_amd64.deb | head -1)
echo "check_deb: $deb ($(du -h "$deb" | cut -f1))"
[[ -x $ROOT/usr/bin/apt-get ]] || debootstrap --variant=minbase bookworm "$ROOT" "$MIRROR" >/dev/null
cp "$deb" "$ROOT/tmp/mimesh.deb"
cp docs/examples/bunny.ply "$ROOT/tmp/bunny.ply"
mountpoint -q "$ROOT/proc" || mount -t proc proc "$ROOT/proc"
in_root() { chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root "$@"; }
in_root apt-get update -qq
in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq /tmp/mimesh.deb >/dev/null
in_root mimesh --version
in_root mimesh resample /tmp/bunny.ply -o /tmp/out.ply --cells 100000 -q
in_root mimesh check /tmp/out.ply | head -1 | grep -q "closed, manifold, oriented" ||
  { echo "check_deb: the installed mimesh's output is not closed" >&2; exit 1; }
in_root python3 -c "import mimesh; v, f = mimesh.read_mesh('/tmp/bunny.ply'); rv, rf = mimesh.resample(v, f, cells=20000); print('python: mimesh', mimesh.__version__, 'from', mimesh.__file__, '->', rf.shape[0], 'triangles')"
echo "check_deb: the package installs and runs on a fresh Debian 12 ($ROOT)"
