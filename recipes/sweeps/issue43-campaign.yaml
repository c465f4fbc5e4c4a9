# Issue 43, the evidence campaign: Kitchen rescued by the authors' discriminator, difo's
# discriminator against theirs, then DIFO past its take-off on every task. The issue's rows, in
# its order, two runs at a time with one torch thread each under nice, resume points every
# 49,152 env steps (6 Kitchen rollouts), no budget-fraction checkpoints so that a finished run
# can be extended to a larger budget. Run it again after a stop, with the same command: finished
# runs are skipped, stopped ones resume.
#   DIFO_RUNS=$HOME/difo-runs/campaign nice difo sweep recipes/sweeps/issue43-campaign.yaml \
#     --jobs 2 --set torch_threads=1 --set checkpoint.every=49152 --set 'checkpoint.at_fractions=[]'
#   difo sweep recipes/sweeps/issue43-campaign.yaml --status --runs $HOME/difo-runs/campaign  # where it stands
#   difo copy-results $HOME/difo-runs/campaign --to docs/results    # before each commit
# On a machine that lost $HOME/difo-runs, add --restore-from docs/results to the first command:
# the finished runs are put back from their committed copies and their points skipped; a later
# point that extends one of them (rows 4 and 6) trains that seed again from the start when its
# turn comes, since a copy keeps no resume point.
# Run it from a clone of its own (with its own venv), not the checkout being worked on: the
# sweep's workers are spawned processes that import difo when they start, so an edit in
# progress would reach the runs started after it.
# "The authors' discriminator" is their three settings together (official notes §6): one
# (t, ε) drawn per label, MinMaxNorm of the states, L_MSE averaged over all rows with the agent
# rows zeroed (mse_weight 0.5 over expert rows).
# The decision after rows 1 and 2 (docs/benchmarks.md, issue 43): the shipped state recipes take
# the authors' three settings (paired_noise false, authors-minmax, mse_average batch), Sine's
# aside (no authors' config; its settings were chosen by measurement): on PointMaze and Walker
# they were not below difo's at the budget by more than the seeds' spread. The recipe files
# changed after rows 1-2 ran, so those entries spell out the settings their runs ran with and
# keep their runs' names. Rows 4-5 take the decided default: row 4 extends row 2's authors' arm
# on Walker to 1M; row 6 extends row 1's first entry (the authors' arm) to 2M instead of
# training it again.
format_version: 1
name: issue43-campaign
recipes:
  # 1. Kitchen: the authors' discriminator (the rescue), noise alone, one part at a time, BC.
  - recipe: ../microwave/difo.yaml
    name: microwave-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 1000000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [0, 1]
  - recipe: ../microwave/difo.yaml
    name: microwave-difo-paired_noisefalse
    set: {budget.env_steps: 300000, method.paired_noise: false, method.state_normalizer: expert-range,
          method.mse_weight: 1.0, method.mse_average: expert}
    seeds: [0]
  - recipe: ../microwave/difo.yaml
    name: microwave-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight1.0
    set: {budget.env_steps: 700000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 1.0, method.mse_average: expert}
    seeds: [1]
  - recipe: ../microwave/difo.yaml
    name: microwave-difo-paired_noisetrue-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 700000, method.paired_noise: true, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [1]
  - {recipe: ../microwave/bc.yaml, set: {eval.deterministic: false}, seeds: [0]}
  # 2. The A/B: the authors' discriminator against difo's (expert-range map, paired noise,
  # L_MSE over expert rows), both arms from one commit.
  - recipe: ../pointmaze/difo.yaml
    name: pointmaze-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 200000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [0, 1]
  - recipe: ../pointmaze/difo.yaml
    name: pointmaze-difo
    set: {budget.env_steps: 200000, method.paired_noise: true, method.state_normalizer: expert-range,
          method.mse_weight: 1.0, method.mse_average: expert}
    seeds: [0, 1]
  - recipe: ../walker/difo.yaml
    name: walker-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 300000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [0, 1]
  - recipe: ../walker/difo.yaml
    name: walker-difo
    set: {budget.env_steps: 300000, method.paired_noise: true, method.state_normalizer: expert-range,
          method.mse_weight: 1.0, method.mse_average: expert}
    seeds: [0, 1]
  # 3. CloseDrawer past its take-off, its shipped recipe (the authors' noise and crop).
  - {recipe: ../drawer/difo.yaml, set: {budget.env_steps: 200000}, seeds: [0, 1]}
  # 4. Walker past its take-off: row 2's authors' arm extended to 1M, DIFO-Uncond beside it (its
  # shipped recipe: the authors' map and noise).
  - recipe: ../walker/difo.yaml
    name: walker-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 1000000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [0, 1]
  - {recipe: ../walker/difo-uncond.yaml, set: {budget.env_steps: 1000000}, seeds: [0]}
  # 5. FetchPush past its take-off, its shipped recipe (the authors' discriminator).
  - {recipe: ../fetchpush/difo.yaml, set: {budget.env_steps: 1000000}, seeds: [0, 1]}
  # 6. Kitchen past its take-off: row 1's authors' arm extended to 2M, DIFO-Uncond beside it
  # (its shipped recipe: the authors' map and noise).
  - recipe: ../microwave/difo.yaml
    name: microwave-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
    set: {budget.env_steps: 2000000, method.paired_noise: false, method.state_normalizer: authors-minmax,
          method.mse_weight: 0.5, method.mse_average: expert}
    seeds: [0, 1]
  - {recipe: ../microwave/difo-uncond.yaml, set: {budget.env_steps: 2000000}, seeds: [0]}
  # 7. The ablations on PointMaze, 200k, against their curves: Fig. 7's λ_MSE:λ_BCE ratios
  # (1:0.1, PointMaze's default, is row 2's authors' arm), Fig. 8's n = 2, 5, 10 reward samples,
  # the appendix's L_MSE on agent data.
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_weight: 1.0, method.bce_weight: 0.0}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_weight: 1.0, method.bce_weight: 0.001}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_weight: 1.0, method.bce_weight: 0.01}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_weight: 1.0, method.bce_weight: 1.0}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_weight: 0.0, method.bce_weight: 1.0}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.n_reward_samples: 2}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.n_reward_samples: 5}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.n_reward_samples: 10}, seeds: [0, 1]}
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000, method.mse_on_agent: true}, seeds: [0, 1]}
  # 8. The stretch: AntMaze past its take-off, its shipped recipe (the authors' discriminator).
  - {recipe: ../antmaze/difo.yaml, set: {budget.env_steps: 1500000}, seeds: [0, 1]}
