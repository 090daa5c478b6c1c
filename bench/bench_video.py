"""What a captioned episode video costs: ``invman run --video`` on one seed, its frames and seconds.

    python bench/bench_video.py --task pushcube --seed 0 [--policy domains/pushcube/policy.zip]

Prints the episode's simulated seconds (frames at 20 Hz), the wall time of the whole run with the
video, and the seconds of wall time per simulated second: a 10-second episode takes ten times that.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from invman.api import load_task, run_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy")
    parser.add_argument("--keep", help="keep the video here")
    args = parser.parse_args()
    task = load_task(args.task)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.keep or Path(tmp) / "episode.mp4")
        started = time.monotonic()
        run_episode(task, args.seed, policy=args.policy, video=path)
        wall = time.monotonic() - started
        import imageio.v3 as iio

        frames = sum(1 for _ in iio.imiter(path))
        size = path.stat().st_size
    simulated = frames / 20
    print(f"{args.task} seed {args.seed}: {frames} frames = {simulated:.1f} s simulated, {size / 1e6:.1f} MB")
    print(f"  wall {wall:.1f} s with the video: {wall / simulated:.2f} s per simulated second")
    print(f"  a 10-second episode: ~{10 * wall / simulated:.0f} s")


if __name__ == "__main__":
    main()
