#!/usr/bin/env bash
# The main job end to end on one task (default pushcube):
# demos -> operator -> PDDL -> every planner -> plan executed in ManiSkill -> the residual policy.
set -euo pipefail
TASK="${1:-pushcube}"
INV=.venv/bin/invman
OUT="runs/demo-$TASK"
mkdir -p "$OUT"
FOLDER=$($INV tasks --json | .venv/bin/python -c "import json, sys; print(next(t['path'] for t in json.load(sys.stdin)['tasks'] if t['name'] == '$TASK'))")
echo "== 1. forward demonstrations ($TASK, ManiSkill CPU)"
$INV demos --task "$TASK" -n 3 --seed 10000 --out "$OUT/demos.json"
echo "== 2. extracted operator"
$INV extract "$OUT/demos.json"
echo "== 3. inverse planning problem"
$INV emit --task "$TASK" --demos "$OUT/demos.json" --out "$OUT/pddl"
echo "== 4. planners"
$INV planners
for planner in bfs pyperplan up:fast-downward; do
  $INV plan "$OUT/pddl/domain.pddl" "$OUT/pddl/problem.pddl" --planner "$planner"
done
echo "== 5. plan then refine: the prefix, the +-2 cm handoff perturbation, the task's residual policy"
if [ -f "$FOLDER/policy.zip" ]; then
  $INV run --task "$TASK" --seed 123 --planner bfs --out "$OUT/run" --policy "$FOLDER/policy.zip"
else
  echo "(no $FOLDER/policy.zip: the prefix alone; train one with invman train --task $TASK)"
  $INV run --task "$TASK" --seed 123 --planner bfs --out "$OUT/run"
fi
if [ -f "$FOLDER/policy_reward_alone.zip" ]; then
  echo "== 5b. the same episode with SAC alone (the paper's method: no base controller); add --video F.mp4 to watch it"
  $INV run --task "$TASK" --seed 123 --planner bfs --policy "$FOLDER/policy_reward_alone.zip"
fi
echo "== 6. the same perturbed handoff restored by planning again (invman's symbolic closed loop)"
$INV eval --task "$TASK" --method replan --seeds 123:124
