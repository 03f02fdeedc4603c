"""Running the sensor server (the Rust binary `radarmap-server`, docs/server.md)
for `radarmap serve`, programs and tests.

`server_command()` looks for the binary as $RADARMAP_SERVER_BIN, then
target/release/radarmap-server in the source tree, then `radarmap-server` on PATH;
where none exists it runs the same server from the extension module
(`python -m radarmap.server_main`), which is what an installed wheel uses: no
Rust toolchain needed. Only a checkout whose extension predates that is built
with `cargo build --release -p radarmap-server`.
`start_server()` is the same thing for programs and tests: it returns once the
server accepts connections.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

from radarmap.errors import InputError, RadarmapError

BINARY = "radarmap-server"
DEFAULT_BIND = "127.0.0.1:50051"


def repo_root() -> Path:
    return Path(__file__).resolve().parents[3]


def resolve_scene(scene: str | os.PathLike | None) -> Path:
    """A scene file or built-in scene name (default indoor) as an absolute path for the server."""
    from radarmap.scenes import resolve_scene_path

    return resolve_scene_path("indoor" if scene is None else scene).resolve()


def check_bind(bind: str) -> None:
    """HOST:PORT with a port in 0…65535 (IPv6 hosts in brackets)."""
    host, sep, port = bind.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise InputError(f"--bind: '{bind}' is invalid (expected HOST:PORT, e.g. 127.0.0.1:50051)")


def _module_command() -> list[str] | None:
    from radarmap import _core

    return [sys.executable, "-m", "radarmap.server_main"] if hasattr(_core, "run_server") else None


def server_command(build: bool = True) -> list[str]:
    """The command that runs the server: the binary where one is found, else the extension module's server."""
    try:
        return [str(find_server_binary(build=False))]
    except RadarmapError:
        module = _module_command()
        if module is not None:
            return module
    return [str(find_server_binary(build=build))]


def find_server_binary(build: bool = True) -> Path:
    env = os.environ.get("RADARMAP_SERVER_BIN")
    if env:
        if not Path(env).is_file():
            raise InputError(f"RADARMAP_SERVER_BIN: {env} does not exist")
        return Path(env)
    root = repo_root()
    local = root / "target" / "release" / BINARY
    if local.is_file():
        return local
    on_path = shutil.which(BINARY)
    if on_path:
        return Path(on_path)
    if build and (root / "Cargo.toml").is_file() and shutil.which("cargo"):
        print(f"radarmap: building {BINARY} (cargo build --release -p {BINARY}) ...", file=sys.stderr)
        subprocess.run(["cargo", "build", "--release", "-p", BINARY], cwd=root, check=True)
        if local.is_file():
            return local
    raise RadarmapError(
        f"{BINARY}: not found (looked at $RADARMAP_SERVER_BIN, {local}, PATH); "
        f"build it with `cargo build --release -p {BINARY}`"
    )


class ServerProcess:
    """A running server started by `start_server`; `address` is where it listens."""

    def __init__(self, proc: subprocess.Popen, address: str) -> None:
        self.proc = proc
        self.address = address
        self.stderr_lines: list[str] = []
        self._drain = threading.Thread(target=self._drain_stderr, daemon=True)
        self._drain.start()

    def _drain_stderr(self) -> None:
        if self.proc.stderr is None:
            return
        for line in self.proc.stderr:
            self.stderr_lines.append(line.rstrip("\n"))
            del self.stderr_lines[:-200]

    @property
    def port(self) -> int:
        return int(self.address.rsplit(":", 1)[1])

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout_s: float = 5.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=timeout_s)
        return self.proc.returncode

    def __enter__(self) -> "ServerProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def server_args(
    scene: str | os.PathLike | None = None,
    bind: str = DEFAULT_BIND,
    *,
    as_fast_as_possible: bool = False,
    frontend: str = "sim",
    extra: list[str] | None = None,
) -> list[str]:
    args = ["--bind", bind, "--frontend", frontend]
    if frontend == "sim":
        args += ["--scene", str(resolve_scene(scene))]
    if as_fast_as_possible:
        args.append("--as-fast-as-possible")
    return args + list(extra or [])


def start_server(
    scene: str | os.PathLike | None = None,
    bind: str = "127.0.0.1:0",
    *,
    as_fast_as_possible: bool = False,
    frontend: str = "sim",
    extra: list[str] | None = None,
    timeout_s: float = 30.0,
) -> ServerProcess:
    """Starts the server and waits for its "listening on ADDR" line (port 0 =
    a free port chosen by the OS)."""
    cmd = [*server_command(), *server_args(scene, bind, as_fast_as_possible=as_fast_as_possible, frontend=frontend, extra=extra)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)
    found: list[str] = []

    def read_first() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            if "listening on" in line:
                found.append(line.strip().rsplit(" ", 1)[1])
                break

    t = threading.Thread(target=read_first, daemon=True)
    t.start()
    t.join(timeout_s)
    if not found:
        proc.kill()
        err = proc.stderr.read() if proc.stderr else ""
        raise RadarmapError(f"{BINARY}: did not start within {timeout_s:g} s: {err.strip() or 'no output'}")
    # Keep stdout drained so the server never blocks on a full pipe.
    threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()
    return ServerProcess(proc, found[0])
