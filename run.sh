#!/usr/bin/env bash
# Install tlac into .venv (versions from constraints.txt) and start it.
# Without arguments this starts the dashboard on http://127.0.0.1:8050; any arguments are passed
# to the `tlac` command instead (e.g. ./run.sh wind --class A --model ETM --wind-speed 14 --seed 1).
set -euo pipefail
cd "$(dirname "$0")"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -c constraints.txt -e ".[export]"
# the project's bytecode, as a regular install compiles it: an editable install leaves it to the
# first import, which cannot keep it where PYTHONDONTWRITEBYTECODE is set (each start then
# compiles app/ and tlac_core/ again: 0.35 s of `tlac app`'s start)
.venv/bin/python -m compileall -q app tlac_core >/dev/null
if [ "$#" -eq 0 ]; then set -- app; fi
exec .venv/bin/tlac "$@"
