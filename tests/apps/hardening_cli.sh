#!/bin/sh
# The CLI's promises about bad input, outputs and signals (docs/io.md, hardening), end to end on
# a synthetic sequence (no shared data needed):  DSC=<dsc binary> PYTHON=python3 hardening_cli.sh
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect_code() {  # expect_code CODE WHAT -- command...
  want=$1; what=$2; shift 3
  "$@" >"$T/stdout" 2>"$T/stderr"; got=$?
  [ "$got" -eq "$want" ] || { cat "$T/stderr"; fail "$what: exit $got, expected $want"; }
}
no_temporaries() { [ -z "$(find "$T" -name '*.tmp.*')" ] || fail "temporary file left behind: $(find "$T" -name '*.tmp.*')"; }

"${PYTHON:-python3}" "$HERE/make_sequence.py" "$T/seq" 40 --huge-point 5 || fail "make_sequence"
"${PYTHON:-python3}" "$HERE/make_sequence.py" "$T/long" 400 || fail "make_sequence long"

# A point at 3e19 m: every method describes the scan (M2DP used to segfault).
for m in m2dp sc isc iris; do
  expect_code 0 "loop --method $m on a huge point" -- "$DSC" loop --sequence "$T/seq" --method "$m" --out "$T/$m.csv"
  [ -s "$T/$m.csv" ] || fail "no CSV from $m"
done

# --out: a folder or a FIFO is refused with exit 2 naming it, and left as it was.
mkdir "$T/folder"; mkfifo "$T/fifo"
expect_code 2 "--out folder" -- "$DSC" loop --sequence "$T/seq" --method sc --out "$T/folder"
grep -q "$T/folder: is a directory" "$T/stderr" || fail "--out folder message: $(cat "$T/stderr")"
expect_code 2 "--out FIFO" -- timeout 20 "$DSC" loop --sequence "$T/seq" --method sc --out "$T/fifo"
grep -q "$T/fifo: is a FIFO" "$T/stderr" || fail "--out FIFO message: $(cat "$T/stderr")"
[ -p "$T/fifo" ] && [ -d "$T/folder" ] || fail "--out replaced a FIFO or a folder"
expect_code 2 "--save-db folder" -- "$DSC" loop --sequence "$T/seq" --method sc --save-db "$T/folder"
# Every output is checked before the run: an unwritable --g2o / --plot / --frames-out leaves no
# loops CSV and no map behind; --out-odometry without a pose graph is refused.
for opt in --g2o --out-trajectory --frames-out --registrations-out --relocalised; do
  rm -f "$T/early.csv" "$T/early.dscdb"
  extra=""
  [ "$opt" = --out-trajectory ] && extra="--optimize"
  # shellcheck disable=SC2086
  expect_code 2 "$opt in a missing folder" -- "$DSC" loop --sequence "$T/seq" --method sc --out "$T/early.csv" \
    --save-db "$T/early.dscdb" $extra "$opt" "$T/missing/x"
  grep -q "$T/missing/x" "$T/stderr" || fail "$opt message: $(cat "$T/stderr")"
  [ ! -e "$T/early.csv" ] && [ ! -e "$T/early.dscdb" ] || fail "$opt: outputs written before the refusal"
done
expect_code 2 "--out-odometry alone" -- "$DSC" loop --sequence "$T/seq" --method sc --out-odometry "$T/odo.txt"
grep -q -- "--out-odometry" "$T/stderr" || fail "--out-odometry message: $(cat "$T/stderr")"
expect_code 2 "--stride 0" -- "$DSC" loop --sequence "$T/seq" --method sc --stride 0
# A 255-byte output name works.
LONG=$(printf '%0255d' 0)
expect_code 0 "255-byte --out" -- "$DSC" loop --sequence "$T/seq" --method sc --out "$T/$LONG"
[ -s "$T/$LONG" ] || fail "255-byte --out not written"
rm -f "$T/$LONG"

