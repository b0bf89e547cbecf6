# Calibration of the webb-2024 case (graflow calibrate; docs/cases.md, "Calibration").
#
#   graflow calibrate experiments/calibration/webb-2024.yaml -o webb-2024_calibration -w 0
#
# Two values the experiments leave open, each acting on the fronts the case scores:
#   fluid.manning_n           the basal resistance of the free water (every run; the case's
#                             default 0.01 for water), which sets the fluid front's run-out;
#   mixture.rheology.mu1      μ1 of the mixture's μ(Iv) basal friction (default 0.32, Boyer
#                             et al. 2011), which sets where the grain front stops (the bead
#                             runs only: the water-alone run has no mixture).
# The metric: the case's own front scores (Webb2024.scores), the RMS front-radius error over
# every scored frame of the fluid and the grain front of a run (the two cameras' mean, the
# whole record; a frame whose model front has vanished counts with the front's whole travel).
#
# Fitted on the 4 mm run; held out: the 8 mm run (another bead size: do the two values carry
# over to a coarser, more permeable column?) and the water-alone run (only the Manning n acts
# there: does the n fitted with grains describe water alone?). --fit-runs / --test-runs
# choose others (e.g. fit on the 8 mm run, test on the 4 mm one).
title: "Webb et al. (2024): Manning n and the mixture's μ(Iv) μ1 fitted to the 4 mm run"
case: {name: webb-2024, cells: 200}   # 2 mm cells (the case's default: 400, 1 mm)
parameters:
  fluid.manning_n: {low: 0.0, high: 0.1}   # 0.1: the top of Chertock et al.'s range
  mixture.rheology.mu1:
    low: 0.15
    high: 0.68     # below μ2 = 0.7 of the case's μ(Iv)
    runs: [20210816_04g_010w_050_050_001, 20210816_08g_010w_050_050_001]
measurements:
  - {run: 20210816_00g_010w_050_050_001, kind: case_fronts}
  - {run: 20210816_04g_010w_050_050_001, kind: case_fronts}
  - {run: 20210816_08g_010w_050_050_001, kind: case_fronts}
fit_runs: [20210816_04g_010w_050_050_001]
test_runs: [20210816_08g_010w_050_050_001, 20210816_00g_010w_050_050_001]
design: {samples: 24, seed: 0, refine_samples: 24, refine_width: 0.15}
optimizer: {method: Nelder-Mead, max_evaluations: 40}
confidence: 0.95
