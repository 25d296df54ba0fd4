"""The Python package's benchmark figures (issue targets; not a test: timings vary
with the machine). Run in a venv with the wheel installed:

    python crates/python/bench.py [--sweep-points 10000]

prints: plan_many of 1 000 reference plans on 1 and 2 threads (and the ratio),
the Python overhead per plan (call and conversion of a 1 ms-sampled result, against
the plan's own time), and a sweep of the reference task's script.
"""

import argparse
import time
from pathlib import Path

import cotopp

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "paper1989.rhai"


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plans", type=int, default=1000)
    ap.add_argument("--sweep-points", type=int, default=10000)
    args = ap.parse_args()
    task = cotopp.reference()
    tasks = [task] * args.plans
    one = best(lambda: cotopp.plan_many(tasks, threads=1))
    two = best(lambda: cotopp.plan_many(tasks, threads=2))
    print(f"plan_many of {args.plans} reference plans: 1 thread {one:.3f} s, 2 threads {two:.3f} s, "
          f"speed-up {one / two:.2f}x")

    n = 200
    plans = [cotopp.plan(task) for _ in range(n)]
    native = min(p.timing["total"] for p in plans)
    call = best(lambda: [cotopp.plan(task) for _ in range(n)]) / n
    sampled = best(lambda: [cotopp.plan(task).sample() for _ in range(n)]) / n
    print(f"one plan: {native * 1e3:.3f} ms in the planner; cotopp.plan {call * 1e3:.3f} ms "
          f"(+{(call - native) / native * 100:.1f} %); plan + sample() at 1 ms {sampled * 1e3:.3f} ms "
          f"(+{(sampled - native) / native * 100:.1f} %)")

    side = max(1, int(round(args.sweep_points ** 0.5)))
    axes = {"mass": [0.5 + 2.5 * k / side for k in range(side)],
            "base_y": [0.9 + 0.1 * k / side for k in range(args.sweep_points // side)]}
    t0 = time.perf_counter()
    rows = cotopp.sweep(SCRIPT, axes=axes)
    dt = time.perf_counter() - t0
    failed = sum(r["error"] is not None for r in rows)
    print(f"sweep of {len(rows)} points of {SCRIPT.name} (mass × base_y): {dt:.1f} s "
          f"({dt / len(rows) * 1e3:.2f} ms a point on all cores; {failed} failed)")


if __name__ == "__main__":
    main()