# A FIFO as a scan is refused at once, naming it, not waited on (nor skipped as a missing scan).
cp -r "$T/seq" "$T/fifoseq"; rm "$T/fifoseq/velodyne/000003.bin"; mkfifo "$T/fifoseq/velodyne/000003.bin"
expect_code 2 "FIFO scan" -- timeout 20 "$DSC" loop --sequence "$T/fifoseq" --method sc
grep -q "fifoseq/velodyne/000003.bin: is a FIFO, not a regular file" "$T/stderr" || fail "FIFO scan message: $(cat "$T/stderr")"
# FIFOs named like recordings: refused by info and describe, not waited on.
for f in fifo.bag fifo.mcap fifo.db3; do
  mkfifo "$T/$f"
  expect_code 2 "info on a FIFO $f" -- timeout 20 "$DSC" info --input "$T/$f"
  grep -q "$T/$f: is a FIFO, not a regular file" "$T/stderr" || fail "info on a FIFO $f: $(cat "$T/stderr")"
  expect_code 2 "describe on a FIFO $f" -- timeout 20 "$DSC" describe --input "$T/$f" --method sc --out "$T/d.dscd"
  grep -q "$T/$f: is a FIFO, not a regular file" "$T/stderr" || fail "describe on a FIFO $f: $(cat "$T/stderr")"
done
cp -r "$T/seq" "$T/fifoposes"; rm "$T/fifoposes/poses.txt"; mkfifo "$T/fifoposes/poses.txt"
expect_code 2 "FIFO poses.txt" -- timeout 20 "$DSC" loop --sequence "$T/fifoposes" --method sc
# A .db3 whose `messages` is a recursive view (a query of it never ends) is refused.
"${PYTHON:-python3}" - "$T/view.db3" <<'PY' || fail "view .db3"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
db.executescript("""CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);
INSERT INTO topics VALUES (1, '/points', 'sensor_msgs/msg/PointCloud2', 'cdr');
CREATE VIEW messages AS WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c)
  SELECT x AS id, 1 AS topic_id, x AS timestamp, zeroblob(4) AS data FROM c;""")
db.close()
PY
expect_code 2 "info on a .db3 with a recursive view" -- timeout 20 "$DSC" info "$T/view.db3"
grep -q "$T/view.db3: 'messages' is a view, not a table" "$T/stderr" || fail "view .db3: $(cat "$T/stderr")"

# Decompression bombs: a 49 KB MCAP whose zstd chunk truly holds 1.5 GiB of zeros (RLE blocks)
# is refused by the chunk's declared size, before anything is decompressed.
"${PYTHON:-python3}" "$HERE/../sources/mcap_bomb.py" "$T/bomb.mcap" || fail "bomb MCAP"
for cmd in "info" "describe --method sc --out $T/d.dscd"; do
  expect_code 2 "$cmd on a zstd bomb" -- timeout 60 "$DSC" $cmd --input "$T/bomb.mcap"
  grep -q "$T/bomb.mcap: chunk 0 (at offset 37) declares 1610612736 bytes uncompressed, more than the limit of 268435456" "$T/stderr" ||
    fail "$cmd on a zstd bomb: $(cat "$T/stderr")"
done
[ ! -e "$T/d.dscd" ] || fail "describe wrote a descriptor file from a refused input"
expect_code 2 "--max-chunk-mib 0" -- "$DSC" info --input "$T/bomb.mcap" --max-chunk-mib 0

# dsc pairs: values that cannot be right are refused, naming the option.
for opt in "--positive-distance nan" "--min-index-gap -5" "--min-time-gap nan" "--negative-distance -1"; do
  expect_code 2 "pairs $opt" -- "$DSC" pairs --input "$T/seq" --out "$T/pairs.txt" $opt
  grep -q -- "${opt%% *} must be" "$T/stderr" || fail "pairs $opt: $(cat "$T/stderr")"
  [ ! -e "$T/pairs.txt" ] || fail "pairs $opt wrote its output"
done

# Maps: one of another method, and crafted ids / times, are refused naming the file.
expect_code 0 "save a map" -- "$DSC" loop --sequence "$T/seq" --method sc --save-db "$T/sc.dscdb" --out "$T/sc.csv"
expect_code 2 "map of another method" -- "$DSC" loop --sequence "$T/seq" --method m2dp --load-db "$T/sc.dscdb"
grep -q "$T/sc.dscdb: " "$T/stderr" || fail "map of another method: message names no file: $(cat "$T/stderr")"
grep -q "$T/sc.dscdb: the map was made by method sc (default), this run describes with method m2dp (default)" "$T/stderr" ||
  fail "map of another method: $(cat "$T/stderr")"
