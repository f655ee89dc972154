#!/usr/bin/env bash
# Renders the validation suite at full size: runs every sweep it needs at the
# sizes of its scenario file, then executes analysis/validation.ipynb so that
# the figures and the targets table land in docs/validation/ (the pictures
# docs/validation.md embeds).
#
#   bash analysis/render_validation.sh                   # the full run: about 4,050 runs of 600 s
#   SEEDS=2 DURATION=60 bash analysis/render_validation.sh   # a quick test of the script
#
# The sweeps (each scenario's own seeds unless SEEDS is set):
#   scenarios/validation/original-by-robots.toml   --series 10   4 sizes x 10 seeds
#   scenarios/validation/paper-protocol.toml                     3 sizes x 20 seeds
#   scenarios/validation/best-evade-mixes.toml     --series 10   7 mixes x 15 seeds
#   scenarios/paper/fig6-*.toml  Figure 6                        60 seeds per point
#   scenarios/paper/fig7-*.toml, fig9-*.toml  Figures 7 and 9   --series 10   60 seeds per point
#   (the series give the whole runs' letters of Figures 7 and 9, measured over [570, 600] s,
#   and the last 30 s of best-evade-mixes, measured over [0, 600] s)
#
# Environment:
#   BROTH     the broth binary (default: target/release/broth, built if missing)
#   PYTHON    the Python with analysis/requirements.txt installed (default: python3)
#   OUT       the sweep folder (default: target/validation-sweeps, or
#             target/validation-sweeps-test when DURATION is set). A rerun
#             skips finished runs (broth sweep resumes) unless the broth
#             binary changed since (then it starts over); FORCE=1 starts over
#             anyway (do that if an earlier sweep into OUT ran without --series).
#   SEEDS     seeds per point for every sweep (default: each scenario's `seeds`)
#   DURATION  run length in s, for tests only: warm-ups become 0 (original-by-robots,
#             best-evade-mixes) and DURATION - 30 (the others), and the notebook
#             marks the comparisons with the original n/a
#   JOBS      worker threads for broth sweep (default: all cores)
#   FIGURES   where the figures and validation_targets.csv go (default: docs/validation)
#   ALLOW_NO_SERIES=1   go on with a broth that has no --series flag (figure (ii),
#             the decay target, the last 30 s of section (vii) and the whole runs of
#             Figures 7 and 9 are then skipped); by default that is an error
#
# The executed notebook, with its outputs, is written to $OUT/validation.ipynb;
# analysis/validation.ipynb itself is not modified.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
PYTHON="${PYTHON:-python3}"
if [ -n "${DURATION:-}" ]; then
  OUT="${OUT:-$ROOT/target/validation-sweeps-test}"
else
  OUT="${OUT:-$ROOT/target/validation-sweeps}"
fi
FIGURES="${FIGURES:-$ROOT/docs/validation}"
JOBS="${JOBS:-$(nproc 2>/dev/null || echo 2)}"
start=$(date +%s)

if ! "$PYTHON" -c 'import polars, matplotlib, nbformat, nbclient, ipykernel' 2>/dev/null; then
  echo "error: $PYTHON lacks the analysis packages; run: $PYTHON -m pip install -r analysis/requirements.txt" >&2
  exit 2
fi

if [ -z "${BROTH:-}" ]; then
  BROTH="$ROOT/target/release/broth"
  if [ ! -x "$BROTH" ]; then
    echo "== cargo build --release"
    cargo build --release --quiet
  fi
fi

