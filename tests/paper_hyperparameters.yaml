# The DIFO paper's appendix settings, transcribed as data; every place a shipped recipe departs
# from them is in src/difo_cli/analysis/paper/departures.yaml. tests/test_paper_hyperparameters.py
# checks each shipped recipe against both.
#
# Source: ../shared/reference/difo-paper.tex (paths relative to the repository root)
#   - table:hyperparameter      appendix "Training details", tex lines 1614-1757 (per method × task)
#   - table:rl-hyperparameter   appendix "Hyperparameters", tex lines 1780-1808 (SAC and PPO)
#   - table:env-description     appendix "Environment & task details", tex lines 1339-1399
#   - table:env-expertnum       same appendix, tex lines 1409-1469; the Sine paragraph after it
#   - text: Sec. 4.3 (single denoising step), Sec. 5 "Baselines and variants" and Fig. main_result
#     (five seeds), Sec. 5 "Data efficiency" (200/100/50/25 AntMaze demos), appendix
#     "Stochastic environment" (σ 0.5), appendix "Optimizing L_MSE with agent data",
#     appendix "Model architectures" (the 2D U-Net on pixels).
# The authors' code as ../shared/reference/official-implementation-notes.md describes it is
# called "the authors'" below (notes §N).
#
# Keys name a value of the resolved recipe (`difo_cli.recipes.load(path).model_dump(mode="json")`):
#   a.b          a field;                      len(a.b)   its length;
#   each(a.b)    the one value all its items share (the list itself if they differ);
#   a|b          a, or b where a is null;      a*b        the product;
#   task.x       attribute x of the recipe's task (difo_cli.envs.registry.TaskSpec);
#   {sac: k1, ppo: k2}   by the recipe's rl.algo;   null   no counterpart (`why` says why).
# `skip: {Column: reason}` leaves a cell unchecked where the row does not describe what the
# recipe builds there.
#
# Choices (where a recipe keeps a value other than the paper's, it is declared with its reason in
# src/difo_cli/analysis/paper/departures.yaml, package data that `difo report` reads too, and the
# reason is also a comment next to the key in the recipe):
#   the paper's value is the reference; a recipe keeps the authors' value only where their
#   reported runs used it AND the table cell is evidently not what ran (it contradicts the
#   paper's own text or other tables, is implausible, or repeats a default into a column whose
#   component it does not describe), where the value is not the recipe's to change (the task
#   registry), or where it is a deliberate CPU-sized variant. Where the authors' code silently
#   drops a configured value (a wiring bug), the configured value is followed when it agrees with
#   the paper. Reviewed cells whose recipes were changed to the paper's value are under `resolved`.

columns: [PointMaze, AntMaze, FetchPush, AdroitDoor, Walker, CarRacing]  # table:hyperparameter

# difo task -> paper column. microwave (OpenMicrowave) and drawer (CloseDrawer) are not columns
# of table:hyperparameter; they are checked against the RL table, the environment and expert
# tables and the text only. sine is the appendix toy: the appendix gives its data only.
task_columns:
  pointmaze: PointMaze
  pointmaze-umaze: PointMaze     # CPU-sized variant; follows PointMaze (see departures)
  antmaze: AntMaze
  antmaze-noisy: AntMaze         # appendix "Stochastic environment": AntMaze with action noise
  fetchpush: FetchPush
  door: AdroitDoor
  walker: Walker
  carracing: CarRacing

