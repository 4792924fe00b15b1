"""Evaluating a design on a task, in three modules named for their part:
`core.evaluation.solve` computes (the IK along each trajectory, branches, recovery:
`evaluate` and its `EvaluatorOptions`), `core.evaluation.result` holds what it found
(`Evaluation`, per-frame and per-trajectory results, loads, reasons) and
`core.evaluation.judge` judges it (the reasons a trajectory fails, the static loads)."""
