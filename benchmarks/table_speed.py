"""Wall time of ``crane-mj table`` (issue 3: under 30 s on this machine).

Builds the whole table (4 variants x replica and reference, 3 s records) with
1 and 2 worker processes and prints the wall time of each job and of the table.
Run: python benchmarks/table_speed.py
"""

from __future__ import annotations

from crane_mj.paper import table


def main() -> None:
    for workers in (1, 2):
        t = table.build(workers=workers)
        jobs = ", ".join(f"{r.source}/{r.variant} {r.wall_time_s:.2f} s" for r in t.records)
        print(f"{workers} worker(s): table in {t.wall_time_s:.1f} s wall ({jobs})")


if __name__ == "__main__":
    main()