# A map records the network that made it: continued by the same model, refused by another model,
# an untrained network, PointNetVLAD or another DSC variant (all 256-d), naming the map and both.
MODELS="$HERE/../../models"
expect_code 0 "save a DSC map" -- "$DSC" loop --sequence "$T/seq" --method dsc --no-verify --save-db "$T/dsc.dscdb" --out "$T/dsc.csv"
expect_code 0 "DSC map, same model" -- "$DSC" loop --sequence "$T/seq" --method dsc --no-verify --load-db "$T/dsc.dscdb" \
  --model "$MODELS/dsc-default.dscm" --out "$T/dsc2.csv"
grep -q "loaded 40 entries from $T/dsc.dscdb" "$T/stderr" || fail "DSC map, same model: $(cat "$T/stderr")"
[ "$(wc -l < "$T/dsc2.csv")" -eq 41 ] || fail "DSC map, same model: $(wc -l < "$T/dsc2.csv") CSV lines, expected 41"
for other in "--method dsc --model $MODELS/dsc-heading.dscm" "--method dsc --model $MODELS/dsc-paper.dscm" \
  "--method dsc --random-init 3" "--method pointnetvlad" "--method dsc-yaw8"; do
  rm -f "$T/other.csv"
  # shellcheck disable=SC2086
  expect_code 2 "DSC map continued by $other" -- "$DSC" loop --sequence "$T/seq" $other --no-verify --load-db "$T/dsc.dscdb" \
    --out "$T/other.csv"
  grep -q "$T/dsc.dscdb: the map was made by method dsc, model [0-9a-f]\{16\}, this run describes with method " "$T/stderr" ||
    fail "DSC map continued by $other: $(cat "$T/stderr")"
  [ ! -e "$T/other.csv" ] || fail "DSC map continued by $other: CSV written"
done
# dsc ros2 (where this build has it) checks the map the same way, before it joins the network.
if "$DSC" ros2 --help >/dev/null 2>&1; then
  expect_code 2 "dsc ros2 with another model's map" -- timeout 20 "$DSC" ros2 --method dsc --random-init 3 --load-db "$T/dsc.dscdb"
  grep -q "$T/dsc.dscdb: the map was made by method dsc, model [0-9a-f]\{16\}, this run describes with method dsc (random-init 3)" \
    "$T/stderr" || fail "dsc ros2 with another model's map: $(cat "$T/stderr")"
fi
"${PYTHON:-python3}" - "$T" <<'PY' || fail "crafted maps"
import struct, sys, zlib
t = sys.argv[1]
def db(frame, time):
    entry = struct.pack("<qdBI", frame, time, 0, 0) + struct.pack("<2f", 1.0, 0.0)
    body = b"DSCDB\r\n\x1a" + struct.pack("<IIQQ", 1, 2, 1, 32 + len(entry) + 4) + entry
    return body + struct.pack("<I", zlib.crc32(body))
open(t + "/id.dscdb", "wb").write(db(2**63 - 1, 0.0))
open(t + "/time.dscdb", "wb").write(db(1, 1.7976931348623157e308))
open(t + "/dim.dscdb", "wb").write((lambda b: b + struct.pack("<I", zlib.crc32(b)))(b"DSCDB\r\n\x1a" + struct.pack("<IIQQ", 1, 2**28, 0, 36)))
PY
for f in id time dim; do
  expect_code 2 "crafted map ($f)" -- "$DSC" loop --sequence "$T/seq" --method sc --load-db "$T/$f.dscdb"
  grep -q "$T/$f.dscdb: corrupt" "$T/stderr" || fail "crafted map ($f): $(cat "$T/stderr")"