# table:hyperparameter, every method and row in it, values in `columns` order.
hyperparameters:
  rl_algorithm:   # the table's first row, for every method that runs RL
    methods: [gaifo, waifo, airlfo, difo, difo-uncond, difo-na]
    rows:
      - {paper: RL Algorithm, key: rl.algo, values: [sac, sac, sac, sac, ppo, ppo]}

  BC:
    method: bc
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [128, 128, 128, 128, 128, 128]}
      - {paper: Learning Rate, key: method.lr, values: [3.0e-4, 3.0e-4, 3.0e-4, 1.0e-4, 3.0e-4, 3.0e-4]}
      - {paper: L2 Weight, key: method.l2_weight, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]}
      - {paper: Training Steps, key: budget.batches, values: [100000, 500000, 500000, 500000, 500000, 500000]}

  BCO:
    method: bco
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [128, 128, 128, 128, 128, 128]}
      - {paper: Learning Rate, key: method.lr, values: [3.0e-4, 3.0e-4, 3.0e-4, 1.0e-4, 3.0e-4, 1.0e-4]}
      - {paper: L2 Weight, key: method.l2_weight, values: [1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3]}
      - {paper: Entropy Weight, key: method.ent_weight, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]}
      - {paper: α, key: method.alpha, values: [0.01, 0.2, 1.0, 5.0, 1.0, 5.0]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}
      # Not rendered: the tex has this row commented out (`% & Inv Hidden Dimensions ...`,
      # line 1652). It is the authors' configured inv_hidden_dim (notes §3.4: 128, Walker 1024),
      # which their code never forwards (it always builds 64). Followed as the intended width.
      - {paper: "Inv Hidden Dimensions (commented out in the tex)", key: "each(method.inverse_hidden)",
         values: [128, 128, 128, 128, 1024, 128]}

  GAIfO:
    method: gaifo
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-5, 1.0e-4]}
      - {paper: Disc. Hidden Dimensions, key: "each(method.hidden)", values: [128, 128, 128, 128, 128, 128]}
      - {paper: Disc. Hidden Layers, key: "len(method.hidden)", values: [5, 5, 5, 4, 5, 5]}
      - {paper: Disc. Buffer Size, key: {sac: rl.buffer_size, ppo: rl.disc_buffer_size},
         values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  WAIfO:
    method: waifo
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-5, 1.0e-4]}
      - {paper: Disc. Buffer Size, key: {sac: rl.buffer_size, ppo: rl.disc_buffer_size},
         values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000]}
      - {paper: Disc. Hidden Dimensions, key: "each(method.hidden)", values: [128, 128, 128, 128, 128, 128]}
      - {paper: Disc. Hidden Layers, key: "len(method.hidden)", values: [5, 5, 5, 4, 5, 5]}
      - {paper: Regularize Epsilon, key: method.epsilon, values: [1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3]}
      - {paper: Regularize Function, key: null, values: [L2, L2, L2, L2, L2, L2],
         why: "not a setting: WAIfO's regulariser is the L2 one in difo_cli.methods.waifo"}
      - {paper: Gradient Clipping, key: method.max_grad_norm, values: [1, 1, 1, 1, 1, 1]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  AIRLfO:
    method: airlfo
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-5, 1.0e-4, 1.0e-5]}
      - {paper: Disc. Buffer Size, key: {sac: rl.buffer_size, ppo: rl.disc_buffer_size},
         values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000]}
      - {paper: Disc. Hidden Dimensions, key: "each(method.hidden)", values: [128, 128, 128, 128, 128, 128]}
      - {paper: Disc. Hidden Layers, key: "len(method.hidden)", values: [5, 5, 5, 4, 5, 5]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  DePO:
    method: depo
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: IDM. Batch Size, key: method.idm_batch_size, values: [256, 256, 256, 256, 256, 256]}
      - {paper: IDM. Learning Rate, key: method.idm_lr, values: [3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  IQ-Learn:
    method: iq-learn
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [256, 256, 256, 256, 256, 256]}
      - {paper: Actor Learning Rate, key: method.actor_lr, values: [3.0e-5, 3.0e-5, 3.0e-5, 3.0e-5, 3.0e-5, 3.0e-5]}
      - {paper: Critic Learning Rate, key: method.critic_lr, values: [3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4]}
      - {paper: Entropy Coefficient, key: method.ent_coef, values: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  OT:
    method: ot
    rows:
      - {paper: Batch Size, key: rl.batch_size, values: [256, 256, 256, 256, 256, 256]}
      - {paper: Reward Scale, key: method.reward_scale, values: [100, 100, 100, 100, 100, 100]}
      - {paper: "# Expert Samples", key: method.n_expert_samples, values: [10, 10, 10, 10, 10, 10]}
      - {paper: Learning Rate, key: rl.lr, values: [3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4, 3.0e-4]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  DIFO:
    method: difo
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]}
      - {paper: Disc. Buffer Size, key: {sac: rl.buffer_size, ppo: rl.disc_buffer_size},
         values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000]}
      - {paper: BCE Weight λ_BCE, key: method.bce_weight, values: [0.1, 0.01, 0.01, 0.001, 0.01, 0.1]}
      - {paper: MSE Weight λ_MSE, key: method.mse_weight, values: [1, 1, 1, 1, 1, 1]}
      # λσ (Eq. 4) is the reward's scale and "Logit Scale" the training one: they differ only
      # for DIFO-Uncond, whose authors train with 1 and reward with 10 (notes §1.7, §3.7).
      - {paper: λσ, key: "method.reward_logit_scale|method.logit_scale", values: [10, 10, 10, 10, 10, 10]}
      - {paper: U-Net Units, key: method.units, values: [[256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256]],
         skip: {CarRacing: "pixels: the 2D U-Net is method.unet_channels (see `pixel_unet`); units configures the vector MLP U-Net only"}}
      - {paper: Embedding Dimension, key: method.emb_dim, values: [128, 128, 128, 128, 32, 128],
         skip: {CarRacing: "pixels: emb_dim configures the vector MLP U-Net only"}}
      - {paper: Denoising Sample Range, key: method.reward_t_range, values: [[250, 750], [250, 750], [250, 750], [250, 750], [250, 750], [250, 750]]}
      - {paper: Denoising Timestep, key: method.n_timesteps, values: [1000, 1000, 1000, 1000, 1000, 1000]}
      - {paper: Logit Scale, key: method.logit_scale, values: [10, 10, 10, 10, 10, 10]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  DIFO-Uncond:
    method: difo-uncond
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]}
      - {paper: Disc. Buffer Size, key: {sac: rl.buffer_size, ppo: rl.disc_buffer_size},
         values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000]}
      - {paper: BCE Weight λ_BCE, key: method.bce_weight, values: [0, 0, 0, 0, 0, 0]}
      - {paper: MSE Weight λ_MSE, key: method.mse_weight, values: [1, 1, 1, 1, 1, 1]}
      - {paper: λσ, key: "method.reward_logit_scale|method.logit_scale", values: [10, 10, 10, 10, 10, 10]}
      - {paper: U-Net Units, key: method.units, values: [[256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256], [256, 256, 256]],
         skip: {CarRacing: "pixels: the joint 2D U-Net is method.unet_channels; units configures the vector MLP U-Net only"}}
      - {paper: Embedding Dimension, key: method.emb_dim, values: [128, 128, 128, 128, 128, 128],
         skip: {CarRacing: "pixels: emb_dim configures the vector MLP U-Net only"}}
      - {paper: Denoising Sample Range, key: method.reward_t_range, values: [[250, 750], [250, 750], [250, 750], [250, 750], [250, 750], [250, 750]]}
      - {paper: Denoising Timestep, key: method.n_timesteps, values: [1000, 1000, 1000, 1000, 1000, 1000]}
      - {paper: Logit Scale, key: method.logit_scale, values: [1, 1, 1, 1, 1, 1]}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

  DIFO-NA:
    method: difo-na
    rows:
      - {paper: Batch Size, key: method.batch_size, values: [64, 64, 64, 64, 64, 64]}
      # DIFO-NA trains its diffusion model once, on expert data: this is the pre-training lr.
      - {paper: Disc. Learning Rate, key: method.disc_lr, values: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]}
      - {paper: Disc. Buffer Size, key: null, values: [1000000, 1000000, 1000000, 1000000, 1000000, 1000000],
         why: "DIFO-NA keeps no agent data for its (frozen) reward; the row is copied from DIFO's block"}
      - {paper: BCE Weight λ_BCE, key: null, values: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01],
         why: "DIFO-NA has no BCE term (Sec. 5: pre-trained on expert data only)"}
      - {paper: MSE Weight λ_MSE, key: null, values: [1, 1, 1, 1, 1, 1],
         why: "DIFO-NA's only loss is the expert denoising loss; there is nothing to weigh it against"}
      - {paper: λσ, key: null, values: [10, 10, 10, 10, 10, 10],
         why: "DIFO-NA's reward is −L_E, with no sigmoid or logit"}
      - {paper: U-Net Units, key: method.units, values: [[512, 512, 512, 512], [512, 512, 512, 512], [512, 512, 512, 512], [512, 512, 512, 512], [512, 512, 512, 512], [256, 256, 256]],
         skip: {CarRacing: "pixels: the 2D U-Net is method.unet_channels; units configures the vector MLP U-Net only"}}
      - {paper: Embedding Dimension, key: method.emb_dim, values: [128, 256, 256, 256, 256, 128],
         skip: {CarRacing: "pixels: emb_dim configures the vector MLP U-Net only"}}
      - {paper: Denoising Sample Range, key: method.reward_t_range, values: [[250, 750], [250, 750], [250, 750], [250, 750], [250, 750], [250, 750]]}
      - {paper: Denoising Timestep, key: method.n_timesteps, values: [1000, 1000, 1000, 1000, 1000, 1000]}
      - {paper: Logit Scale, key: null, values: [10, 10, 10, 10, 10, 10],
         why: "DIFO-NA's reward is −L_E, with no sigmoid or logit"}
      - {paper: "# Environment Steps", key: budget.env_steps, values: [1000000, 3000000, 1500000, 10000000, 5000000, 3000000]}

