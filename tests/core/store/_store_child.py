"""Child process for the store fault/concurrency tests (run as a script, not collected).

    pause ROOT KEY READY HOOK    put KEY, but at test hook HOOK ("before_rename" or
                                 "before_manifest") create READY and sleep until killed
    write ROOT READY START KEY.. create READY, wait for START to exist, put each KEY;
                                 print one line "KEY True|False" per key
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from store_helpers import arrays_for  # noqa: E402

from tlac_core.store import Store  # noqa: E402
from tlac_core.store import store as store_module  # noqa: E402


def main(argv: list[str]) -> None:
    mode, root = argv[0], argv[1]
    if mode == "pause":
        key, ready, hook = argv[2], Path(argv[3]), argv[4]

        def stall(_path: Path) -> None:
            ready.touch()
            time.sleep(120)

        store_module._HOOKS[hook] = stall
        Store(root).put(key, arrays_for(key), summary={"who": "child"})
    elif mode == "write":
        ready, start, keys = Path(argv[2]), Path(argv[3]), argv[4:]
        store = Store(root)
        ready.touch()
        while not start.exists():
            time.sleep(0.001)
        for key in keys:
            print(key, store.put(key, arrays_for(key), summary={"k": key[:8]}), flush=True)
    else:
        raise SystemExit(f"unknown mode {mode}")


if __name__ == "__main__":
    main(sys.argv[1:])
