"""Posteriors from a bnlab model bundle (network.bif + prep.json) with numpy and pyAgrum.

Usage: python bundle_predict.py BUNDLE_DIR NEW.csv OUT.csv
Needs: pip install numpy pyagrum
Writes one row per input row: the input line, then P(target = s) for every state.
"""
import csv
import itertools
import json
import math
import os
import sys

import numpy as np

try:
    import pyagrum as gum  # pyAgrum >= 2
except ImportError:
    try:  # older releases
        import pyAgrum as gum
    except ImportError:  # only the helpers below are used (bundle_predict_pgmpy.py)
        gum = None


def array(a):
    """An array as bnlab writes it: {"v": 1, "dim": [...], "data": [...]} (row-major)."""
    return np.array(a["data"], dtype=float).reshape(a["dim"])


def normal_cdf(z):
    if z == math.inf:
        return 1.0
    if z == -math.inf:
        return 0.0
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def grid_weights(grid, y, factor):
    """Cell weights of a grid (cells row-major, last dimension fastest)."""
    w = np.array([1.0])
    for j, b in enumerate(grid["boundaries"]):
        m = np.zeros(len(b) + 1)
        sigma = factor * grid["widths"][j]
        if sigma > 0:
            prev = 0.0
            for i, e in enumerate(b):
                c = normal_cdf((e - y[j]) / sigma)
                m[i] = max(c - prev, 0.0)
                prev = max(prev, c)
            m[len(b)] = max(1.0 - prev, 0.0)
        else:  # hard: the bin holding y (a value on a boundary goes up)
            m[np.searchsorted(b, y[j], side="right")] = 1.0
        w = np.outer(w, m).ravel()
    return w / w.sum()


def nearest_mean_scores(gmm, y):
    """-1/2 d^2(y, mu_k) for every component, d the Mahalanobis distance under the mixture's
    overall covariance sum_k w_k (S_k + mu_k mu_k^T) - mu mu^T: the rule for a value outside
    the training range (the nearest mean wins, whatever its component's spread)."""
    w, mu, cov = array(gmm["weights"]), array(gmm["means"]), array(gmm["covariances"])
    m = mu.T @ w
    pooled = sum(w[k] * (cov[k] + np.outer(mu[k], mu[k])) for k in range(len(w)))
    pooled = pooled - np.outer(m, m)
    pooled = pooled + np.diag(1e-12 * (1.0 + np.abs(np.diag(pooled))))
    L = np.linalg.cholesky(pooled)
    return np.array([-0.5 * np.sum(np.linalg.solve(L, y - mu[k]) ** 2) for k in range(len(w))])


def gmm_weights(gmm, y, factor, rng=None):
    """Component weights of a mixture: posteriors tempered by the factor (0 = one-hot); a
    value outside the training range `rng` ([min, max] per dimension) scores by the nearest
    mean instead (nearest_mean_scores)."""
    w, mu, cov = array(gmm["weights"]), array(gmm["means"]), array(gmm["covariances"])
    if rng is not None and len(rng) == mu.shape[1] and any(
            v < lo or v > hi for v, (lo, hi) in zip(y, rng)):
        lj = nearest_mean_scores(gmm, y)
        out = np.zeros(len(w))
        if factor <= 0:
            out[np.argmax(lj)] = 1.0
            return out
        out = np.exp((lj - lj.max()) / factor)
        return out / out.sum()
    d = mu.shape[1]
    lj = np.empty(len(w))
    for k in range(len(w)):
        L = np.linalg.cholesky(cov[k])
        r = np.linalg.solve(L, y - mu[k])
        lj[k] = (math.log(w[k]) - 0.5 * d * math.log(2 * math.pi)
                 - np.log(np.diag(L)).sum() - 0.5 * r @ r)
    out = np.zeros(len(w))
    if factor <= 0:
        out[np.argmax(lj)] = 1.0
        return out
    out = np.exp((lj - lj.max()) / factor)
    return out / out.sum()


def finding(node, row):
    """The likelihood vector of one node for one CSV row (dict column -> text), or None
    when the row has no value for it (missing evidence)."""
    kind, t = next(iter(node["transform"].items()))
    if kind == "Discrete":
        cell = row[t["column"]]
        if cell == "":
            return None
        out = np.zeros(len(t["states"]))
        out[t["states"].index(cell)] = 1.0  # unknown label: ValueError
        return out
    cells = [row[c] for c in t["columns"]]
    if all(c == "" for c in cells):
        return None
    y = np.array([float(c) if c != "" else math.nan for c in cells])
    miss = np.isnan(y)
    if miss.any():
        # Some columns empty: their conditional mean given the others, from the training
        # rows' mean and covariance ("fill"; absent for one-column nodes: then missing).
        fill = t.get("fill")
        if fill is None:
            return None
        mean, cov = np.array(fill["mean"]), np.array(fill["cov"])
        o = ~miss
        z = np.linalg.solve(cov[np.ix_(o, o)], y[o] - mean[o])
        y[miss] = mean[miss] + cov[np.ix_(miss, o)] @ z
    if t["pca"] is not None:
        p = t["pca"]
        y = y - array(p["mean"])
        if p["scale"] is not None:
            y = y / array(p["scale"])
        y = y @ array(p["components"])
    factor = t["soft"] if t["soft"] is not None else 0.0
    (dkind, disc), = t["discretizer"].items()
    if dkind == "Grid":
        return grid_weights(disc, y, factor)
    return gmm_weights(disc, y, factor, t.get("range"))


def main(bundle, data, out):
    prep = json.load(open(os.path.join(bundle, "prep.json")))
    target, evidence = prep["target"], set(prep["evidence"])
    bn = gum.loadBN(os.path.join(bundle, "network.bif"))
    # Full-precision CPTs (the BIF reader keeps ~7 digits).
    for name, c in prep["cpts"].items():
        r = bn.variable(name).domainSize()
        labels = [bn.variable(p).labels() for p in c["parents"]]
        for i, combo in enumerate(itertools.product(*labels)):
            row = c["values"][i * r:(i + 1) * r]
            if c["parents"]:
                bn.cpt(name)[dict(zip(c["parents"], combo))] = row
            else:
                bn.cpt(name).fillWith(row)
    ie = gum.LazyPropagation(bn)
    with open(data, newline="") as f, open(out, "w", newline="") as g:
        w = csv.writer(g)
        reader = csv.DictReader(f)
        for i, row in enumerate(reader):
            row = {k: v.strip() for k, v in row.items()}
            ev = {}
            for node in prep["nodes"]:
                if node["name"] in evidence:
                    lik = finding(node, row)
                    if lik is not None:
                        ev[node["name"]] = lik.tolist()
            ie.setEvidence(ev)
            ie.makeInference()
            post = ie.posterior(target).toarray()
            w.writerow([i + 2] + [repr(float(x)) for x in post])


if __name__ == "__main__":
    main(*sys.argv[1:4])
