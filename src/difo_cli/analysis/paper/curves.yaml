# The DIFO paper's learning curves (Huang et al., NeurIPS 2024) as data, for `difo plot --paper`
# and `difo report` (difo_cli.analysis.paper reads this file and the two CSVs beside it).
format_version: 1

provenance:
  source: >-
    the authors' vector figures in their public repository
    (docs/static/images/experiment/main_results/*.pdf and .../efficiency/*.pdf); each path read
    exactly (colour to method from the legend, tick marks to the axis map; axis-fit residuals at
    most 0.4 env steps and 1e-4 in y), so the values are the plotted numbers, not readings by eye
  band: >-
    the shaded area: mean ± 1 std over the paper's 5 seeds (symmetric to 0.001 in every panel;
    not clipped, so it can leave [0, 100])
  smoothed: >-
    the authors smoothed the curves before drawing them (successive differences are strongly
    correlated); how is not stated, so compare a window mean of ours, not one logged point
  units: >-
    success rate in percent (0-100) as on the axes, converted to difo's fraction (0-1) when read;
    return as drawn (Walker, CarRacing)
  first_point: >-
    the x = 0 vertex is drawn, not logged (success curves start from an anchor at (0, 0), return
    curves repeat their first value there); the first logged point is at 8k-418k env steps
    depending on the panel (the DIFO curve's first vertex past 0), and nothing is compared
    before it

figures:
  fig3: {file: fig3_main_results.csv, title: "Fig. 3 (main results)"}
  fig4: {file: fig4_data_efficiency.csv, title: "Fig. 4 (data efficiency)"}

# The paper's ablation figures (ablations.csv: `figure,task,variant,env_steps,mean,band_low,
# band_high`, read from the authors' vector figures the same way; ../shared/reference/
# paper-figure-readings.md, "Ablation figures"). A DIFO run whose recipe holds every key of a
# variant that is not its panel's `default` is compared with that variant's curve; at the
# default (difo's recipes) it is compared with Fig. 3. `task` in a variant's keys names the task
# it was run on when that is not the panel's. Seeds: not stated for the ablations (the curves
# that are Fig. 3's data are its 5 seeds).
ablations:
  file: ablations.csv
  figures:
    loss_ratio:
      title: "Fig. 7 (λ_MSE : λ_BCE)"
      default: {point_maze: "lambda_MSE:lambda_BCE=1:0.1", walker: "lambda_MSE:lambda_BCE=1:0.01"}
      quirk: >-
        on Walker the curve that is Fig. 3's data is the one labelled 1:0.1, not the documented
        default 1:0.01 (either Fig. 3 ran λ_BCE = 0.1 or the panel swaps labels); difo's Walker
        recipe holds the documented 1:0.01 and is compared with Fig. 3
      variants:
        "lambda_MSE:lambda_BCE=1:0 (MSE only)": {method.mse_weight: 1.0, method.bce_weight: 0.0}
        "lambda_MSE:lambda_BCE=1:0.001": {method.mse_weight: 1.0, method.bce_weight: 0.001}
        "lambda_MSE:lambda_BCE=1:0.01": {method.mse_weight: 1.0, method.bce_weight: 0.01}
        "lambda_MSE:lambda_BCE=1:0.1": {method.mse_weight: 1.0, method.bce_weight: 0.1}
        "lambda_MSE:lambda_BCE=1:1": {method.mse_weight: 1.0, method.bce_weight: 1.0}
        "lambda_MSE:lambda_BCE=0:1 (BCE only)": {method.mse_weight: 0.0, method.bce_weight: 1.0}
    reward_samples:
      title: "Fig. 8 (reward samples)"
      default: {point_maze: "n=1", walker: "n=1"}
      quirk: >-
        the legend's colours do not match the panels'; the curves are named by marker (the
        Walker n=1 curve is Fig. 3's data); PointMaze's n=1 is a separate run, not Fig. 3's
      variants:
        "n=1": {method.n_reward_samples: 1}
        "n=2": {method.n_reward_samples: 2}
        "n=5": {method.n_reward_samples: 5}
        "n=10": {method.n_reward_samples: 10}
    agent_mse:
      title: "Fig. 9 (L_MSE with agent data, appendix)"
      default: {point_maze: "L_MSE w/o agent data (Ours)", ant_maze: "L_MSE w/o agent data (Ours)",
                fetch_push: "L_MSE w/o agent data (Ours)", door: "L_MSE w/o agent data (Ours)",
                walker: "L_MSE w/o agent data (Ours)", kitchen: "L_MSE w/o agent data (Ours)",
                car_racing: "L_MSE w/o agent data (Ours)",
                metaworld_drawer_close: "L_MSE w/o agent data (Ours)"}
      variants:
        "L_MSE w/ agent data": {method.mse_on_agent: true}
        "L_MSE w/o agent data (Ours)": {method.mse_on_agent: false}
    stochastic:
      title: "Fig. 10 (stochastic AntMaze, appendix)"
      default: {ant_maze: Deterministic}
      quirk: "AntMaze with 0.5·N(0, 1) noise added to every action: difo's antmaze-noisy task"
      variants:
        Stochastic: {task: antmaze-noisy}
        Deterministic: {task: antmaze}

# The paper's panel (the CSV's `task` column) -> difo's task, its metric and the number of demos
# it was trained on (table:env-expertnum; Fig. 4: Sec. 5 "Data efficiency").
panels:
  point_maze: {figure: fig3, task: pointmaze, title: PointMaze, metric: success, demos: 60}
  ant_maze: {figure: fig3, task: antmaze, title: AntMaze, metric: success, demos: 100}
  fetch_push: {figure: fig3, task: fetchpush, title: FetchPush, metric: success, demos: 50}
  door: {figure: fig3, task: door, title: AdroitDoor, metric: success, demos: 50}
  walker: {figure: fig3, task: walker, title: Walker, metric: return, demos: 1}
  kitchen: {figure: fig3, task: microwave, title: Kitchen (OpenMicrowave), metric: success, demos: 5}
  car_racing: {figure: fig3, task: carracing, title: CarRacing, metric: return, demos: 1}
  metaworld_drawer_close: {figure: fig3, task: drawer, title: CloseDrawer, metric: success, demos: 1}
  ant_maze_200traj: {figure: fig4, task: antmaze, title: "AntMaze, 200 demos", metric: success, demos: 200}
  ant_maze_100traj: {figure: fig4, task: antmaze, title: "AntMaze, 100 demos", metric: success, demos: 100}
  ant_maze_50traj: {figure: fig4, task: antmaze, title: "AntMaze, 50 demos", metric: success, demos: 50}
  ant_maze_25traj: {figure: fig4, task: antmaze, title: "AntMaze, 25 demos", metric: success, demos: 25}

# The legend's names -> difo's method names (`difo methods`). BC and Expert are flat lines.
methods:
  DIFO: difo
  DIFO-Uncond: difo-uncond
  DIFO-NA: difo-na
  GAIfO: gaifo
  WAILfO: waifo        # the legend's spelling of the paper's WAIfO
  AIRLfO: airlfo
  DePO: depo
  IQ-Learn: iq-learn
  OT: ot
  BCO: bco
  BC: bc
  Expert: expert
flat: [BC, Expert]

# difo's names the paper draws no curve of, and why (said in the report instead of a number).
no_curve:
  tasks:
    sine: the appendix's 1-D toy; the paper draws its rewards (Fig. 6), not a learning curve
    pointmaze-umaze: >-
      difo's CPU-sized variant (the U-maze, 300 steps); the paper's PointMaze is the medium maze
  methods:
    true-reward: >-
      a privileged reference (the RL backend on the env's own reward), not a method of the paper
