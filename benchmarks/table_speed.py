"""Wall time of ``crane-mj table`` with 1 and 2 worker processes (target: under 30 s).

Builds the whole table (4 variants x replica and reference, 3 s records) with
1 and 2 worker processes and prints the wall time of each job and of the table.
Run: python benchmarks/table_speed.py
"""

from __future__ import annotations

from crane_mj.paper import table


def main() -> None:
    """Print the table's wall time with 1 and 2 workers."""
    for workers in (1, 2):
        t = table.build(workers=workers)
        jobs = ", ".join(f"{r.source}/{r.variant} {r.wall_time_s:.2f} s" for r in t.runs)
        print(f"{workers} worker(s): table in {t.wall_time_s:.1f} s wall ({jobs})")


if __name__ == "__main__":
    main()