# table:rl-hyperparameter (one column, headed "h"), for every recipe whose rl.algo is sac or ppo.
rl:
  sac:
    - {paper: Learning Rate, key: rl.lr, value: 3.0e-4}
    - {paper: Batch Size, key: rl.batch_size, value: 256}
    - {paper: Discount Factor γ, key: rl.gamma, value: 0.99}
  ppo:
    - {paper: Learning Rate, key: rl.lr, value: 1.0e-4}
    - {paper: Batch Size, key: rl.batch_size, value: 128}
    - {paper: Discount Factor γ, key: rl.gamma, value: 0.99}
    - {paper: Clip, key: rl.clip_range, value: 0.001}
    - {paper: GAE λ, key: rl.gae_lambda, value: 0.95}
    - {paper: Value Function Coefficient, key: rl.vf_coef, value: 0.5}
    - {paper: Entropy Coefficient, key: rl.ent_coef, value: 0}
    - {paper: Maximum gradient norm, key: rl.max_grad_norm, value: 0.6}
    - {paper: "# Epochs", key: rl.n_epochs, value: 5}

# table:env-description and table:env-expertnum, per paper task (all eight), checked on every
# recipe of the listed difo tasks. `horizon` is not in the tex: it is # of transitions /
# # of trajectories, what a fixed-horizon task's demos imply (checked as task.horizon).
environments:
  PointMaze:
    tasks: [pointmaze, pointmaze-umaze]
    id: PointMaze_Medium-v3
    obs: 8
    act: 2
    fixed_horizon: true
    trajectories: 60
    transitions: 36000
    source: D4RL
  AntMaze:
    tasks: [antmaze, antmaze-noisy]
    id: AntMaze_UMaze-v4
    obs: 31
    act: 8
    fixed_horizon: true
    trajectories: 100
    transitions: 7000
    source: Minari
  FetchPush:
    tasks: [fetchpush]
    id: FetchPush-v2
    obs: 31
    act: 4
    fixed_horizon: true
    trajectories: 50
    transitions: 2500
    source: Own SAC expert
  AdroitDoor:
    tasks: [door]
    id: AdroitHandDoorCustom-v1
    obs: 39
    act: 28
    fixed_horizon: true
    trajectories: 50
    transitions: 10000
    source: D4RL
  Walker:
    tasks: [walker]
    id: Walker2d-v4
    obs: 17
    act: 6
    fixed_horizon: true
    trajectories: 1
    transitions: 1000
    source: Own SAC expert
  OpenMicrowave:
    tasks: [microwave]
    id: FrankaKitchen-v1
    obs: 59
    act: 9
    fixed_horizon: true
    trajectories: 5
    transitions: 300
    source: D4RL
  CarRacing:
    tasks: [carracing]
    id: CarRacing-v2
    obs: [96, 96, 3]
    # Appendix "Preprocessing": frame skip 2, resized, grayscale, 64×64, 2 frames stacked.
    agent_obs: [2, 64, 64]
    frame_skip: 2
    act: 3
    fixed_horizon: false   # so its 340 transitions imply no horizon
    trajectories: 1
    transitions: 340
    source: Own PPO expert
  CloseDrawer:
    tasks: [drawer]
    id: null               # "N/A" in the tex
    obs: [64, 64, 3]
    agent_obs: [3, 64, 64]  # the same image, channels first
    act: 4
    fixed_horizon: true
    trajectories: 1
    transitions: 100
    source: Own Script expert
