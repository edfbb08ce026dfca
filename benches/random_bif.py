#!/usr/bin/env python3
"""A seeded random discrete network as BIF, for the sharding benchmark (benches/README.md).

usage: random_bif.py NODES SEED [STATES [PARENTS]] > net.bif
Node k has a number of states drawn from STATES (a comma list, default "2,3") and a number
of parents drawn from PARENTS (default "0,1,2,2", i.e. up to 2) among the 10 nodes before
it; CPT rows are random distributions. Python's `random` with the given seed makes it
reproducible (the defaults give the networks of earlier sessions). An ANDES-like network
(223 binary nodes, about 1.5 parents each, up to 4): `random_bif.py 223 7 2 0,1,1,2,2,3,4`.
"""
import itertools
import random
import sys

n, seed = int(sys.argv[1]), int(sys.argv[2])
choices = [int(x) for x in (sys.argv[3] if len(sys.argv) > 3 else "2,3").split(",")]
n_parents = [int(x) for x in (sys.argv[4] if len(sys.argv) > 4 else "0,1,2,2").split(",")]
rng = random.Random(seed)
cards = [rng.choice(choices) for _ in range(n)]
parents = []
for k in range(n):
    pool = list(range(max(0, k - 10), k))
    parents.append(sorted(rng.sample(pool, min(len(pool), rng.choice(n_parents)))))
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
