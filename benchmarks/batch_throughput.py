"""Many runs as one: runs per second and simulation-steps per second against batch size, beside
``mujoco.batch.Batch.step`` alone on the same model with the same threads (the physics' own limit
on this machine), as a ratio measured in the same run (``formation_mj.throughput.batch_rows``;
``formation-mj bench`` puts the same table in its report).

    python benchmarks/batch_throughput.py [--sizes 1,8,64,256] [--threads 1]
"""

import argparse

from formation_mj import throughput


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=",".join(map(str, throughput.BATCH_SIZES)))
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    print("\n".join(throughput.batch_table(throughput.batch_rows(sizes, args.threads))))


if __name__ == "__main__":
    main()