# Unchecked: the action dimension and fixed_horizon are not TaskSpec fields (tests/test_envs.py
# builds the envs); the demos' source is the dataset's, not a recipe's.

# The Sine paragraph after table:env-expertnum: 25,000 state-only transitions (s, s'),
# s' = sin(6πs) + s + N(0, 0.05²). No training settings are given for it.
sine:
  tasks: [sine]
  transitions: 25000
  noise_std: 0.05   # unchecked: the generator's constant (difo_cli.envs.experts), not a recipe's

# Settings stated in the text, not the tables.
text:
  - {paper: "five random seeds (Fig. main_result, Sec. 5 'Experimental results')", key: "len(seeds)", value: 5,
     tasks: [pointmaze, pointmaze-umaze, antmaze, antmaze-noisy, fetchpush, door, walker, microwave, carracing, drawer]}
  - {paper: "reward from a single denoising step (Sec. 4.3, after Eq. 9)", key: method.n_reward_samples, value: 1,
     methods: [difo]}
  - {paper: "L_MSE on expert data only (appendix 'Optimizing L_MSE with agent data')", key: method.mse_on_agent,
     value: false, methods: [difo]}
  - {paper: "action + 0.5·N(0, 1) (appendix 'Stochastic environment')", key: "action_noise|task.action_noise",
     value: 0.5, tasks: [antmaze-noisy]}

