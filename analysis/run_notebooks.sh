#!/usr/bin/env bash
# Executes every analysis notebook headlessly on SMALL sweeps of the paper
# scenarios and of the validation scenarios, so the notebooks are known to
# run. Exits non-zero if a sweep fails or any notebook cell raises.
#
#   pip install -r analysis/requirements.txt     # once (a venv is a good idea)
#   bash analysis/run_notebooks.sh               # ~30 s on 2 cores, plus a release build if needed
#
# The validation sweeps (scenarios/validation/, for validation.ipynb) keep
# their protocol, 600 s runs measured from 0 or 570 s, because the original's
# measurements they are compared with are for that; only their seeds shrink.
# original-by-robots, best-evade-mixes and the paper's fig7-* and fig9-*
# scenarios are swept with --series 10 when the binary has that flag; when it
# has not, BROTH_VALIDATION_NO_SERIES=1 tells the notebook to skip what needs
# the series table (with a note).
#
# Environment:
#   PYTHON   the Python with the requirements installed (default: python3)
#   OUT      where the small sweeps, executed notebooks and figures go
#            (default: target/analysis-smoke; it is wiped and rewritten)
#   SEEDS, DURATION, WARMUP, ROBOTS   the size of the small sweeps
#            (defaults 2, 60, 30, [10,20])
#   VALIDATION_SEEDS   seeds of the validation sweeps (default: SEEDS)
#   JOBS     worker threads for broth sweep (default: all cores)
#   NOTEBOOKS  the folder of notebooks to execute (default: analysis/)
#   BROTH    the broth binary to use (default: build and use target/release/broth)
#   BROTH_REQUIRE_PYTHON_PACKAGE=1   fail instead of skipping python_api.ipynb
#            when $PYTHON lacks the package (pip install './python[env]')
#
# The committed notebooks are not modified: executed copies, with their
# outputs, are written to $OUT/notebooks/ and the figures to $OUT/figures/.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
PYTHON="${PYTHON:-python3}"
OUT="${OUT:-$ROOT/target/analysis-smoke}"
SEEDS="${SEEDS:-2}"
DURATION="${DURATION:-60}"
WARMUP="${WARMUP:-30}"
ROBOTS="${ROBOTS:-[10,20]}"
VALIDATION_SEEDS="${VALIDATION_SEEDS:-$SEEDS}"
JOBS="${JOBS:-$(nproc 2>/dev/null || echo 2)}"
start=$(date +%s)

if ! "$PYTHON" -c 'import polars, matplotlib, nbformat, nbclient, ipykernel' 2>/dev/null; then
  echo "error: $PYTHON lacks the analysis packages; run: $PYTHON -m pip install -r analysis/requirements.txt" >&2
  exit 2
fi

if [ -z "${BROTH:-}" ]; then
  echo "== cargo build --release"
  cargo build --release --quiet
  BROTH="$ROOT/target/release/broth"
fi
built=$(date +%s)

series=(--series 10)
unset BROTH_VALIDATION_NO_SERIES
sweep_help="$("$BROTH" sweep --help 2>&1 || true)"  # not piped into grep -q: with pipefail, SIGPIPE would read as "no"
if ! grep -q -- '--series' <<<"$sweep_help"; then
  echo "note: $BROTH sweep has no --series flag: validation.ipynb will skip what needs the series"
  series=()
  export BROTH_VALIDATION_NO_SERIES=1
fi

echo "== small sweeps into $OUT/sweeps (seeds=$SEEDS duration=$DURATION warmup=$WARMUP)"
rm -rf "$OUT"
mkdir -p "$OUT/sweeps" "$OUT/notebooks" "$OUT/figures"
for scenario in scenarios/paper/*.toml; do
  stem="$(basename "$scenario" .toml)"
  extra=()
  # Figure 6 crosses world.robots too: fewer group sizes for the smoke run.
  if grep -q '^"world.robots"' "$scenario"; then
    extra=(--set "sweep.\"world.robots\"=$ROBOTS")
  fi
  # Figures 7 and 9: the validation notebook sums the bins for the whole runs.
  case "$stem" in
    fig7-*|fig9-*) extra+=(${series[@]+"${series[@]}"}) ;;
  esac
  "$BROTH" sweep "$scenario" --out "$OUT/sweeps/$stem" --jobs "$JOBS" --force \
    --set "seeds=$SEEDS" --set "duration=$DURATION" --set "warmup=$WARMUP" \
    ${extra[@]+"${extra[@]}"} 2>&1 | tail -n 1
done
echo "== validation sweeps into $OUT/sweeps (seeds=$VALIDATION_SEEDS, each scenario's duration and warmup)"
for scenario in scenarios/validation/*.toml; do
  stem="$(basename "$scenario" .toml)"
  extra=()
  case "$stem" in
    original-by-robots|best-evade-mixes) extra=(${series[@]+"${series[@]}"}) ;;
  esac
  "$BROTH" sweep "$scenario" --out "$OUT/sweeps/$stem" --jobs "$JOBS" --force \
    --set "seeds=$VALIDATION_SEEDS" ${extra[@]+"${extra[@]}"} 2>&1 | tail -n 1
done

swept=$(date +%s)
echo "== executing notebooks"
export BROTH_SWEEPS="$OUT/sweeps" BROTH_FIGURE_DIR="$OUT/figures"
unset BROTH_SWEEP_DIR
shopt -s nullglob
notebooks=("${NOTEBOOKS:-$ROOT/analysis}"/*.ipynb)
if [ ${#notebooks[@]} -eq 0 ]; then
  echo "no notebooks in ${NOTEBOOKS:-$ROOT/analysis}" >&2
  exit 1
fi
# python_api.ipynb drives broth from Python: it needs the package.
export BROTH_PY_SEEDS="$SEEDS" BROTH_PY_DURATION="$DURATION"
if ! "$PYTHON" -c 'import broth.env' 2>/dev/null; then
  if [ "${BROTH_REQUIRE_PYTHON_PACKAGE:-0}" = 1 ]; then
    echo "error: $PYTHON lacks the Python package; run: $PYTHON -m pip install './python[env]'" >&2
    exit 2
  fi
  echo "SKIPPED python_api.ipynb: $PYTHON lacks the Python package (pip install './python[env]'); set BROTH_REQUIRE_PYTHON_PACKAGE=1 to fail instead"
  kept=()
  for nb in "${notebooks[@]}"; do
    [ "$(basename "$nb")" = python_api.ipynb ] || kept+=("$nb")
  done
  notebooks=("${kept[@]}")
fi
"$PYTHON" "$ROOT/analysis/execute_notebooks.py" "$OUT/notebooks" "$ROOT/analysis" "${notebooks[@]}"

ls "$OUT/figures"
end=$(date +%s)
echo "== all notebooks ran: $((end - start)) s (build $((built - start)) s, sweeps $((swept - built)) s, notebooks $((end - swept)) s); figures in $OUT/figures"
