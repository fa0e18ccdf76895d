"""The cost of a `Simulation.step(1)` call from Python against the Rust step it runs.

Dense default (the paper's fixed axon), from t = 1.5 s: 1,000 steps as 1,000 calls of
`step(1)` and as one call of `step(1000)`, on two simulations in the same state, interleaved,
over several rounds. Prints per-step times and the per-call overhead, min/median/max.

    python python/benches/step_overhead.py [--rounds 5] [--steps 1000]
"""

import argparse
import statistics
import time

import axonjam


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args()
    cfg = axonjam.Config().set("run.t_max_s", 30)
    one, many, over = [], [], []
    for _ in range(args.rounds):
        a, b = axonjam.Simulation(cfg), axonjam.Simulation(cfg)
        a.step(1500)
        b.step(1500)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            a.step(1)
        t1 = time.perf_counter()
        b.step(args.steps)
        t2 = time.perf_counter()
        assert (a.positions == b.positions).all(), "the two ways must give the same state"
        one.append((t1 - t0) / args.steps * 1e6)
        many.append((t2 - t1) / args.steps * 1e6)
        over.append(one[-1] - many[-1])

    def mmm(xs):
        return f"{min(xs):.2f} / {statistics.median(xs):.2f} / {max(xs):.2f}"

    print(f"{args.rounds} rounds of {args.steps} steps, {a.n_beads} beads; min / median / max")
    print(f"step(1) per call       {mmm(one)} µs")
    print(f"step({args.steps}) per step   {mmm(many)} µs")
    print(f"overhead per call      {mmm(over)} µs")
    ratios = [o / m for o, m in zip(one, many)]
    print(f"step(1) / Rust step    {mmm(ratios)}")


if __name__ == "__main__":
    main()
