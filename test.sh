#!/usr/bin/env bash
# Install what the tests need on a fresh Debian machine and run the whole suite.
#   - Debian's Chromium (headless browser tests; needs root or sudo, installed once)
#   - a virtual environment .venv with tlac and its [test] extra, versions from constraints.txt
#   - the real DTUWEC for the oracle tests: the [dtuwec] extra (Intel runtime) and DTU's files
#     (h2lib-tests, without its HAWC2 requirements); about 25 s and 1.3 GB. TLAC_SKIP_DTUWEC=1 leaves
#     them out (the DTUWEC tests then skip); otherwise TLAC_REQUIRE_DTUWEC=1 makes a skip a failure.
#   - hipersim (DTU's Mann generator, the wind tests' oracle) without its dependencies: they pull
#     GPL wetb, matplotlib, netCDF4...; what it imports (numpy, scipy, xarray, tqdm) is in [test]
#   - wetb (DTU's HAWC2/gtsdf readers, the oracle of tlac_core/io) the same way, without its ~38
#     dependencies (matplotlib, tables, paramiko...): its readers need only numpy, h5py, xarray, tqdm.
#     GPL-3.0: a test-time oracle only, never imported by tlac_core (about 2 s and 44 MB)
# The tests run in one pytest-xdist worker per core, as many as the free memory holds at 3 GiB each
# (a worker with the app servers and process pools its tests start peaked at about 2.2 GB: 4.5 GB
# for the two on a 2-core machine), a test file's tests in the same worker (its module fixtures
# built once). Extra arguments go to pytest (e.g. ./test.sh -k wind; -n 0 runs them in this
# process, as -s and --pdb need). Exit code 5 (no test ran) is a failure.
set -euo pipefail
cd "$(dirname "$0")"

if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ]; then sudo=""; elif command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
    echo "test.sh: the browser tests need Debian's chromium; run: apt-get install chromium" >&2; exit 1
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium >/dev/null
fi

[ -x .venv/bin/python ] || python3 -m venv .venv
extras=test
[ "${TLAC_SKIP_DTUWEC:-0}" = 1 ] || extras=test,dtuwec
.venv/bin/python -m pip install -q --disable-pip-version-check -c constraints.txt -e ".[$extras]"
if [ "$extras" = test,dtuwec ]; then
  .venv/bin/python -m pip install -q --disable-pip-version-check -c constraints.txt --no-deps h2lib-tests
  export TLAC_REQUIRE_DTUWEC=1
fi
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -c constraints.txt hipersim wetb
# the project's bytecode, as run.sh compiles it
.venv/bin/python -m compileall -q app tlac_core >/dev/null

export BROWSER_PATH=/usr/bin/chromium          # kaleido finds Debian's Chromium
export CHOREO_PROXY_SERVER=http://127.0.0.1:9  # and keeps its requests on loopback
workers=$(.venv/bin/python -c 'import os, psutil
cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
print(max(1, min(cores, psutil.virtual_memory().available // (3 << 30))))')
set +e
.venv/bin/python -m pytest -p no:cacheprovider -n "$workers" --dist loadfile "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then echo "test.sh: no tests ran" >&2; exit 1; fi
exit "$rc"
