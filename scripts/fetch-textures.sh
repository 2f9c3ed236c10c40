#!/usr/bin/env bash
# Fetches the texture photographs of the renderer's catalogue (src/synth/texture.cpp) from
# Debian packages, without installing them: `apt-get download` the .debs (no dependencies),
# unpack them with `dpkg-deb -x` in a temporary folder and copy only the catalogue's files.
#   DIR/skimage/  grass.png gravel.png brick.png    (python3-skimage: skimage/data/)
#   DIR/gimp/     Stone/rock.pat Wood/wood1.pat ... (gimp-data: /usr/share/gimp/2.0/patterns/)
#   DIR/SOURCES.txt                 packages, versions, licences of the copied files
#   DIR/skimage/COPYRIGHT, DIR/gimp/COPYRIGHT   the packages' copyright files
# Nothing third-party is committed: DIR defaults to <repo>/textures (gitignored); the .debs are
# kept in <repo>/.cache/debs (gitignored) so a second run needs no network.
# Idempotent and quiet: does nothing when DIR already has every file. Works as root or not.
# Without the photographs the renderer uses procedural textures and says so.
# Usage: scripts/fetch-textures.sh [DIR]
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in
  -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
esac
[ "$#" -le 1 ] || { echo "usage: $0 [DIR]" >&2; exit 2; }
dir="${1:-$repo/textures}"
cache="$repo/.cache/debs"

# The catalogue's photographs (keep in sync with texture_catalogue(); a test checks it).
skimage_files=(grass.png gravel.png brick.png)
gimp_files=(
  Plant/leaves.pat Wood/bark.pat Stone/rock.pat Stone/stone33.pat Stone/ground1.pat
  Stone/granite1.pat Stone/slate.pat Stone/cracked.pat Stone/marble1.pat Stone/terra.pat
  Wood/wood1.pat Wood/walnut.pat Wood/pine.pat Wood/parque1.pat Wood/corkboard.pat
  Fabric/burlap.pat Animal/leather.pat Paper/crinklepaper.pat Water/pool.pat
)
skimage_src=usr/lib/python3/dist-packages/skimage/data
gimp_src=usr/share/gimp/2.0/patterns

complete=1
for f in "${skimage_files[@]}"; do [ -s "$dir/skimage/$f" ] || complete=0; done
for f in "${gimp_files[@]}"; do [ -s "$dir/gimp/$f" ] || complete=0; done
[ -s "$dir/SOURCES.txt" ] || complete=0
[ "$complete" = 0 ] || exit 0

fail() { echo "fetch-textures: $*" >&2; exit 1; }
if ! command -v apt-get >/dev/null || ! command -v dpkg-deb >/dev/null; then
  fail "apt-get and dpkg-deb are needed (Debian or Ubuntu); the renderer falls back to procedural textures"
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/landsight-textures.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# The newest cached .deb of a package, if any.
cached_deb() {
  find "$cache" -maxdepth 1 -name "$1_*.deb" 2>/dev/null | sort -V | tail -n 1
}

download() {  # into $tmp/dl, then moved to the cache
  mkdir -p "$tmp/dl"
  local opts=(-q)
  if [ "$(id -u)" -eq 0 ]; then
    # apt downloads as the unprivileged user _apt: give it a folder it may write to.
    if id _apt >/dev/null 2>&1; then chown _apt "$tmp/dl"; chmod 755 "$tmp"
    else opts+=(-o APT::Sandbox::User=root); fi
  fi
  (cd "$tmp/dl" && apt-get download "${opts[@]}" "$@") >"$tmp/apt.log" 2>&1
}

