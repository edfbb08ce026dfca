#!/usr/bin/env python3
"""Run causal-learn's `ges` or pgmpy's `GES` on a CSV and write the result as a DOT DAG.

Not part of the build and not a dependency of bnlab: a throwaway comparison script for
benches/README.md ("GES vs causal-learn and pgmpy"). Set-up, once, outside the repository:

    python3 -m venv /tmp/gesvenv && /tmp/gesvenv/bin/pip install causal-learn pgmpy

Use:

    /tmp/gesvenv/bin/python benches/ges_peers.py DATA.csv --tool causal-learn|pgmpy -o OUT.dot

Prints one JSON line: tool, search seconds (CSV loading excluded), CPU seconds of the search,
and the edge counts. Both tools optimise the same score as `bnlab learn --algo ges`: the
discrete BIC (natural log, states as observed in the data). pgmpy uses its own `bic-d`;
causal-learn has no discrete BIC, so its BDeu hook is replaced by one (below), which keeps
its search and its score cache. causal-learn returns a CPDAG and pgmpy (with
`return_type="dag"`) a DAG; a CPDAG is written as one consistent extension (Dor & Tarsi
1992), which is Markov equivalent and scores the same. Score and compare the DOT with bnlab
itself (benches/README.md lists the commands), so that every BIC is computed one way.
"""
import argparse
import json
import sys
import time
import warnings

warnings.filterwarnings("ignore")


def read(csv):
    import pandas as pd

    return pd.read_csv(csv, dtype=str, keep_default_na=False)


def discrete_bic_neg(data, i, parents, parameters=None):
    """Negative discrete BIC of node i given parents (causal-learn minimises)."""
    import numpy as np

    x = data[:, i].astype(np.int64)
    n = x.shape[0]
    card = parameters["card"]
    r = card[i]
    if parents:
        cfg = np.zeros(n, dtype=np.int64)
        q = 1
        for p in parents:
            cfg = cfg * card[p] + data[:, p].astype(np.int64)
            q *= card[p]
    else:
        cfg = np.zeros(n, dtype=np.int64)
        q = 1
    joint = np.unique(cfg * r + x, return_counts=True)[1].astype(float)
    marg = np.unique(cfg, return_counts=True)[1].astype(float)
    ll = float((joint * np.log(joint)).sum() - (marg * np.log(marg)).sum())
    return -(ll - 0.5 * np.log(n) * q * (r - 1))


def extend(nodes, directed, undirected):
    """A consistent DAG extension of a PDAG (Dor & Tarsi 1992): arcs as a list of pairs."""
    par = {v: set() for v in nodes}
    chi = {v: set() for v in nodes}
    nb = {v: set() for v in nodes}
    for a, b in directed:
        par[b].add(a)
        chi[a].add(b)
    for a, b in undirected:
        nb[a].add(b)
        nb[b].add(a)
    alive = list(nodes)
    arcs = []

    def adj(u, w):
        return w in par[u] or w in chi[u] or w in nb[u]

    while alive:
        pick = None
        for x in alive:
            if chi[x]:
                continue
            ax = par[x] | nb[x]
            if all(all(z == y or adj(y, z) for z in ax) for y in nb[x]):
                pick = x
                break
        if pick is None:
            raise SystemExit("the PDAG has no consistent extension")
        x = pick
        for y in list(par[x]):
            arcs.append((y, x))
            chi[y].discard(x)
        for y in list(nb[x]):
            arcs.append((y, x))
            nb[y].discard(x)
        par[x].clear()
        nb[x].clear()
        alive.remove(x)
    return arcs


def run_causal_learn(df):
    import numpy as np
    import causallearn.search.ScoreBased.GES as G

    cols = list(df.columns)
    codes = np.stack([df[c].astype("category").cat.codes.to_numpy() for c in cols], axis=1)
    card = [int(df[c].nunique()) for c in cols]
    G.local_score_BDeu = discrete_bic_neg  # the hook `score_func="local_score_BDeu"` uses
    import causallearn.score.LocalScoreFunctionClass as L

    orig_init = L.LocalScoreClass.__init__

    def init(self, data, local_score_fun, parameters=None):
        orig_init(self, data, local_score_fun, {"card": card})

    L.LocalScoreClass.__init__ = init
    t0, c0 = time.perf_counter(), time.process_time()
    rec = G.ges(codes.astype(float), score_func="local_score_BDeu")
    dt, ct = time.perf_counter() - t0, time.process_time() - c0
    g = rec["G"].graph
    directed, undirected = [], []
    n = len(cols)
    for i in range(n):
        for j in range(n):
            if g[j, i] == 1 and g[i, j] == -1:
                directed.append((cols[i], cols[j]))
            elif i < j and g[i, j] == -1 and g[j, i] == -1:
                undirected.append((cols[i], cols[j]))
    return dt, ct, extend(cols, directed, undirected), len(directed), len(undirected)


def run_pgmpy(df):
    from pgmpy.causal_discovery import GES

    t0, c0 = time.perf_counter(), time.process_time()
    est = GES(scoring_method="bic-d", return_type="dag").fit(df)
    dt, ct = time.perf_counter() - t0, time.process_time() - c0
    arcs = sorted(est.causal_graph_.edges())
    return dt, ct, arcs, len(arcs), 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--tool", choices=["causal-learn", "pgmpy"], required=True)
    ap.add_argument("-o", "--out", required=True)
    a = ap.parse_args()
    df = read(a.csv)
    run = run_causal_learn if a.tool == "causal-learn" else run_pgmpy
    dt, ct, arcs, nd, nu = run(df)
    with open(a.out, "w") as f:
        f.write('digraph "%s" {\n' % a.tool)
        for v in df.columns:
            f.write('  "%s";\n' % v)
        for u, v in arcs:
            f.write('  "%s" -> "%s";\n' % (u, v))
        f.write("}\n")
    print(json.dumps({"tool": a.tool, "seconds": dt, "cpu_seconds": ct, "arcs": len(arcs),
                      "directed": nd, "undirected": nu}))


if __name__ == "__main__":
    sys.exit(main())
