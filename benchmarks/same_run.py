"""Whether two runs of one recipe and seed are the same run: their logged rows (``metrics.jsonl``)
and evaluations (``eval.csv``) compared over the steps both reached, every column but the
wall-clock ones. A seed fixes everything on one kind of CPU; this shows it across machines (issue
43: a run trained again on a replaced machine against its committed copy). A run resumed from a
resume point restarts its envs' episodes there, so its rows after that point are another sample
of its seed, not the uninterrupted run's (README, Resume): the first row that differs says where.

    python benchmarks/same_run.py docs/results/microwave/<recipe>/<run> $DIFO_RUNS/<recipe>/<run>
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from difo_cli.runfiles.layout import PROGRESS_COLUMNS, RunFiles, untimed


def compare(a: list[dict[str, Any]], b: list[dict[str, Any]], what: str) -> bool:
    """Print how many shared rows agree, and the first that does not; True when all do."""
    one, two = untimed(a), untimed(b)
    shared = min(len(one), len(two))
    for i in range(shared):
        if one[i] != two[i]:
            first, second = json.loads(one[i]), json.loads(two[i])
            keys = sorted(k for k in first.keys() | second.keys() if first.get(k) != second.get(k))
            at = next((f" ({k} {first[k]:,})" for k in PROGRESS_COLUMNS if k in first), "")
            print(f"{what}: rows 1-{i} identical but their wall-clock columns; row {i + 1}{at} of "
                  f"{shared} shared differs first, in {', '.join(keys[:5])}")
            return False
    print(f"{what}: all {shared} shared rows identical but their wall-clock columns "
          f"({len(one)} and {len(two)} rows)")
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first", type=Path)
    parser.add_argument("second", type=Path)
    args = parser.parse_args()
    a, b = RunFiles(args.first), RunFiles(args.second)
    for key in ("task", "name"):
        if a.recipe_data().get(key) != b.recipe_data().get(key):
            raise SystemExit(f"{args.second}: another {key} than {args.first}'s; give two runs of one recipe")
    if a.meta().get("seed") != b.meta().get("seed"):
        raise SystemExit(f"{args.second}: another seed than {args.first}'s")
    same = compare(a.metrics(), b.metrics(), "metrics.jsonl") & compare(a.evals(), b.evals(), "eval.csv")
    print("the same run" if same else "not the same run")


if __name__ == "__main__":
    main()