done
# A map of format version 1 records no method: continued, with a warning naming it.
"${PYTHON:-python3}" - "$T/dsc.dscdb" "$T/v1.dscdb" <<'PY' || fail "version 1 map"
import struct, sys, zlib
b = open(sys.argv[1], "rb").read()
dim, count, total = struct.unpack_from("<IQQ", b, 12)
p = 32
for _ in range(2):  # the origin's two strings
    p += 2 + struct.unpack_from("<H", b, p)[0]
body = b[:8] + struct.pack("<IIQQ", 1, dim, count, total - (p - 32)) + b[p:-4]
open(sys.argv[2], "wb").write(body + struct.pack("<I", zlib.crc32(body)))
PY
expect_code 0 "version 1 map" -- "$DSC" loop --sequence "$T/seq" --method dsc --no-verify --load-db "$T/v1.dscdb" --out "$T/v1.csv"
grep -q "warning: $T/v1.dscdb: the map records no method" "$T/stderr" || fail "version 1 map: $(cat "$T/stderr")"
cmp -s "$T/v1.csv" "$T/dsc2.csv" || fail "version 1 map: loops differ from the same map of version 2"

# `loop` commits its CSV and its map together: a map that cannot be written leaves the old CSV.
echo old > "$T/keep.csv"
expect_code 2 "unwritable map" -- "$DSC" loop --sequence "$T/seq" --method sc --out "$T/keep.csv" --save-db "$T/nofolder/map.dscdb"
[ "$(cat "$T/keep.csv")" = old ] || fail "CSV committed although the map failed"
no_temporaries

# SIGPIPE: stdout closed early; the map is still written, the broken pipe reported (exit 141).
( "$DSC" loop --sequence "$T/long" --method sc --save-db "$T/pipe.dscdb" 2>"$T/pipe.err"; echo $? > "$T/pipe.code" ) | head -n 2 > /dev/null
[ "$(cat "$T/pipe.code")" -eq 141 ] || fail "SIGPIPE: exit $(cat "$T/pipe.code"), expected 141; $(cat "$T/pipe.err")"
grep -q "broken pipe" "$T/pipe.err" || fail "SIGPIPE not reported: $(cat "$T/pipe.err")"
expect_code 0 "map written despite SIGPIPE" -- "$DSC" loop --sequence "$T/seq" --method sc --load-db "$T/pipe.dscdb"
grep -q "loaded 400 entries" "$T/stderr" || fail "SIGPIPE map incomplete: $(cat "$T/stderr")"

# SIGINT / SIGTERM: temporaries removed, exit 130 / 143, old outputs untouched.
for sig in INT TERM; do
  echo old > "$T/sig.csv"
  "$DSC" loop --sequence "$T/long" --method iris --threads 1 --out "$T/sig.csv" --save-db "$T/sig.dscdb" 2>/dev/null &
  pid=$!
  i=0
  while [ -z "$(find "$T" -name 'sig.csv.tmp.*')" ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
  [ -n "$(find "$T" -name 'sig.csv.tmp.*')" ] || fail "SIG$sig: no temporary while running"
  kill -$sig $pid
  wait $pid; code=$?
  want=130; [ $sig = TERM ] && want=143
  [ $code -eq $want ] || fail "SIG$sig: exit $code, expected $want"
  [ "$(cat "$T/sig.csv")" = old ] && [ ! -e "$T/sig.dscdb" ] || fail "SIG$sig: outputs touched"
  no_temporaries
done

# eval --out on an existing file: exit 2 naming it (was exit 1, "internal error").
echo x > "$T/evalfile"
expect_code 2 "eval --out file" -- "$DSC" eval --sequence "$T/seq" --methods sc --out "$T/evalfile"
grep -q "$T/evalfile" "$T/stderr" || fail "eval --out file: $(cat "$T/stderr")"

# train --validate-only checks the model before simulating anything.
echo "not a model" > "$T/bad.pt"
start=$(date +%s)
expect_code 2 "train --validate-only corrupt model" -- "$DSC" train --validate-only "$T/bad.pt" --train 00 --val 00
[ $(( $(date +%s) - start )) -lt 20 ] || fail "train --validate-only took too long to refuse the model"
grep -q "$T/bad.pt: " "$T/stderr" || fail "train --validate-only: $(cat "$T/stderr")"
no_temporaries
echo "hardening_cli: ok"
