"""Solves an MPS model with SCIP (pyscipopt), an independent MIP solver, and prints its
optimum as JSON.

usage: solve_mps.py MODEL.mps [TIME_LIMIT_S]

SCIP reads QUADOBJ and QCMATRIX (quadratic objective, convex quadratic constraints) and
solves mixed-integer quadratically constrained programs. The model's objective constant
is not in the file: add it to the optimum printed here.
"""
import json
import sys

from pyscipopt import Model

path = sys.argv[1]
m = Model()
m.hideOutput()
m.readProblem(path)
m.setParam("limits/gap", 1e-9)
m.setParam("limits/time", float(sys.argv[2]) if len(sys.argv) > 2 else 600.0)
m.optimize()
print(json.dumps({"status": m.getStatus(), "objective": m.getObjVal(), "bound": m.getDualbound(), "nodes": m.getNNodes(), "time": m.getSolvingTime()}))
