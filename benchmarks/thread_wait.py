"""SAC-sized updates per second at 1 and 2 torch threads, with OpenMP threads spinning or not.

    python benchmarks/thread_wait.py [--rounds 3] [--updates 300] [--busy 1]

Each measurement is a fresh Python process, because OpenMP reads OMP_WAIT_POLICY and
GOMP_SPINCOUNT (how long a waiting thread spins before it sleeps) once, when torch loads it.
One update: forward, backward and an Adam step of a 256x256 MLP (SAC's critic size) on a batch
of 256. The settings take turns, round by round, so load from other processes falls on all of
them alike. Printed: updates/s per round and the median, with the load average.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

WAIT_VARIABLES = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")
SETTINGS: dict[str, tuple[int, dict[str, str]]] = {  # name: (threads, OpenMP wait variables)
    "1 thread": (1, {}),
    "2 threads": (2, {}),
    "2 threads, OMP_WAIT_POLICY=PASSIVE": (2, {"OMP_WAIT_POLICY": "PASSIVE"}),
    "2 threads, GOMP_SPINCOUNT=10000": (2, {"GOMP_SPINCOUNT": "10000"}),
    "2 threads, GOMP_SPINCOUNT=1000": (2, {"GOMP_SPINCOUNT": "1000"}),
}

# Run in the child: prints one number, updates per second.
CHILD = """
import sys, time, torch
threads, updates = int(sys.argv[1]), int(sys.argv[2])
torch.set_num_threads(threads)
torch.manual_seed(0)
net = torch.nn.Sequential(
    torch.nn.Linear(30, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU(),
    torch.nn.Linear(256, 1),
)
optimizer = torch.optim.Adam(net.parameters())
batch = torch.randn(256, 30)
def update():
    optimizer.zero_grad()
    net(batch).pow(2).mean().backward()
    optimizer.step()
for _ in range(50):  # warm-up: thread pool, allocator
    update()
start = time.perf_counter()
for _ in range(updates):
    update()
print(updates / (time.perf_counter() - start))
"""


def measure(threads: int, wait: dict[str, str], updates: int) -> float:
    env = {k: v for k, v in os.environ.items() if k not in WAIT_VARIABLES} | wait
    command = [sys.executable, "-c", CHILD, str(threads), str(updates)]
    done = subprocess.run(command, env=env, capture_output=True, check=True, text=True)
    return float(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--updates", type=int, default=300, help="timed updates per measurement")
    parser.add_argument(
        "--busy",
        type=int,
        default=0,
        help="also run this many busy-looping processes, as another run on the machine would",
    )
    args = parser.parse_args()
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.busy)]
    try:
        print(f"load average at start: {os.getloadavg()[0]:.2f}; {args.busy} busy processes")
        rates: dict[str, list[float]] = {name: [] for name in SETTINGS}
        for _ in range(args.rounds):
            for name, (threads, wait) in SETTINGS.items():
                rates[name].append(measure(threads, wait, args.updates))
        print(f"load average at end: {os.getloadavg()[0]:.2f}")
    finally:
        for process in busy:
            process.kill()
    for name, values in rates.items():
        each = ", ".join(f"{v:.0f}" for v in values)
        print(f"{name:34s} median {statistics.median(values):6.0f} updates/s  ({each})")


if __name__ == "__main__":
    main()
