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
# Run it from a clone of its own (with its own venv), not the checkout being worked on: the
# sweep's workers are spawned processes that import difo when they start, so an edit in
# progress would reach the runs started after it.
# "The authors' discriminator" is their three settings together (official notes §6): one
# (t, ε) drawn per label, MinMaxNorm of the states, L_MSE averaged over all rows with the agent
# rows zeroed (mse_weight 0.5 over expert rows).
# Rows 4-5 (walker, fetchpush past take-off) take the default decided after the A/B of row 2 and
# go in before row 6 then; row 6 extends row 1's first entry (the authors' arm, decided by row 1)
# to 2M instead of training it again.
format_version: 1
name: issue43-campaign
recipes:
  # 1. Kitchen: the authors' discriminator (the rescue), noise alone, one part at a time, BC.
  - recipe: ../microwave/difo.yaml
    set: {budget.env_steps: 1000000, method.paired_noise: false,
          method.state_normalizer: authors-minmax, method.mse_weight: 0.5}
    seeds: [0, 1]
  - {recipe: ../microwave/difo.yaml, set: {budget.env_steps: 300000, method.paired_noise: false},
     seeds: [0]}
  - recipe: ../microwave/difo.yaml
    set: {budget.env_steps: 700000, method.paired_noise: false,
          method.state_normalizer: authors-minmax, method.mse_weight: 1.0}
    seeds: [1]
  - recipe: ../microwave/difo.yaml
    set: {budget.env_steps: 700000, method.paired_noise: true,
          method.state_normalizer: authors-minmax, method.mse_weight: 0.5}
    seeds: [1]
  - {recipe: ../microwave/bc.yaml, set: {eval.deterministic: false}, seeds: [0]}
  # 2. The A/B: the authors' discriminator against difo's (expert-range map, paired noise,
  # L_MSE over expert rows), both arms from one commit.
  - recipe: ../pointmaze/difo.yaml
    set: {budget.env_steps: 200000, method.paired_noise: false,
          method.state_normalizer: authors-minmax, method.mse_weight: 0.5}
    seeds: [0, 1]
  - {recipe: ../pointmaze/difo.yaml, set: {budget.env_steps: 200000}, seeds: [0, 1]}
  - recipe: ../walker/difo.yaml
    set: {budget.env_steps: 300000, method.paired_noise: false,
          method.state_normalizer: authors-minmax, method.mse_weight: 0.5}
    seeds: [0, 1]
  - {recipe: ../walker/difo.yaml, set: {budget.env_steps: 300000}, seeds: [0, 1]}
  # 3. CloseDrawer past its take-off, its shipped recipe (the authors' noise and crop).
  - {recipe: ../drawer/difo.yaml, set: {budget.env_steps: 200000}, seeds: [0, 1]}
  # 6. Kitchen past its take-off: row 1's authors' arm extended to 2M, DIFO-Uncond beside it.
  - recipe: ../microwave/difo.yaml
    set: {budget.env_steps: 2000000, method.paired_noise: false,
          method.state_normalizer: authors-minmax, method.mse_weight: 0.5}
    seeds: [0, 1]
  - {recipe: ../microwave/difo-uncond.yaml, set: {budget.env_steps: 2000000}, seeds: [0]}
