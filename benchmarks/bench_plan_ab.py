"""Planning CPU of two source trees, with the jerk limits and without, interleaved (issue 16's floor).

    .venv/bin/python benchmarks/bench_plan_ab.py BASE_TREE NEW_TREE [--rounds 6]

Each tree (a folder holding an ``orthoglide_cam`` package) runs in a worker process of its own,
warmed up once; the workers then take turns, round after round (the order reversed every other
round), each planning the 14 programs of ``bench_jerk.programs(False)`` with ``--planner
optimal``, with the jerk limits and without: the planning CPU of table 4 of ``bench_jerk.py``
(its :class:`~bench_jerk.PlannerClock`), summed over the programs. Taking turns this closely
leaves both trees the same share of whatever else runs on the machine; the figures are the best
of the rounds, and the ratio is table 4's "all of them" ratio (plan jerk / free).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def worker() -> None:
    """Reads "j" or "f" lines; answers each with the planning CPU [s] of the programs."""
    sys.path.insert(0, str(HERE))
    import bench_jerk as bj

    import orthoglide_cam as oc
    from orthoglide_cam.errors import InputError

    progs = []
    for _, path, kw in bj.programs(False):
        try:
            progs.append(oc.read(path, **kw))
        except InputError:
            pass

    def run(jerk: bool) -> float:
        total = 0.0
        for prog in progs:
            try:
                r = bj.measure(prog, "optimal", jerk)
            except InputError:
                continue
            total += r.get("plan_cpu_s", 0.0)
        return total

    run(True), run(False)  # (warm: kernels loaded, caches filled)
    print(oc.__file__, flush=True)
    for line in sys.stdin:
        print(run(line.strip() == "j"), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trees", nargs=2, help="the two folders holding an orthoglide_cam package")
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()
    trees = [str(Path(t).resolve()) for t in args.trees]
    procs = [subprocess.Popen([sys.executable, __file__, "--worker"], env=dict(os.environ, PYTHONPATH=t),
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for t in trees]
    for t, p in zip(trees, procs):
        print(f"{t}: {p.stdout.readline().strip()}")
    times: dict = {(i, m): [] for i in range(2) for m in "jf"}
    for r in range(args.rounds):
        for mode in "jf":
            for i in ((0, 1) if r % 2 == 0 else (1, 0)):
                procs[i].stdin.write(mode + "\n")
                procs[i].stdin.flush()
                times[(i, mode)].append(float(procs[i].stdout.readline()))
    for p in procs:
        p.stdin.close()
        p.wait()
    print(f"{'tree':<40} {'plan jerk':>9} {'free':>7} {'ratio':>6}   (best of {args.rounds} rounds, CPU s)")
    for i, t in enumerate(trees):
        j, f = min(times[(i, "j")]), min(times[(i, "f")])
        print(f"{t[-40:]:<40} {j:>9.3f} {f:>7.3f} {j / f:>6.3f}   jerk runs: {' '.join(f'{x:.2f}' for x in times[(i, 'j')])}"
              f"; free runs: {' '.join(f'{x:.2f}' for x in times[(i, 'f')])}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--worker"]:
        worker()
    else:
        main()