needed=()
for p in python3-skimage gimp-data; do [ -n "$(cached_deb "$p")" ] || needed+=("$p"); done
if [ "${#needed[@]}" -gt 0 ]; then
  if ! download "${needed[@]}"; then
    # Package lists may be missing (a fresh container): refresh once when we may.
    if [ "$(id -u)" -eq 0 ] && apt-get update -qq >/dev/null 2>&1 && download "${needed[@]}"; then :
    else
      sed 's/^/  /' "$tmp/apt.log" | tail -n 5 >&2
      fail "apt-get download ${needed[*]} failed (offline, or no package lists: apt-get update);" \
           "the renderer falls back to procedural textures"
    fi
  fi
  mkdir -p "$cache"
  mv -f "$tmp"/dl/*.deb "$cache"/
fi

skimage_deb="$(cached_deb python3-skimage)"
gimp_deb="$(cached_deb gimp-data)"
mkdir -p "$tmp/x"
dpkg-deb -x "$skimage_deb" "$tmp/x" || fail "cannot unpack $skimage_deb"
dpkg-deb -x "$gimp_deb" "$tmp/x" || fail "cannot unpack $gimp_deb"

copy() {  # src dst
  [ -s "$1" ] || fail "${1#"$tmp/x/"} is not in the package (catalogue out of date?)"
  mkdir -p "$(dirname "$2")"
  cp "$1" "$2.part" && mv -f "$2.part" "$2"
}
for f in "${skimage_files[@]}"; do copy "$tmp/x/$skimage_src/$f" "$dir/skimage/$f"; done
for f in "${gimp_files[@]}"; do copy "$tmp/x/$gimp_src/$f" "$dir/gimp/$f"; done
cp "$tmp/x/usr/share/doc/python3-skimage/copyright" "$dir/skimage/COPYRIGHT"
cp "$tmp/x/usr/share/doc/gimp-data/copyright" "$dir/gimp/COPYRIGHT"

# The licence notes of the copied files: each skimage image's own notes (its docstring in
# skimage/data/_fetchers.py) and the copyright files' headline licences.
skimage_notes() {
  local name
  for f in "${skimage_files[@]}"; do
    name="${f%.png}"
    echo "  $f:"
    awk -v fn="def $name():" '
      index($0, fn) == 1 { on = 1; next }
      on && /^    Notes/ { notes = 1; getline; next }
      on && notes && (/^    """/ || /^def /) { exit }
      on && notes && /^ *$/ { blank++; next }
      on && notes { for (; blank > 0; blank--) print ""; print }
    ' "$tmp/x/$skimage_src/_fetchers.py"
  done
}
headline() { grep -m 1 -A 0 '^License:' "$1" | sed 's/^License: *//'; }
version() { dpkg-deb -f "$1" Version; }
{
  echo "Texture photographs for landsight's renderer, copied by scripts/fetch-textures.sh from"
  echo "Debian packages (not installed, not committed). Each file keeps its package's licence."
  echo
  echo "python3-skimage $(version "$skimage_deb") ($(basename "$skimage_deb"))"
  echo "  from /$skimage_src/ to skimage/: ${skimage_files[*]}"
  echo "  package licence (usr/share/doc/python3-skimage/copyright, copied to skimage/COPYRIGHT):"
  echo "    $(headline "$tmp/x/usr/share/doc/python3-skimage/copyright")"
  echo "  notes of the images (skimage/data/_fetchers.py):"
  skimage_notes
  echo
  echo "gimp-data $(version "$gimp_deb") ($(basename "$gimp_deb"))"
  echo "  from /$gimp_src/ to gimp/: ${gimp_files[*]}"
  echo "  package licence (usr/share/doc/gimp-data/copyright, 'Files: *', copied to gimp/COPYRIGHT):"
  echo "    $(headline "$tmp/x/usr/share/doc/gimp-data/copyright")"
  echo "    Upstream: $(sed -n 's/^Source: *//p' "$tmp/x/usr/share/doc/gimp-data/copyright" | head -n 1)"
} >"$dir/SOURCES.txt.part"
mv -f "$dir/SOURCES.txt.part" "$dir/SOURCES.txt"
