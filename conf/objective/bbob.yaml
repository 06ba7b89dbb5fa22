# A BBOB function of the COCO platform (pip install coco-experiment): score = f(x) - f_opt.
# task=optimize only; gaitlab objective=bbob objective.function=1-24 objective.dim=10 -m ...
_target_: gaitlab.benchmarks.BBOB
function: 1        # 1..24
dim: 10          # 2, 3, 5, 10, 20 or 40
instance: 1
