#!/usr/bin/env bash
# The main job end to end: demos -> operator -> PDDL -> every planner -> plan executed in ManiSkill.
set -euo pipefail
INV=.venv/bin/invman
OUT=runs/demo
mkdir -p "$OUT"
echo "== 1. forward demonstrations (ManiSkill PushCube-v1, CPU)"
$INV demos --task pushcube -n 3 --seed 10000 --out "$OUT/demos.json"
echo "== 2. extracted operator"
$INV extract "$OUT/demos.json" --skill push
echo "== 3. inverse planning problem"
$INV emit --task pushcube --demos "$OUT/demos.json" --out "$OUT/pddl"
echo "== 4. planners"
$INV planners
for planner in bfs pyperplan up:fast-downward; do
  $INV plan "$OUT/pddl/domain.pddl" "$OUT/pddl/problem.pddl" --planner "$planner"
done
echo "== 5. plan then refine: the prefix, the +-2 cm handoff perturbation, the shipped residual policy"
if [ -f domains/pushcube/policy.zip ]; then
  $INV run --task pushcube --seed 123 --planner bfs --out "$OUT/run" --policy domains/pushcube/policy.zip
else
  $INV run --task pushcube --seed 123 --planner bfs --out "$OUT/run"
fi
echo "== 6. the same perturbed handoff restored by planning again (invman's symbolic closed loop)"
$INV eval --task pushcube --method replan --seeds 123:124
