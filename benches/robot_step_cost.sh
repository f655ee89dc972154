#!/usr/bin/env bash
# Steady-state cost of one robot-step at 200 and at 10,000 robots (one thread
# unless THREADS is set; density of the default world: world.scale = robots/20),
# as the difference between two run lengths, which removes building the world
# and the first seconds in which every robot is being assigned. Each length
# is run REPS times (default 3) and the least user CPU time is taken: on a
# shared virtual machine the spread between equal runs reaches 30 %.
#
#   bash benches/robot_step_cost.sh [BROTH]      # default BROTH: target/release/broth
set -euo pipefail
BROTH="${1:-target/release/broth}"
REPS="${REPS:-3}"
THREADS="${THREADS:-1}"
least() { # robots scale duration -> least user CPU seconds over REPS runs
  local best=""
  for _ in $(seq "$REPS"); do
    local u
    u=$( { /usr/bin/time -f "%U" "$BROTH" run --set "world.robots=$1" --set "world.scale=$2" \
           --set "duration=$3" --threads "$THREADS" --json >/dev/null; } 2>&1 | tail -1)
    if [ -z "$best" ] || awk "BEGIN{exit !($u < $best)}"; then best=$u; fi
  done
  echo "$best"
}
a1=$(least 200 10 20); a2=$(least 200 10 200)
c1=$(least 10000 500 10); c2=$(least 10000 500 30)
awk -v a1="$a1" -v a2="$a2" -v c1="$c1" -v c2="$c2" 'BEGIN {
  a = (a2 - a1) / (18000 * 200) * 1e6; c = (c2 - c1) / (2000 * 10000) * 1e6
  printf "200 robots: %.3f us per robot-step (user %s s for 20 s, %s s for 200 s)\n", a, a1, a2
  printf "10,000 robots: %.3f us per robot-step (user %s s for 10 s, %s s for 30 s)\n", c, c1, c2
  printf "ratio 10,000 / 200: %.2f\n", c / a }'
