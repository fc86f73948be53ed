"""numba is imported at the first call of a kernel (tlac_core._jit), not by importing tlac_core.

Each check runs in a fresh interpreter: the test process has long imported numba."""

import subprocess
import sys
import textwrap


def _run(code: str) -> None:
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]


def test_the_dashboards_server_imports_without_numba():
    _run("""
        import sys
        import app.main, app.jobs, tlac_core.workflow.runs, tlac_core.simulation.runner
        loaded = sorted(m for m in sys.modules if m == "numba" or m.startswith("numba."))
        assert not loaded, loaded[:5]
    """)


def test_the_first_kernel_call_builds_every_kernel_in_place_with_the_projects_cache():
    _run("""
        import math, sys
        from tlac_core import _jit, _numba_cache
        from tlac_core.turbine import aero
        from tlac_core.wind import field
        assert type(aero.loss_factor) is _jit.Deferred and "numba" not in sys.modules
        assert aero.loss_factor.__doc__.startswith("Prandtl's tip-loss")  # the kernel's own name and text

        # a kernel calling a kernel (_prandtl_factor) against the closed form (2/pi) acos(exp(-g))
        assert abs(aero.loss_factor(0.5, 30.0) - 2 / math.pi * math.acos(math.exp(-0.5))) < 1e-10

        import numba
        from numba.core.registry import CPUDispatcher
        stand_ins = [(name, key) for name, module in list(sys.modules.items()) if name.startswith("tlac_core")
                     for key, value in vars(module).items() if type(value) is _jit.Deferred]
        assert not stand_ins, stand_ins
        assert isinstance(aero.loss_factor, CPUDispatcher) and isinstance(field._sample_kernel, CPUDispatcher)
        assert field._as_array is numba.carray
        target = f"numba-{_numba_cache.sources_digest()}"
        assert numba.config.CACHE_DIR.endswith(target)
        assert target in aero.loss_factor._cache._cache_path  # configured before the dispatcher was made

        later = _jit.njit(cache=False)(lambda x: x + 1)  # once numba is in, declarations are direct
        assert isinstance(later, CPUDispatcher) and later(1) == 2
    """)
