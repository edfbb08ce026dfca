"""Posteriors from a bnlab model bundle with pgmpy: network.bif read by pgmpy's BIFReader,
every CPT set from prep.json at full precision, each row's findings (bundle_predict.py's
`finding`) given as virtual evidence to VariableElimination.

Usage: python bundle_predict_pgmpy.py BUNDLE_DIR NEW.csv OUT.csv
Needs: pip install numpy pgmpy
Writes one row per input row: the input line, then P(target = s) for every state.
"""
import csv
import json
import os
import sys

import numpy as np
from pgmpy.factors.discrete import TabularCPD
from pgmpy.inference import VariableElimination
from pgmpy.readwrite import BIFReader

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bundle_predict import finding  # noqa: E402


def main(bundle, data, out):
    prep = json.load(open(os.path.join(bundle, "prep.json")))
    target, evidence = prep["target"], set(prep["evidence"])
    model = BIFReader(os.path.join(bundle, "network.bif")).get_model()
    states = {v: model.get_cpds(v).state_names[v] for v in model.nodes()}
    cpds = []
    for name, c in prep["cpts"].items():
        r = len(states[name])
        values = np.array(c["values"], dtype=float).reshape(-1, r).T
        parents = c["parents"]
        cpds.append(TabularCPD(
            name, r, values, evidence=parents or None,
            evidence_card=[len(states[p]) for p in parents] or None,
            state_names={v: states[v] for v in [name] + parents}))
    model.remove_cpds(*model.get_cpds())
    model.add_cpds(*cpds)
    ve = VariableElimination(model)
    with open(data, newline="") as f, open(out, "w", newline="") as g:
        w = csv.writer(g)
        for i, row in enumerate(csv.DictReader(f)):
            row = {k: v.strip() for k, v in row.items()}
            virtual = []
            for node in prep["nodes"]:
                if node["name"] in evidence:
                    lik = finding(node, row)
                    if lik is not None:
                        n = node["name"]
                        virtual.append(TabularCPD(
                            n, len(lik), [[x] for x in lik], state_names={n: states[n]}))
            q = ve.query([target], virtual_evidence=virtual or None, show_progress=False)
            post = [q.get_value(**{target: s}) for s in states[target]]
            w.writerow([i + 2] + [repr(float(x)) for x in post])


if __name__ == "__main__":
    main(*sys.argv[1:4])
