"""The runner's process pool: its workers start with it, ready to run kernels, and end when their parent is
killed."""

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


TEARDOWN_SCRIPT = """
import sys
from tlac_core.simulation.runner import process_pool
WITNESS = '''
import json
class Witness:  # its __del__ runs when the interpreter tears the json module down
    def __del__(self, path=%r, open=open):
        with open(path, "w") as fh:
            fh.write("torn down")
json.tlac_witness = Witness()
'''
with process_pool(1) as ex:
    ex.submit(exec, WITNESS % sys.argv[1]).result()
print("shut down")
"""


def test_a_worker_ends_without_the_interpreters_teardown_at_the_pools_shutdown(tmp_path):
    """The teardown of a worker's modules (numba, llvmlite, numpy) took 0.25-0.5 s, and every
    command waits for it at the pool's shutdown: the worker's exit skips it. An object of the
    worker's whose finaliser would run in the teardown is the witness."""
    marker = tmp_path / "witness"
    out = subprocess.run([sys.executable, "-c", TEARDOWN_SCRIPT, str(marker)], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip() == "shut down"
    assert not marker.exists()


def _registries_loaded() -> bool:
    # numba imports its array-math lowering (and, through its BLAS check, scipy.linalg) when it
    # initialises its registries at the first load of a compiled kernel
    return "numba.np.arraymath" in sys.modules and "scipy.linalg" in sys.modules


def test_a_worker_has_loaded_numbas_registries_before_its_first_task():
    from tlac_core.simulation.runner import process_pool

    with process_pool(1) as ex:
        assert ex.submit(_registries_loaded).result(timeout=120)
