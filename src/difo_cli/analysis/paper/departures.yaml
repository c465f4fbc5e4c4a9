# Every shipped recipe value that departs from the DIFO paper's appendix settings as transcribed
# in tests/paper_hyperparameters.yaml (whose header says how a key names a recipe value), with its
# reason. `recipes` are globs of shipped recipe files (`*` stays inside one path segment); in the
# recipes they match, every checked cell of `key` must depart from `paper` with exactly the
# `recipe` value (tests/test_paper_hyperparameters.py, so this list stays true), and each recipe
# says why in a comment on that key's line. `difo report` lists the entries that apply to the
# runs it reports.
format_version: 1

departures:
  # --- the RL backend -------------------------------------------------------------------------
  - recipes: [recipes/door.yaml, recipes/door/*.yaml]
    key: rl.algo
    paper: sac
    recipe: ppo
    reason: >-
      authors': the table's RL row swaps Door and Walker (notes §3, §5.4: ppo_il_door for Door,
      sac_il for Walker); the PPO table is ppo_il_door itself, Door's 10M budget and [64, 64] tanh
      policy are PPO-sized
  - recipes: [recipes/walker.yaml, recipes/walker/*.yaml]
    key: rl.algo
    paper: ppo
    recipe: sac
    reason: >-
      authors': the table's RL row swaps Door and Walker (notes §3, §5.4: sac_il for Walker);
      Walker's [512]×3 ReLU policy is the authors' SAC one
  - recipes: [recipes/door.yaml, recipes/door/*.yaml, recipes/carracing.yaml, recipes/carracing/*.yaml,
              recipes/microwave.yaml, recipes/microwave/*.yaml, recipes/drawer.yaml, recipes/drawer/*.yaml]
    key: rl.clip_range
    paper: 0.001
    recipe: 0.2
    reason: >-
      authors' (ppo_il_door and ppo_il_car, notes §5.4): a 0.001 ratio clip would barely move the
      policy per update, evidently a typo
  - recipes: [recipes/carracing.yaml, recipes/carracing/*.yaml, recipes/microwave.yaml,
              recipes/microwave/*.yaml, recipes/drawer.yaml, recipes/drawer/*.yaml]
    key: rl.n_epochs
    paper: 5
    recipe: 10
    reason: >-
      authors' ppo_il_car (notes §5.4), which CarRacing and Kitchen ran (the Meta-World config is
      the same): the PPO table's single column (headed "h") equals ppo_il_door in every other
      entry, so it documents the Door config, not the 8192-transition rollouts of ppo_il_car
  - recipes: [recipes/door.yaml, recipes/door/*.yaml]
    key: rl.disc_buffer_size
    paper: 1000000
    recipe: 10000
    reason: >-
      authors' (notes §5.2: 10,000 for Door): PPO is on-policy, its discriminator draws from the
      latest rollouts; 1M is the SAC replay size repeated across the row
  - recipes: [recipes/carracing.yaml, recipes/carracing/*.yaml]
    key: rl.disc_buffer_size
    paper: 1000000
    recipe: 8192
    reason: >-
      authors' (notes §5.2: 8192 for CarRacing, one ppo_il_car rollout): PPO is on-policy; 1M is
      the SAC replay size repeated across the row
  # --- DIFO-Uncond ------------------------------------------------------------------------------
  - recipes: [recipes/*/difo-uncond.yaml]
    key: method.bce_weight
    paper: 0
    recipe: 1.0
    reason: >-
      authors' (notes §3.7) and the paper's own text (Sec. 5, "optimized only with L_BCE"): with
      λ_BCE 0 the agent label would never be trained and the reward would carry no signal
  - recipes: [recipes/*/difo-uncond.yaml]
    key: method.mse_weight
    paper: 1
    recipe: 0.0
    reason: >-
      authors' (notes §3.7) and the paper's own text (Sec. 5, "optimized only with L_BCE"); the
      table's 0 / 1 is the BCE / MSE pair swapped
  # --- CarRacing discriminators (CNN) -------------------------------------------------------------
  - recipes: [recipes/carracing/gaifo.yaml, recipes/carracing/waifo.yaml, recipes/carracing/airlfo.yaml,
              recipes/carracing/difo-uncond.yaml]
    key: method.batch_size
    paper: 64
    recipe: 16
    reason: >-
      authors' demo batch 16 for CarRacing's CNN discriminators (notes §3, §3.7): the table's
      CarRacing column for these repeats the state-task defaults (it lists a 128×5 MLP)
  - recipes: [recipes/carracing/gaifo.yaml, recipes/carracing/waifo.yaml, recipes/carracing/airlfo.yaml]
    key: each(method.hidden)
    paper: 128
    recipe: 256
    reason: >-
      authors' CnnRewardNet (notes §3): conv trunk, linear to 512, MLP [256]×3; the table's 128×5
      is the state tasks' MLP discriminator
  - recipes: [recipes/carracing/gaifo.yaml, recipes/carracing/waifo.yaml, recipes/carracing/airlfo.yaml]
    key: len(method.hidden)
    paper: 5
    recipe: 3
    reason: >-
      authors' CnnRewardNet (notes §3): conv trunk, linear to 512, MLP [256]×3; the table's 128×5
      is the state tasks' MLP discriminator
  # --- environments and data (the task registry, src/difo_cli/envs/registry.py) -----------------
  - recipes: [recipes/walker.yaml, recipes/walker/*.yaml]
    key: task.env_id
    paper: Walker2d-v4
    recipe: Walker2d-v5
    reason: >-
      kept v5 (the task registry's value): v5 fixes v4's asymmetric foot friction (both feet get
      the left foot's, Gymnasium issue 477) and is the version Gymnasium maintains; the shipped
      PPO expert and its demo are v5. The dynamics differ only at the right foot's contacts, so
      returns stay comparable with the paper's v4 numbers at the level of our evidence
  - recipes: [recipes/fetchpush.yaml, recipes/fetchpush/*.yaml]
    key: task.env_id
    paper: FetchPush-v2
    recipe: FetchPushDense-v4
    reason: >-
      FetchPush-v2 is not registered in gymnasium-robotics 1.4 (only v1, on mujoco-py, and v4);
      v4 is v2 with two reset fixes (v3: reset restores the internal state; v4: the initial state
      matches its documentation), same 31-d task; Dense only changes the logged, unused reward
      (the authors used Dense too, notes §4.1)
  - recipes: [recipes/pointmaze.yaml, recipes/pointmaze/*.yaml]
    key: task.env_id
    paper: PointMaze_Medium-v3
    recipe: PointMaze_MediumDense-v3
    reason: >-
      Dense only changes the logged, unused reward (the authors used Dense too, notes §4.1)
  - recipes: [recipes/antmaze.yaml, recipes/antmaze/*.yaml, recipes/antmaze-noisy.yaml,
              recipes/antmaze-noisy/*.yaml]
    key: task.env_id
    paper: AntMaze_UMaze-v4
    recipe: AntMaze_UMazeDense-v4
    reason: >-
      Dense only changes the logged, unused reward (the authors used Dense too, notes §4.1)
  - recipes: [recipes/door.yaml, recipes/door/*.yaml]
    key: task.env_id
    paper: AdroitHandDoorCustom-v1
    recipe: AdroitHandDoor-v1
    reason: >-
      the authors' Custom id is their copy of AdroitHandDoor-v1 with success at hinge >= 0.5 rad
      (notes §4.2); the door task reads success with that threshold itself
  - recipes: [recipes/carracing.yaml, recipes/carracing/*.yaml]
    key: task.env_id
    paper: CarRacing-v2
    recipe: CarRacing-v3
    reason: >-
      CarRacing-v2 is not registered in gymnasium 1.x; v3 differs only in ending a completed lap as
      a termination instead of a truncation
  - recipes: [recipes/antmaze.yaml, recipes/antmaze/*.yaml, recipes/antmaze-noisy.yaml,
              recipes/antmaze-noisy/*.yaml]
    key: task.horizon
    paper: 70
    recipe: 700
    reason: >-
      authors' 700 steps (notes §4.1); the paper's 7,000 transitions per 100 demos (and 14,000 per
      200, 1,750 per 25) imply 70-step episodes, a tenth of the authors' fixed horizon: the counts
      look 10× off
  # --- CPU-sized and toy variants ----------------------------------------------------------------
  - recipes: [recipes/pointmaze-umaze.yaml, recipes/pointmaze-umaze/*.yaml]
    key: task.env_id
    paper: PointMaze_Medium-v3
    recipe: PointMaze_UMazeDense-v3
    reason: >-
      pointmaze-umaze is the CPU-sized variant of pointmaze (the U-maze); recipes/pointmaze* keep
      the paper's medium maze
  - recipes: [recipes/pointmaze-umaze.yaml, recipes/pointmaze-umaze/*.yaml]
    key: task.horizon
    paper: 600
    recipe: 300
    reason: >-
      pointmaze-umaze is the CPU-sized variant (the U-maze is solved in 300 steps); pointmaze keeps
      the paper's 600
  - recipes: [recipes/pointmaze-umaze.yaml, recipes/pointmaze-umaze/*.yaml]
    key: budget.env_steps
    paper: 1000000
    recipe: 300000
    reason: >-
      pointmaze-umaze is the CPU-sized variant; recipes/pointmaze* keep the paper's 1M
  - recipes: [recipes/sine.yaml, recipes/sine/*.yaml]
    key: rl.lr
    paper: 3.0e-4
    recipe: 1.0e-3
    reason: >-
      the Sine toy is not a task of the RL table (the appendix gives its data only); lr 1e-3 is
      what learns in 64k steps (measured, see the recipe's header)
  # --- pixel DIFO (issue 29) ------------------------------------------------------------------
  - recipes: [recipes/carracing.yaml, recipes/carracing/difo.yaml]
    key: method.disc_lr
    paper: 1.0e-4
    recipe: 1.0e-3
    reason: >-
      at 1e-4 the 2D U-Net barely trains in the 64 discriminator steps a round gives it (Adam moves
      a weight by about the learning rate per step): its label does not matter for ~7 rounds
      (issue 15's runs); offline on CloseDrawer 1e-3 separates demo from random frames at round 2
      (docs/benchmarks.md, issue 29). CloseDrawer's recipe takes the same value (not a column of
      the paper's table)

# Where the paper does not say and difo departs from the authors' code (official notes §6), with
# the authors' value. `recipes` may write `{a,b}` for alternatives; every recipe they match must
# hold `recipe` at `key` (tests/test_paper_hyperparameters.py). Issue 43 measures each against
# the authors' (recipes/sweeps/issue43-campaign.yaml, its A/B rows; docs/benchmarks.md).
# `earlier_recipes` are recipe files that held `recipe` until they took the authors' value (none
# of them holds it now): `difo report` still lists the departure for their runs that hold it.
authors:
  - recipes: ["recipes/{sine,carracing}.yaml", "recipes/{sine,carracing}/difo.yaml",
              "recipes/{sine,carracing,drawer}/difo-uncond.yaml"]
    earlier_recipes: [&state_top "recipes/{pointmaze,pointmaze-umaze,antmaze,antmaze-noisy,fetchpush,door,walker,microwave}.yaml",
                      &state_difo "recipes/{pointmaze,pointmaze-umaze,antmaze,antmaze-noisy,fetchpush,door,walker,microwave}/difo.yaml",
                      &state_uncond "recipes/{pointmaze,pointmaze-umaze,antmaze,antmaze-noisy,fetchpush,door,walker,microwave}/difo-uncond.yaml",
                      &antmaze_counts "recipes/antmaze/difo-{25,50,100,200}.yaml",
                      "recipes/drawer.yaml", "recipes/drawer/difo.yaml"]
    key: method.paired_noise
    authors: false
    recipe: true
    reason: >-
      difo draws one (t, ε) per transition for both labels, so that the logit L_A − L_E is the
      difference of the two labels' losses on the same noisy input (less noise in the reward);
      the authors draw them independently per label (two _diffusion_loss calls, each with its own
      randn and time draw; notes §6 item 1). The other state recipes (DIFO and DIFO-Uncond) and
      CloseDrawer's DIFO take theirs, with the map and L_MSE below: issue 43's A/B (row 2, both
      arms ×2 from one commit, training return by the report's window rule) found the authors'
      three settings not below difo's by more than the seeds' spread at the budget, on PointMaze
      (75.4% ± 7.9 against 77.2% ± 6.8 over 178k–200k; paper 76.4 [73.4, 79.4]) and Walker (440.5
      ± 55.9 against 529.7 ± 317.4 over 262k–300k; paper 381.0 [319.1, 443.0]), though difo's led
      Walker by more than the spread from 100k to 250k (236.4 against −75.8 at 100k). Sine keeps
      difo's three settings (the authors have none for it): with theirs its training return over
      56k–64k is −0.060 ± 0.009 against difo's −0.037 ± 0.001 (two seeds each, the demos' own
      −0.038), below by more than the spread; the pixel recipes but CloseDrawer's DIFO are
      unmeasured with theirs
  - recipes: [recipes/sine.yaml, "recipes/sine/{difo,difo-uncond}.yaml"]
    earlier_recipes: [*state_top, *state_difo, *state_uncond, *antmaze_counts]
    key: method.state_normalizer
    authors: authors-minmax
    recipe: expert-range
    reason: >-
      difo maps vector states into the networks by the expert demos' range, fixed before
      training; the authors' MinMaxNorm starts at [0, 1] and widens with every discriminator batch
      of expert and agent states, early random-policy outliers included (notes §1.3, §6 item 5),
      so its map moves while the discriminator learns. The state recipes but Sine's take theirs:
      on Kitchen it rescues DIFO (issue 43, row 1: seed 1 to 98% at 1M with it, 0% to 300k
      without it), and with the authors' noise and L_MSE it is not below difo's on PointMaze and
      Walker (row 2; see method.paired_noise). On Sine the authors' three settings are below
      difo's (see method.paired_noise), so Sine keeps difo's
  - recipes: ["recipes/{sine,pointmaze,pointmaze-umaze,antmaze,antmaze-noisy,fetchpush,door,walker,microwave}/{gaifo,waifo,airlfo}.yaml"]
    key: method.state_normalizer
    authors: running mean and std (imitation's RunningNorm, updated on every training batch)
    recipe: expert-range
    reason: >-
      the authors' GAIfO, WAIfO and AIRLfO discriminators are imitation's BasicRewardNet, whose
      RunningNorm standardises concat(s, s') by a running mean and variance updated in train mode
      (notes §3); difo has no running map and gives them its frozen expert-range map (the
      authors' widening MinMaxNorm, which difo's DIFO recipes take, is their DIFO's, not their
      baselines')
  - recipes: ["recipes/{sine,carracing,drawer}.yaml", "recipes/{sine,carracing,drawer}/difo.yaml"]
    earlier_recipes: [*state_top, *state_difo, *antmaze_counts]
    key: method.mse_average
    authors: batch
    recipe: expert
    reason: >-
      difo averages L_MSE over the expert rows, as Eq. 7 writes it; the authors average it over
      all rows with the agent rows zeroed (notes §6 item 3), half of that on equal halves: the
      same λ_MSE = 1 weighs their L_MSE half as much against the BCE term. `mse_average: batch`
      is theirs (issue 43's campaign ran it as `mse_weight: 0.5`, the same loss), and the state
      recipes but Sine's take it with the authors' noise and map (row 2; Sine's A/B: see
      method.paired_noise); the pixel recipes are unmeasured with it