series=(--series 10)
unset BROTH_VALIDATION_NO_SERIES
sweep_help="$("$BROTH" sweep --help 2>&1 || true)"  # not piped into grep -q: with pipefail, SIGPIPE would read as "no"
if ! grep -q -- '--series' <<<"$sweep_help"; then
  if [ "${ALLOW_NO_SERIES:-0}" = 1 ]; then
    echo "note: $BROTH sweep has no --series flag: figure (ii), the decay target, the last 30 s of (vii) and the whole runs of Figures 7 and 9 will be skipped"
    series=()
    export BROTH_VALIDATION_NO_SERIES=1
  else
    echo "error: $BROTH sweep has no --series flag, which figure (ii) needs; use a newer broth (or ALLOW_NO_SERIES=1)" >&2
    exit 2
  fi
fi

binsum="$(sha256sum "$BROTH" | cut -d' ' -f1)"

# sweep SCENARIO WARMUP_IF_SHORT [broth sweep flags...]
sweep() {
  local scenario="$1" warmup="$2"
  shift 2
  local stem dir
  stem="$(basename "$scenario" .toml)"
  dir="$OUT/$stem"
  local set=()
  [ -n "${SEEDS:-}" ] && set+=(--set "seeds=$SEEDS")
  [ -n "${DURATION:-}" ] && set+=(--set "duration=$DURATION" --set "warmup=$warmup")
  # Run ids hash the scenario and seed, not the program: the finished runs
  # of another broth would be skipped, so a changed binary starts over.
  local stamp="$OUT/.broth-sha256/$stem"
  if [ "${FORCE:-0}" = 1 ]; then
    rm -rf "$dir"
  elif [ -d "$dir" ] && [ "$(cat "$stamp" 2>/dev/null)" != "$binsum" ]; then
    echo "note: $dir was not made by this broth binary (or has no stamp): starting it over"
    rm -rf "$dir"
  fi
  echo "$binsum" > "$stamp"
  echo "== $stem -> $dir"
  "$BROTH" sweep "$scenario" --out "$dir" --jobs "$JOBS" ${set[@]+"${set[@]}"} "$@"  # progress lines on stderr
}

short_warmup() {  # the warm-up of a DURATION test run measured over its last 30 s
  awk -v d="${DURATION:-600}" 'BEGIN { w = d - 30; if (w < 0) w = 0; print w }'
}

mkdir -p "$OUT/.broth-sha256" "$FIGURES"
sweep scenarios/validation/original-by-robots.toml 0 ${series[@]+"${series[@]}"}
sweep scenarios/validation/paper-protocol.toml "$(short_warmup)"
sweep scenarios/validation/best-evade-mixes.toml 0 ${series[@]+"${series[@]}"}
for scenario in scenarios/paper/*.toml; do
  case "$(basename "$scenario")" in
    fig7-*|fig9-*) sweep "$scenario" "$(short_warmup)" ${series[@]+"${series[@]}"} ;;  # whole runs from the bins
    *) sweep "$scenario" "$(short_warmup)" ;;
  esac
done
swept=$(date +%s)

echo "== executing analysis/validation.ipynb (figures into $FIGURES)"
export BROTH_SWEEPS="$OUT" BROTH_FIGURE_DIR="$FIGURES"
unset BROTH_SWEEP_DIR
"$PYTHON" "$ROOT/analysis/execute_notebooks.py" --timeout 1800 "$OUT" "$ROOT/analysis" "$ROOT/analysis/validation.ipynb" \
  || { echo "validation.ipynb failed; the executed copy is $OUT/validation.ipynb" >&2; exit 1; }

echo "== targets ($FIGURES/validation_targets.csv)"
"$PYTHON" - "$FIGURES/validation_targets.csv" <<'EOF'
import sys
import polars as pl
t = pl.read_csv(sys.argv[1])
with pl.Config(tbl_rows=100, tbl_cols=20, fmt_str_lengths=60, tbl_hide_dataframe_shape=True):
    print(t.select("target", "case", "value", "compared_with", "ratio", "status"))
EOF
ls "$FIGURES"
end=$(date +%s)
echo "== rendered in $((end - start)) s (sweeps $((swept - start)) s); figures in $FIGURES, executed notebook $OUT/validation.ipynb"
