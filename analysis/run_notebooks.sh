#!/usr/bin/env bash
# Executes every analysis notebook headlessly on SMALL sweeps of the paper
# scenarios, so the notebooks are known to run. Exits non-zero if a sweep
# fails or any notebook cell raises.
#
#   pip install -r analysis/requirements.txt     # once (a venv is a good idea)
#   bash analysis/run_notebooks.sh               # ~1 minute on 2 cores
#
# Environment:
#   PYTHON   the Python with the requirements installed (default: python3)
#   OUT      where the small sweeps, executed notebooks and figures go
#            (default: target/analysis-smoke; it is wiped and rewritten)
#   SEEDS, DURATION, WARMUP, ROBOTS   the size of the small sweeps
#            (defaults 2, 60, 30, [10,20])
#   JOBS     worker threads for broth sweep (default: all cores)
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
JOBS="${JOBS:-$(nproc 2>/dev/null || echo 2)}"
start=$(date +%s)

if ! "$PYTHON" -c 'import polars, matplotlib, nbformat, nbclient, ipykernel' 2>/dev/null; then
  echo "error: $PYTHON lacks the analysis packages; run: $PYTHON -m pip install -r analysis/requirements.txt" >&2
  exit 2
fi

echo "== cargo build --release"
cargo build --release --quiet
BROTH="$ROOT/target/release/broth"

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
  "$BROTH" sweep "$scenario" --out "$OUT/sweeps/$stem" --jobs "$JOBS" --force \
    --set "seeds=$SEEDS" --set "duration=$DURATION" --set "warmup=$WARMUP" \
    ${extra[@]+"${extra[@]}"} 2>&1 | tail -n 1
done

echo "== executing notebooks"
export BROTH_SWEEPS="$OUT/sweeps" BROTH_FIGURE_DIR="$OUT/figures"
unset BROTH_SWEEP_DIR
"$PYTHON" - "$ROOT/analysis" "$OUT/notebooks" <<'EOF'
import sys, time
from pathlib import Path
import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

src, dst = Path(sys.argv[1]), Path(sys.argv[2])
failed = []
for path in sorted(src.glob("*.ipynb")):
    nb = nbformat.read(path, as_version=4)
    t = time.time()
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(src)}})
    try:
        client.execute()
        status = "ok"
    except CellExecutionError as e:
        status = "FAILED"
        failed.append(path.name)
        print(str(e)[-3000:], file=sys.stderr)
    nbformat.write(nb, dst / path.name)
    print(f"{path.name}: {status} in {time.time() - t:.1f} s -> {dst / path.name}")
if failed:
    print("failed:", ", ".join(failed), file=sys.stderr)
    sys.exit(1)
EOF

ls "$OUT/figures"
echo "== all notebooks ran in $(( $(date +%s) - start )) s; figures in $OUT/figures"
