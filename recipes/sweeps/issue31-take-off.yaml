# Issue 31: DIFO past its take-off where the paper's curves separate, each task at its budget,
# shipped recipes, two runs at a time with one torch thread each (order: cheapest and most
# telling first, as the issue lists them). Run it again after a stop: finished runs are skipped,
# stopped ones resume.
#   DIFO_RUNS=$HOME/difo-runs/evidence difo sweep recipes/sweeps/issue31-take-off.yaml --jobs 2 --set torch_threads=1
#   difo report $HOME/difo-runs/evidence --out docs/report
format_version: 1
name: issue31-take-off
recipes:
  - {recipe: ../door/difo.yaml, set: {budget.env_steps: 5000000}, seeds: [0, 1]}
  - {recipe: ../microwave/difo.yaml, set: {budget.env_steps: 2000000}, seeds: [0, 1]}
  - {recipe: ../microwave/difo-uncond.yaml, set: {budget.env_steps: 2000000}, seeds: [0]}
  - {recipe: ../drawer/difo.yaml, set: {budget.env_steps: 200000}, seeds: [0, 1]}
  - {recipe: ../drawer/gaifo.yaml, set: {budget.env_steps: 200000}, seeds: [0]}
  - {recipe: ../fetchpush/difo.yaml, set: {budget.env_steps: 1000000}, seeds: [0, 1]}
  - {recipe: ../walker/difo.yaml, set: {budget.env_steps: 1000000}, seeds: [0, 1]}
  - {recipe: ../walker/gaifo.yaml, set: {budget.env_steps: 1000000}, seeds: [0]}
