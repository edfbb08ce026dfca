#!/bin/bash
# Sharding overhead: mwst on 16 bootstrap resamples of r200.csv (200 nodes, 20 000 rows).
# Run from a directory holding r200.csv: python3 benches/random_bif.py 200 1 > net200.bif;
# bnlab sample net200.bif -n 20000 --seed 1 -o r200.csv. BNLAB: the binary.
B=${BNLAB:-bnlab}
A=(--data r200.csv --algo mwst --bootstrap 16 --seed 1 --threads 1)
cpu() { /usr/bin/time -f "%U %S" -o t.out "$@" > /dev/null; awk '{print $1+$2}' t.out; }
echo "load $(cut -d' ' -f1 /proc/loadavg)"
echo "single $(cpu $B --json ensemble "${A[@]}")"
$B --json ensemble "${A[@]}" > single.json
for n in 1 4 16; do
  rm -rf p$n; mkdir p$n; tot=0
  for k in $(seq 0 $((n-1))); do
    c=$(cpu $B ensemble "${A[@]}" --shard $k/$n --part-out p$n/shard-$k.part); tot=$(echo "$tot + $c" | bc)
  done
  s=$(date +%s.%N); $B --json merge p$n/shard-*.part > merged$n.json; e=$(date +%s.%N)
  same=$(cmp -s <(sed -E 's/.*"matrix":(\[\[[^"]*\]\]),"threshold".*/\1/' single.json) <(sed -E 's/.*"matrix":(\[\[[^"]*\]\]),"threshold".*/\1/' merged$n.json) && echo identical || echo DIFFERENT)
  echo "shards $n cpu $tot merge_wall $(echo "$e - $s" | bc) parts_bytes $(cat p$n/*.part | wc -c) matrix $same"
done
echo "load $(cut -d' ' -f1 /proc/loadavg)"
