#!/usr/bin/env bash
# Behaviour check for refactors (issue 19): run a fixed set of commands with two builds of
# accelbench and say which outputs differ. Not a CTest (it needs a second, older build).
#   tests/tools/compare_outputs.sh OLD/apps/accelbench NEW/apps/accelbench [WORKDIR]
# Compared: `info --json` on nine scenes; per cross-check result row (every accelerator, every
# ray class, 300 rays) the records hash, identical/failed counts and classifications (timings
# left out); `spd balls --size 2`; `list`; a 48x48 Cornell-box render (pixels, with idiff when
# OpenImageIO's tools are installed); two error messages.
set -u
old=$1; new=$2; work=${3:-$(mktemp -d)}
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
py=$(command -v python3)
run() {
  local ab=$1 out=$2 i=0
  mkdir -p "$out"
  for s in spd:balls:2 spd:tetra:4 spd:gears:1 spd:rings:2 soup:3000:3 sphere:5000 \
           "$src/scenes/cornell-box.json" "$src/scenes/bunny.json" "$src/scenes/motion-blur.json"; do
    i=$((i + 1))
    "$ab" info "$s" --json > "$out/info-$i.json" 2> "$out/info-$i.err"
    "$ab" crosscheck "$s" --accels all --count 300 --json "$out/cc-$i.json" > /dev/null 2>&1
    "$py" - "$out/cc-$i.json" > "$out/cc-$i.rows" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
for s in d["scenes"]:
    for r in s["results"]:
        print(s["scene"].split("/")[-1], r.get("accel", "").split(":")[0], r.get("class"),
              r.get("rays"), r.get("identical"), r.get("failed"), r.get("records_hash"),
              json.dumps(r.get("classified"), sort_keys=True))
print("failed", d["failed"])
PY
    rm -f "$out/cc-$i.json"
  done
  "$ab" spd balls --size 2 > "$out/spd-balls.nff"
  "$ab" list > "$out/list.txt"
  "$ab" render "$src/scenes/cornell-box.json" --size 48x48 --out "$out/cornell.exr" > /dev/null 2>&1
  "$ab" info nonesuch:1 > /dev/null 2> "$out/err-spec.txt"; echo "exit $?" >> "$out/err-spec.txt"
  "$ab" info /nonexistent.obj > /dev/null 2> "$out/err-file.txt"; echo "exit $?" >> "$out/err-file.txt"
}
run "$old" "$work/old"
run "$new" "$work/new"
status=0
for f in $(cd "$work/old" && ls); do
  if [[ $f == *.exr ]] && command -v idiff > /dev/null; then
    idiff -q "$work/old/$f" "$work/new/$f" > /dev/null 2>&1 || { echo "differs: $f (pixels)"; status=1; }
  elif [[ $f == *.json ]] && ! cmp -s "$work/old/$f" "$work/new/$f"; then
    # JSON: keys added (an extension) are listed but do not count; removed or changed ones do.
    "$py" - "$work/old/$f" "$work/new/$f" "$f" <<'PY' || status=1
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
added = sorted(set(b) - set(a))
bad = sorted(k for k in a if a[k] != b.get(k, object()))
print("%s: added keys %s" % (sys.argv[3], added) if added else "", end="\n" if added else "")
if bad:
    print("differs: %s, keys removed or changed: %s" % (sys.argv[3], bad))
sys.exit(1 if bad else 0)
PY
  elif ! cmp -s "$work/old/$f" "$work/new/$f"; then
    echo "differs: $f"; diff "$work/old/$f" "$work/new/$f" | head -6; status=1
  fi
done
rows=$(cat "$work"/old/cc-*.rows | wc -l)
echo "compared $(ls "$work/old" | wc -l) outputs ($rows cross-check rows) in $work"
exit $status