# Appendix "Model architectures", image observations: "3 down-sampling blocks and 3 up-sampling
# blocks. Each block consists of 2 convolution residual layers, with group normalization applied
# using 4 groups." It describes DIFO's model; the DIFO-NA and DIFO-Uncond pixel nets are the
# authors' larger ones (notes §1.8), which the paper does not describe.
pixel_unet:
  methods: [difo]
  tasks: [carracing, drawer]
  rows:
    - {paper: down/up-sampling blocks, key: "len(method.unet_channels)", value: 3}
    - {paper: convolution residual layers per block, key: method.unet_layers_per_block, value: 2}
    - {paper: group normalization groups, key: method.unet_groups, value: 4}

# Deliberate variants: recipes that change one transcribed value by design, with the value the
# paper gives for that variant. Sec. 5 "Data efficiency": 200, 100, 50 and 25 AntMaze
# trajectories (14,000, 7,000, 3,500 and 1,750 transitions).
variants:
  - {recipe: recipes/antmaze/difo-200.yaml, key: demos.n_trajectories, paper: 200, transitions: 14000}
  - {recipe: recipes/antmaze/difo-100.yaml, key: demos.n_trajectories, paper: 100, transitions: 7000}
  - {recipe: recipes/antmaze/difo-50.yaml, key: demos.n_trajectories, paper: 50, transitions: 3500}
  - {recipe: recipes/antmaze/difo-25.yaml, key: demos.n_trajectories, paper: 25, transitions: 1750}

