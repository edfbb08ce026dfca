#!/usr/bin/env python3
"""A seeded random discrete network as BIF, for the sharding benchmark (benches/README.md).

usage: random_bif.py NODES SEED > net.bif
Node k has 2 or 3 states and up to 2 parents among the 10 nodes before it; CPT rows are
random distributions. Python's `random` with the given seed makes it reproducible.
"""
import itertools
import random
import sys

n, seed = int(sys.argv[1]), int(sys.argv[2])
rng = random.Random(seed)
cards = [rng.choice([2, 3]) for _ in range(n)]
parents = []
for k in range(n):
    pool = list(range(max(0, k - 10), k))
    parents.append(sorted(rng.sample(pool, min(len(pool), rng.choice([0, 1, 2, 2])))))
print("network random {\n}")
for k in range(n):
    states = ", ".join(f"s{i}" for i in range(cards[k]))
    print(f"variable X{k} {{\n  type discrete [ {cards[k]} ] {{ {states} }};\n}}")
for k in range(n):
    ps = parents[k]
    head = f"X{k}" + (" | " + ", ".join(f"X{p}" for p in ps) if ps else "")
    print(f"probability ( {head} ) {{")
    def row():
        w = [rng.random() + 0.2 for _ in range(cards[k])]
        p = [round(x / sum(w), 6) for x in w]
        p[-1] = round(1 - sum(p[:-1]), 6)
        return ", ".join(f"{x:.6f}" for x in p)
    if not ps:
        print(f"  table {row()};")
    else:
        for combo in itertools.product(*[range(cards[p]) for p in ps]):
            print("  (" + ", ".join(f"s{c}" for c in combo) + f") {row()};")
    print("}")
