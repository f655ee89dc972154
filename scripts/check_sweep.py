#!/usr/bin/env python3
"""Is a sweep folder complete? Compares the manifest's run list with the part files present.

    python3 scripts/check_sweep.py DIR [--table runs] [--list]

A run is finished exactly when its `runs` part file exists (broth writes
`robots` and `cycles` first, `runs` last, each atomically), at
DIR/runs/<key>=<value>/.../part-<run_id>.parquet with the partition of the
manifest's `extra.runs` entry. Prints how many runs are done and missing (and
the shards K/N they belong to, for `--shards N`), and part files that the
manifest does not list (left from another scenario or --set: a sweep folder
should hold one sweep). Exit status: 0 complete, 1 runs missing or unknown
files, 2 not a sweep folder. Standard library only, so it runs on a login node.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def expected_path(root: Path, table: str, run: dict) -> Path:
    p = root / table
    for k, v in run.get("partition", {}).items():  # manifest order = path order
        p = p / f"{k}={v}"
    return p / f"part-{run['run_id']}.parquet"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--table", default="runs", help="runs (default), robots or cycles")
    ap.add_argument("--shards", type=int, default=0, help="name the shards K/N of missing runs")
    ap.add_argument("--list", action="store_true", help="print every missing run")
    a = ap.parse_args()
    try:
        m = json.loads((a.dir / "manifest.json").read_text())
        runs = m["extra"]["runs"]
    except (OSError, KeyError, ValueError) as e:
        print(f"{a.dir}: not a sweep folder ({e})", file=sys.stderr)
        return 2
    expected = {expected_path(a.dir, a.table, r): r for r in runs}
    present = {
        p for p in (a.dir / a.table).rglob("*.parquet") if not p.name.startswith(".")
    }
    missing = [r for p, r in expected.items() if p not in present]
    unknown = sorted(present - expected.keys())
    print(
        f"{a.dir}: scenario {m.get('scenario_name')!r}, {len(runs)} runs in the manifest; "
        f"{len(runs) - len(missing)} {a.table} part files present, {len(missing)} missing, "
        f"{len(unknown)} not in the manifest"
    )
    if missing and a.shards:
        shards = sorted({r["index"] % a.shards for r in missing})
        print(f"missing runs fall in shards: {', '.join(f'{k}/{a.shards}' for k in shards)}")
    if a.list:
        for r in missing:
            print(f"missing: index {r['index']} seed {r['seed']} run {r['run_id']} {r['partition']}")
        for p in unknown:
            print(f"not in manifest: {p}")
    return 1 if missing or unknown else 0


if __name__ == "__main__":
    sys.exit(main())
