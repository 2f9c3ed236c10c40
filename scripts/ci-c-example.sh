#!/usr/bin/env bash
# CI: the C API as a C99 autopilot module sees it. Checks the header alone with a strict C99
# compiler, builds examples/c/flow_and_land (C99, -pedantic), runs it on the sample flight in
# PGM and in raw UYVY frames, and requires
#   - its flow rows to equal `landsight flow`'s on the same frames, byte for byte;
#   - its judgement of the last frame (a UYVY model fed UYVY directly) to equal
#     `landsight predict`'s: eps-hat, the landing cell, its offsets and move;
#   - a non-zero exit on an error status (a missing model, a grey frame for a UYVY model).
# Uses the release build in build/ (scripts/test.sh made it).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
cc -std=c99 -Wall -Wextra -pedantic -Werror -fsyntax-only -x c include/landsight/landsight.h
cmake --build --preset default --target flow_and_land landsight
ex="$build/examples/c/flow_and_land"
ls_cli="$build/landsight"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$ls_cli" sample "$tmp/pgm" --frames 40 --format pgm
"$ls_cli" sample "$tmp/uyvy" --frames 40 --format uyvy

# A UYVY model: the one flown on the AR.Drone 2 when the shared data is there, else a synthetic
# one in the same on-board text format (30 textons of 6x6 UYVY pixels, a linear map).
ssl=../shared/data/paparazzi-ssl
if [[ -f $ssl/Dictionary_00000.dat && -f $ssl/LinearMap_00000.dat ]]; then
  dict=$ssl/Dictionary_00000.dat map=$ssl/LinearMap_00000.dat
else
  echo "(shared/data/paparazzi-ssl absent: a synthetic on-board model instead)"
  dict=$tmp/dict.dat map=$tmp/map.dat
  awk 'BEGIN { for (i = 0; i < 2160; ++i) print (i * 37 + int(i / 72) * 11) % 256 }' >"$dict"
  awk 'BEGIN { print 0.1; for (k = 0; k < 30; ++k) print (k % 7) * 0.05 - 0.1 }' >"$map"
fi
"$ls_cli" model import-paparazzi --dictionary "$dict" --linear-map "$map" -o "$tmp/ssl.lsm"

# Flow: the example's rows (up to its first blank line) against the command's.
"$ls_cli" flow "$tmp/pgm/frames" >"$tmp/cli.csv"
"$ex" "$tmp/pgm/frames" >"$tmp/pgm.out"
"$ex" "$tmp/uyvy/frames" --size 320x240 --model "$tmp/ssl.lsm" --threshold 1e6 --height 2 >"$tmp/uyvy.out"
for out in pgm uyvy; do
  awk 'NF == 0 { exit } { print }' "$tmp/$out.out" >"$tmp/$out.csv"
  if ! cmp -s "$tmp/cli.csv" "$tmp/$out.csv"; then
    echo "flow_and_land ($out frames) and landsight flow differ:" >&2
    diff "$tmp/cli.csv" "$tmp/$out.csv" | head -20 >&2
    exit 1
  fi
done
echo "flow: $(($(wc -l <"$tmp/cli.csv") - 1)) pairs equal to landsight flow (PGM and UYVY frames)"

# Appearance: the last frame judged by the example and by the command.
last=$(ls "$tmp/uyvy/frames" | sort | tail -1)
"$ls_cli" predict "$tmp/uyvy/frames/$last" --size 320x240 --model "$tmp/ssl.lsm" --grid 3x3 --threshold 1e6 \
  --height 2 --json >"$tmp/predict.json"
python3 - "$tmp/predict.json" "$tmp/uyvy.out" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
lines = open(sys.argv[2]).read().split("\n\n", 1)[1].split("\n")
whole = lines[0].split()
land = lines[1].split()
def after(words, key, n=1):
    i = words.index(key)
    return words[i + 1:i + 1 + n]
l = p["landing"]
checks = [
    ("eps_hat", float(after(whole, "eps_hat")[0]), p["eps_hat"], 1e-6),
    ("landing row", int(after(land, "row")[0]), l["row"], 0),
    ("landing col", int(after(land, "col")[0]), l["col"], 0),
    ("landing eps_hat", float(after(land, "eps_hat")[0]), l["eps_hat"], 1e-6),
    ("offset x", float(after(land, "offset", 2)[0]), l["offset_x_px"], 6e-3),
    ("offset y", float(after(land, "offset", 2)[1]), l["offset_y_px"], 6e-3),
    ("move x", float(after(land, "move", 2)[0]), l["move_x_m"], 6e-5),
    ("move y", float(after(land, "move", 2)[1]), l["move_y_m"], 6e-5),
]
bad = [c for c in checks if abs(c[1] - c[2]) > c[3]]
for name, ex, cli, _ in bad:
    print(f"{name}: flow_and_land {ex} != landsight predict {cli}", file=sys.stderr)
safe = after(land, "safe")[0]
if safe != ("yes" if l["safe"] else "no"):
    bad.append(1)
    print(f"safe: flow_and_land {safe} != landsight predict {l['safe']}", file=sys.stderr)
if bad:
    sys.exit(1)
print("judgement equal to landsight predict:", lines[0], "|", lines[1])
PY

# Errors end the example with a non-zero status and the API's message.
if "$ex" "$tmp/pgm/frames" --model "$tmp/no-such.lsm" >/dev/null 2>"$tmp/err"; then
  echo "flow_and_land succeeded with a missing model" >&2
  exit 1
fi
grep -q "LS_IO_ERROR" "$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
if "$ex" "$tmp/pgm/frames" --model "$tmp/ssl.lsm" >/dev/null 2>"$tmp/err"; then
  echo "flow_and_land judged a grey frame with a UYVY model" >&2
  exit 1
fi
grep -q "LS_BAD_FRAME" "$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
echo "errors: $(head -c 200 "$tmp/err")"