# Reviewed cells whose recipes were changed to the paper's value (issue 12). Checked like the rest
# (each must now match the paper); kept here as the record of what was chosen and why.
resolved:
  - recipes: [recipes/door.yaml, recipes/door/difo.yaml]
    key: method.bce_weight
    paper: 0.001
    was: 0.01
    reason: a specific per-task entry, not implausible; the authors' exp_config used 0.01
  - recipes: [recipes/fetchpush.yaml, recipes/fetchpush/difo.yaml]
    key: method.bce_weight
    paper: 0.01
    was: 0.1
    reason: a specific per-task entry, not implausible; the authors' exp_config used 0.1
  - recipes: [recipes/fetchpush.yaml, recipes/fetchpush/difo.yaml]
    key: method.emb_dim
    paper: 128
    was: 256
    reason: the paper's 128 (as on every other vector task); the authors' exp_config used 256
  - recipes: [recipes/door/gaifo.yaml, recipes/door/waifo.yaml]
    key: method.disc_lr
    paper: 1.0e-4
    was: 1.0e-5
    reason: >-
      per-method, per-task entries (the table gives 1e-5 to AIRLfO on Door but not to GAIfO or
      WAIfO); the authors' config set 1e-5 for all three on Door, Kitchen and Walker
  - recipes: [recipes/walker/airlfo.yaml]
    key: method.disc_lr
    paper: 1.0e-4
    was: 1.0e-5
    reason: as above (the table gives 1e-5 on Walker to GAIfO and WAIfO, not AIRLfO)
  - recipes: [recipes/carracing/airlfo.yaml]
    key: method.disc_lr
    paper: 1.0e-5
    was: 1.0e-4
    reason: a specific entry that differs from the row's default; the authors' car config kept 1e-4
  - recipes: [recipes/walker/difo-uncond.yaml]
    key: method.emb_dim
    paper: 128
    was: 32
    reason: the paper gives 128 for DIFO-Uncond on every task; 32 was copied from DIFO's Walker
  - recipes: [recipes/antmaze/bc.yaml, recipes/antmaze-noisy/bc.yaml]
    key: method.l2_weight
    paper: 1.0e-4
    was: 1.0e-3
    reason: the paper's 1e-4; the authors' AntMaze override was 1e-3 (notes §3.5)
  - recipes: [recipes/*/difo-na.yaml]
    key: method.disc_lr
    paper: 1.0e-4
    was: 1.0e-3
    reason: >-
      the paper's 1e-4 is also the authors' configured diffusion lr (diffusion.yaml), which their
      DIFO-NA command never loaded, so Adam's default 1e-3 ran (notes §3.6); microwave and drawer
      (no column) take 1e-4 for the same reason, sine keeps its toy 1e-3
  - recipes: [recipes/pointmaze/bco.yaml, recipes/pointmaze-umaze/bco.yaml, recipes/antmaze/bco.yaml,
              recipes/antmaze-noisy/bco.yaml, recipes/fetchpush/bco.yaml, recipes/door/bco.yaml,
              recipes/carracing/bco.yaml]
    key: each(method.inverse_hidden)
    paper: 128
    was: 64
    reason: >-
      the commented-out tex row and the authors' config (inv_hidden_dim 128, Walker 1024) agree;
      their code never forwarded it and built 64 (notes §3.4); Walker already had its 1024, and
      microwave and drawer (no column) take the authors' default 128 too
