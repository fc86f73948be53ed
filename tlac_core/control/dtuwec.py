"""The real DTU Wind Energy Controller (DTUWEC) as an engine stage: the oracle for the baseline.

The optional extra ``dtuwec`` installs DTU's Linux build (``dtu_we_controller.so``, BasicDTUController
0.5, built 2021-10-01 with Intel Fortran 2021) from the ``h2lib-tests`` wheel, with the DTU 10 MW
htc file whose ``type2_dll`` init blocks hold its constants, and the Intel runtime from the
``intel-fortran-rt`` / ``mkl`` wheels in the environment's ``lib/``. The library keeps its state in
Fortran module variables, so every case gets its own copy: the ``.so`` is copied into a private
directory next to a ``lib`` link to the runtime (the build's RPATH ``$ORIGIN/lib`` then finds it;
no ``LD_LIBRARY_PATH``), loaded with ctypes, and initialised with ``init_regulation_advanced``.

Chain, as in the HAWC2 model (``DTU_10MW_RWT.htc``): DTUWEC -> ``generator_servo`` -> shaft. The
DTUWEC's torque reference is the *electrical-side* torque Q_ref; the servo applies
Q_shaft = min(Q_ref / eta, Q_pull-out) to the low-speed shaft and reports P_e = Q_shaft Omega eta
(read from ``generator_servo.so`` itself in tests/core/control/test_dtuwec_servo.py). So the optimal
law K Omega^2 with the DTUWEC's K = 13.0131e6 N m s^2 means K / eta at the shaft. The servo's
20 Hz second-order torque filter is not applied: the plant's generator lag stands for it.

Inputs per case (``update_regulation`` array 1): time, rotor speed, the pitch (three blades,
collective), the hub wind speed, the electrical power, grid flag 0, tower-top acceleration (0
lateral; fore-aft by differencing ``tower_top_velocity``). Outputs: ``pitch_reference`` [rad] and
``generator_torque_reference`` [N m, low-speed shaft]. This build has no external power-reference
input: power set-points (derating, TLAC) need the baseline controller.

Start: our runs begin at the steady operating point, the DTUWEC at zero torque and pitch. Before the
first step each copy is run ``warmup`` seconds of its own clock against frozen plant signals, with
the measured speed nudged by the gap between its pitch demand and the initial pitch, so its
integrators settle where they hold the initial point (what a HAWC2 run reaches after its start-up
transient). Only ``reset`` changes the working directory (the library reads ``./control/wpdata.100``
at initialisation; under a lock, restored at once) and silences its banner on file descriptor 1.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import sys
import tempfile
import threading
import weakref
from dataclasses import dataclass
from importlib import util as importlib_util
from pathlib import Path

import numpy as np

from tlac_core.control.stage import Signals
from tlac_core.turbine.sensors import Channel

__all__ = ["DtuwecFiles", "DtuwecUnavailable", "DtuwecController", "find_dtuwec", "private_copy", "type2_constants"]

INSTALL_HINT = "pip install 'tlac[dtuwec]' -c constraints.txt (see the README, 'The real DTUWEC')"
_RUNTIME_MARKER = "libifcoremt.so.5"  # one library of the Intel runtime the build needs
_N = 100  # DLL array size (arraysizes_update 100 100 in the htc file)
_init_lock = threading.Lock()


class DtuwecUnavailable(RuntimeError):
    """The optional DTUWEC files or the Intel runtime are not installed."""


@dataclass(frozen=True)
class DtuwecFiles:
    """Where the DTUWEC build, its minimum-pitch table, its constants and the runtime are."""

    controller: Path  #: dtu_we_controller.so
    servo: Path  #: generator_servo.so (read by the tests that establish the torque convention)
    wpdata: Path  #: control/wpdata.100 (wind speed [m/s] -> minimum pitch [deg])
    htc: Path  #: DTU_10MW_RWT.htc with the type2_dll init blocks
    runtime: Path  #: directory with the Intel Fortran / MKL shared libraries

    def constants(self) -> dict[int, float]:
        """The DTUWEC init constants (1-based numbers as in the htc file)."""
        return type2_constants(self.htc.read_text(), "dtu_we_controller")

    def servo_constants(self) -> dict[int, float]:
        """The generator servo init constants (3: pull-out torque [N m], 4: efficiency [-])."""
        return type2_constants(self.htc.read_text(), "generator_servo")


def type2_constants(htc_text: str, name: str) -> dict[int, float]:
    """``constant <i> <value>`` lines of the init block of the ``type2_dll`` called ``name``."""
    m = re.search(rf"^\s*name\s+{re.escape(name)}\s*;(.*?)^\s*end\s+init", htc_text, re.M | re.S)
    if m is None:
        raise ValueError(f"no type2_dll named {name!r} with an init block in the htc text")
    values = re.findall(r"^\s*constant\s+(\d+)\s+([-+0-9.eE]+)", m.group(1), re.M)
    return {int(i): float(v) for i, v in values}


def find_dtuwec() -> DtuwecFiles:
    """Locate the installed extra; :class:`DtuwecUnavailable` (with the install command) if absent."""
    spec = importlib_util.find_spec("h2lib_tests")
    if spec is None or not spec.submodule_search_locations:
        raise DtuwecUnavailable(f"the DTUWEC files (package h2lib-tests) are not installed: {INSTALL_HINT}")
    root = Path(list(spec.submodule_search_locations)[0]) / "test_files" / "DTU_10_MW"
    files = dict(controller=root / "control" / "dtu_we_controller.so", servo=root / "control" / "generator_servo.so",
                 wpdata=root / "control" / "wpdata.100",
                 htc=root / "htc" / "DTU_10MW_RWT.htc")
    for what, path in files.items():
        if not path.is_file():
            raise DtuwecUnavailable(f"DTUWEC {what} file missing: {path}")
    runtime = Path(sys.prefix) / "lib"
    if not (runtime / _RUNTIME_MARKER).is_file():
        raise DtuwecUnavailable(f"the Intel Fortran runtime ({_RUNTIME_MARKER}) is not in {runtime}: {INSTALL_HINT}")
    return DtuwecFiles(runtime=runtime, **files)


class _Silenced:
    """File descriptor 1 to /dev/null (the library's Fortran writes bypass sys.stdout)."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)

    def __exit__(self, *exc):
        os.dup2(self.saved, 1)
        os.close(self.saved)


def _dlclose(handle: int) -> None:
    import _ctypes
    _ctypes.dlclose(handle)


def private_copy(library: Path, files: DtuwecFiles, init: str, array1) -> ctypes.CDLL:
    """Load a private copy of ``library`` (a DTU type2 DLL) and call its ``init`` routine with
    ``array1`` (100 doubles) in the copy's directory, its banner silenced. The copy's Fortran
    module state is its own; the library is closed when the returned object is collected."""
    work = Path(tempfile.mkdtemp(prefix="tlac-dtuwec-"))
    try:
        (work / "control").mkdir()
        shutil.copyfile(files.wpdata, work / "control" / "wpdata.100")
        os.symlink(files.runtime, work / "lib")  # the build's RPATH $ORIGIN/lib finds the runtime
        so = work / library.name
        shutil.copyfile(library, so)
        lib = ctypes.CDLL(str(so))
        weakref.finalize(lib, _dlclose, lib._handle)
        init_in, init_out = np.zeros(_N), np.zeros(1)
        init_in[: len(array1)] = array1
        fn = getattr(lib, init)
        fn.argtypes, fn.restype = [ctypes.c_void_p, ctypes.c_void_p], None
        with _init_lock, _Silenced():
            cwd = os.getcwd()
            os.chdir(work)
            try:
                fn(init_in.ctypes.data, init_out.ctypes.data)
            finally:
                os.chdir(cwd)
        return lib
    finally:
        shutil.rmtree(work, ignore_errors=True)  # the loaded mapping outlives its file


def _update_routine(lib: ctypes.CDLL, name: str):
    fn = getattr(lib, name)
    fn.argtypes, fn.restype = [ctypes.c_void_p, ctypes.c_void_p], None
    return fn


class DtuwecController:
    """The DTUWEC (one library copy per case) as an engine stage, batched over ``n`` cases.

    Reads ``rotor_speed`` [rad/s], ``pitch`` [rad], ``hub_wind_speed`` [m/s], ``power_electrical``
    [W], ``tower_top_velocity`` [m/s]. ``warmup`` [s]: controller time run before the first step
    (see the module doc); ``files``: default :func:`find_dtuwec`.
    """

    outputs = {
        "pitch_reference": Channel("rad", "collective pitch demand"),
        "generator_torque_reference": Channel("N m", "generator torque demand at the low-speed shaft "
                                              "(DTUWEC electrical-side reference / generator efficiency)"),
        "filtered_rotor_speed": Channel("rad/s", "rotor speed after the DTUWEC speed filter"),
        "min_pitch": Channel("rad", "minimum pitch limit of the DTUWEC pitch controller"),
        "dtuwec_status": Channel("-", "DTUWEC status (0 normal operation, > 0 shut-down)"),
    }

    def __init__(self, files: DtuwecFiles | None = None, warmup: float = 60.0):
        if not 0.0 <= warmup <= 600.0:
            from tlac_core.schema import ConfigError
            raise ConfigError("warmup", warmup, "0..600 s")
        self.files = files if files is not None else find_dtuwec()
        self.warmup = float(warmup)
        constants = self.files.constants()
        servo = self.files.servo_constants()
        self.array1 = np.zeros(_N)
        for i, v in constants.items():
            self.array1[i - 1] = v
        self.efficiency = servo[4]  #: generator efficiency [-] (servo constant 4)
        self.pull_out_torque = servo[3]  #: LSS torque limit of the servo [N m] (servo constant 3)
        self.copies: list[ctypes.CDLL] = []

    def reset(self, signals: Signals, dt: float) -> None:
        n = signals["rotor_speed"].shape[0]
        self.dt = float(dt)
        self.copies = [private_copy(self.files.controller, self.files, "init_regulation_advanced", self.array1)
                       for _ in range(n)]
        self._update = [_update_routine(lib, "update_regulation") for lib in self.copies]
        self.inp = np.zeros((n, _N))
        self.out = np.zeros((n, _N))
        self._ptr = [(self.inp[i].ctypes.data, self.out[i].ctypes.data) for i in range(n)]
        self.clock = 0.0
        self.v_old = np.array(signals["tower_top_velocity"], float)
        self._warm_up(signals)
        self._write(signals)

    def _call(self, omega, pitch, wind, power, acc_fa) -> None:
        self.clock += self.dt
        inp = self.inp
        inp[:, 0] = self.clock
        inp[:, 1] = omega
        inp[:, 2:5] = np.asarray(pitch)[:, None]
        inp[:, 5] = wind
        inp[:, 8] = power
        inp[:, 11] = acc_fa  # array1(12): HAWC2 global y (downwind) = fore-aft
        for update, (pi, po) in zip(self._update, self._ptr, strict=True):
            update(pi, po)

    def _warm_up(self, signals: Signals) -> None:
        """Frozen plant but for the pitch, which follows the demand (so the DTUWEC's pitch-deviation
        monitor stays quiet); the measured speed is nudged by 2 (rad/s)/rad x (pitch0 - pitch
        demand), at most 10 % of rated speed (the overspeed alarm is at 25 %), so the pitch
        integrator winds up to the initial pitch; ``warmup_residual`` [rad] is what is left."""
        omega0 = np.array(signals["rotor_speed"], float)
        pitch0 = np.array(signals["pitch"], float)
        wind0 = np.array(signals["hub_wind_speed"], float)
        power0 = np.array(signals["power_electrical"], float)
        limit = 0.1 * self.array1[2]  # constant 3: rated speed [rad/s]
        gap, pitch = np.zeros_like(omega0), pitch0
        for _ in range(int(round(self.warmup / self.dt))):
            self._call(omega0 + np.clip(2.0 * gap, -limit, limit), pitch, wind0, power0, 0.0)
            pitch = self.out[:, 1].copy()
            gap = pitch0 - pitch
        self.warmup_residual = gap

    def _write(self, signals: Signals) -> None:
        out = self.out
        signals["pitch_reference"] = out[:, 1].copy()
        signals["generator_torque_reference"] = np.minimum(out[:, 0] / self.efficiency, self.pull_out_torque)
        signals["filtered_rotor_speed"] = out[:, 6].copy()
        signals["min_pitch"] = out[:, 18].copy()
        signals["dtuwec_status"] = out[:, 21].copy()

    def step(self, signals: Signals) -> None:
        v = np.asarray(signals["tower_top_velocity"], float)
        acc = (v - self.v_old) / self.dt
        self.v_old = v.copy()
        self._call(signals["rotor_speed"], signals["pitch"], signals["hub_wind_speed"],
                   signals["power_electrical"], acc)
        self._write(signals)
