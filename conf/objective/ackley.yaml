# Benchmark function (gaitlab/benchmarks.py): score = f(x) - f_opt, every point feasible.
# task=optimize only; gaitlab objective=ackley objective.dim=30
_target_: gaitlab.benchmarks.StandardFunction
function: ackley
dim: 10
