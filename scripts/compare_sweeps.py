#!/usr/bin/env python3
"""Do two sweep folders hold the same results? (e.g. one run as shards, one run whole)

    python3 scripts/compare_sweeps.py DIR_A DIR_B

For each table (runs, robots, cycles) compares the sets of part files
(paths relative to the folder), their bytes, and the whole tables read with
polars (partition columns from the paths). Exit status 0 when everything is
equal, 1 otherwise. Needs polars (analysis/requirements.txt).
"""

import sys
from pathlib import Path

import polars as pl


def parts(root: Path, table: str) -> set[Path]:
    return {
        p.relative_to(root)
        for p in (root / table).rglob("*.parquet")
        if not p.name.startswith(".")
    }


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    ok = True
    for table in ("runs", "robots", "cycles"):
        pa, pb = parts(a, table), parts(b, table)
        if not pa and not pb:
            continue
        common = pa & pb
        same_bytes = sum((a / p).read_bytes() == (b / p).read_bytes() for p in common)
        equal = False
        if pa == pb:
            glob = f"{table}/**/*.parquet"
            ta = pl.scan_parquet(str(a / glob), hive_partitioning=True).collect()
            tb = pl.scan_parquet(str(b / glob), hive_partitioning=True).collect()
            keys = ["run_id"] + [c for c in ("robot", "start") if c in ta.columns]
            equal = ta.schema == tb.schema and ta.sort(keys).equals(tb.sort(keys))
        ok &= pa == pb and same_bytes == len(common) and equal
        print(
            f"{table}: {len(pa)} vs {len(pb)} part files, same set: {pa == pb}, "
            f"byte-identical: {same_bytes}/{len(common)}, tables equal: {equal}"
        )
    print("same results" if ok else "DIFFERENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
