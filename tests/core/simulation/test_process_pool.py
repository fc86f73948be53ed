"""The runner's process pool: its workers start with it, and end when their parent is killed."""

import subprocess
import sys
import time

import psutil

SCRIPT = """
import os, sys
from pathlib import Path
from tlac_core.simulation.runner import process_pool
ex = process_pool(2)
ex.submit(int).result()
Path(sys.argv[1]).write_text(" ".join(str(p) for p in ex._processes))
os._exit(0)  # killed: no shutdown of the pool (one worker may still be starting)
"""


def test_the_workers_start_with_the_pool_and_end_when_the_parent_is_killed(tmp_path):
    # (no pipes: a surviving worker would hold them open)
    subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "pids")], stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=120, check=True)
    pids = [int(p) for p in (tmp_path / "pids").read_text().split()]
    assert len(pids) == 2  # both started, though one task was submitted
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and any(psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"
                                              for p in pids):
        time.sleep(0.2)
    alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"]
    for p in alive:
        psutil.Process(p).kill()
    assert alive == []
