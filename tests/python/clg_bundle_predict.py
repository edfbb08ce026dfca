"""Posteriors from a bnlab mixed-network bundle (network.ron + prep.json) with numpy alone.

Usage: python clg_bundle_predict.py BUNDLE_DIR NEW.csv OUT.csv
Needs: pip install numpy
Writes one row per input row: the input line, then P(target = s) for every state.

A reference recipe, written for clarity, not speed: it sums over every configuration of the
discrete nodes it needs (their state counts multiply), and for each it builds the joint
Gaussian of the continuous nodes it needs and evaluates the observed ones' density.
"""
import csv
import itertools
import json
import math
import os
import sys

import numpy as np


def array(a):
    """An array as bnlab writes it: {"v": 1, "dim": [...], "data": [...]} (row-major)."""
    return np.array(a["data"], dtype=float).reshape(a["dim"])


def observe(node, row):
    """A node's value in one CSV row: a state index (discrete), a vector (Gaussian), or
    None when any of its cells is empty (missing)."""
    kind, t = next(iter(node["transform"].items()))
    if kind == "Discrete":
        cell = row[t["column"]]
        return None if cell == "" else t["states"].index(cell)  # unknown label: ValueError
    if kind != "Gaussian":
        raise ValueError(f"node {node['name']}: a discretized node in a mixed bundle")
    cells = [row[c] for c in t["columns"]]
    if any(c == "" for c in cells):
        return None
    y = np.array([float(c) for c in cells])
    if t["pca"] is not None:
        p = t["pca"]
        y = y - array(p["mean"])
        if p["scale"] is not None:
            y = y / array(p["scale"])
        y = y @ array(p["components"])
    return y


def log_normal(z, mean, cov):
    """ln N(z; mean, cov)."""
    L = np.linalg.cholesky(cov)
    r = np.linalg.solve(L, z - mean)
    return -0.5 * len(z) * math.log(2 * math.pi) - np.log(np.diag(L)).sum() - 0.5 * r @ r


class Network:
    def __init__(self, clg):
        self.nodes = {n["name"]: n for n in clg["nodes"]}
        self.order = [n["name"] for n in clg["nodes"]]

    def discrete(self, v):
        return "Discrete" in self.nodes[v]["kind"]

    def states(self, v):
        return len(self.nodes[v]["kind"]["Discrete"]["states"])

    def dims(self, v):
        return self.nodes[v]["kind"]["Gaussian"]["dims"]

    def dparents(self, v):
        return self.nodes[v].get("discrete_parents", [])

    def cparents(self, v):
        return self.nodes[v].get("continuous_parents", [])

    def config(self, v, delta):
        """The configuration index of v's discrete parents (last parent fastest)."""
        c = 0
        for p in self.dparents(v):
            c = c * self.states(p) + delta[p]
        return c

    def ancestors(self, seeds):
        out, stack = set(), list(seeds)
        while stack:
            v = stack.pop()
            if v not in out:
                out.add(v)
                stack.extend(self.dparents(v) + self.cparents(v))
        return out

    def topological(self, subset):
        done, out = set(), []

        def visit(v):
            if v in done:
                return
            done.add(v)
            for p in self.dparents(v) + self.cparents(v):
                if p in subset:
                    visit(p)
            out.append(v)

        for v in self.order:
            if v in subset:
                visit(v)
        return out


def posterior(net, target, obs):
    """P(target | obs), obs: node -> state index or vector, by enumeration."""
    # Only the ancestors of the target and of the observed nodes matter (the others sum or
    # integrate to one).
    keep = net.ancestors([target] + list(obs))
    disc = [v for v in net.topological(keep) if net.discrete(v)]
    cont = [v for v in net.topological(keep) if not net.discrete(v)]
    for v in disc:
        if net.cparents(v) and any(p not in obs for p in net.cparents(v)):
            raise ValueError(f"{v} has a missing continuous parent: no closed form")
    free = [v for v in disc if v not in obs]
    post = np.zeros(net.states(target))
    logs, targets = [], []
    for combo in itertools.product(*[range(net.states(v)) for v in free]):
        delta = {v: obs[v] for v in disc if v in obs}
        delta.update(zip(free, combo))
        lp = 0.0
        for v in disc:
            m, r, c = net.nodes[v]["model"], net.states(v), net.config(v, delta)
            if "Table" in m:
                lp += math.log(m["Table"]["values"][c * r + delta[v]])
            else:  # P(x | c, z) ∝ P(x | c) N(z; mu_cx, S_cx), normalised over x
                z = np.concatenate([obs[p] for p in net.cparents(v)])
                mix = m["Mixture"]
                lj = [math.log(mix["probabilities"][c * r + x])
                      + log_normal(z, np.array(mix["gaussians"][c * r + x]["mean"]),
                                   np.array(mix["gaussians"][c * r + x]["covariance"])
                                   .reshape(len(z), len(z)))
                      for x in range(r)]
                top = max(lj)
                lp += lj[delta[v]] - top - math.log(sum(math.exp(l - top) for l in lj))
        # The joint Gaussian of the continuous nodes given delta, in topological order.
        index, mean, cov = {}, np.zeros(0), np.zeros((0, 0))
        for v in cont:
            reg = net.nodes[v]["model"]["Gaussian"]["regressions"][net.config(v, delta)]
            d = net.dims(v)
            cols = np.array([i for p in net.cparents(v) for i in index[p]], dtype=int)
            B = np.array(reg["coefficients"]).reshape(d, len(cols))
            m_v = np.array(reg["intercept"]) + B @ mean[cols]
            cross = B @ cov[cols, :]                      # Cov(v, earlier columns)
            s_vv = np.array(reg["covariance"]).reshape(d, d) + cross[:, cols] @ B.T
            k = len(mean)
            index[v] = list(range(k, k + d))
            mean = np.concatenate([mean, m_v])
            cov = np.block([[cov, cross.T], [cross, s_vv]])
        seen = [v for v in cont if v in obs]
        if seen:
            cols = [i for v in seen for i in index[v]]
            z = np.concatenate([obs[v] for v in seen])
            lp += log_normal(z, mean[cols], cov[np.ix_(cols, cols)])
        logs.append(lp)
        targets.append(delta[target])
    top = max(logs)
    for lp, t in zip(logs, targets):
        post[t] += math.exp(lp - top)
    return post / post.sum()


def main(bundle, data, out):
    prep = json.load(open(os.path.join(bundle, "prep.json")))
    target, evidence = prep["target"], set(prep["evidence"])
    net = Network(prep["clg"])
    with open(data, newline="") as f, open(out, "w", newline="") as g:
        w = csv.writer(g)
        reader = csv.DictReader(f)
        for i, row in enumerate(reader):
            row = {k: v.strip() for k, v in row.items()}
            obs = {}
            for node in prep["nodes"]:
                if node["name"] in evidence and node["name"] != target:
                    value = observe(node, row)
                    if value is not None:
                        obs[node["name"]] = value
            post = posterior(net, target, obs)
            w.writerow([i + 2] + [repr(float(x)) for x in post])


if __name__ == "__main__":
    main(*sys.argv[1:4])
