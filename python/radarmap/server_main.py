"""`python -m radarmap.server_main ARGS`: the sensor server run from the extension module, with exactly the
options of the `radarmap-server` binary. This is what an installed wheel starts for `radarmap serve`, `record`
and `gui --server`, so no Rust toolchain or separate binary is needed."""

from __future__ import annotations

import signal
import sys


def main(argv: list[str] | None = None) -> int:
    from radarmap import _core

    # The server installs its own SIGINT/SIGTERM handlers; Python's would only leave a KeyboardInterrupt
    # pending for after the server has shut down cleanly.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    return _core.run_server(["radarmap-server", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
