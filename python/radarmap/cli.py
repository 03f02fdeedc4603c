"""The one `radarmap` command. Each sub-command lives in radarmap/commands/<name>.py
and registers itself with `register(app)`; this file only wires them and turns
RadarmapError into one clear line on stderr."""

from __future__ import annotations

import importlib
import sys
import warnings

import typer

from radarmap.errors import InputWarning, RadarmapError

app = typer.Typer(
    name="radarmap",
    help="Maps from a small FMCW radar on a mobile robot.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

# Sub-command modules under radarmap.commands, in help order.
COMMAND_MODULES = [
    "demo",
    "simulate",
    "map",
    "bench",
    "truth",
    "eval",
    "report",
    "serve",
    "record",
    "status",
    "gui",
    "characterize",
]

for _name in COMMAND_MODULES:
    importlib.import_module(f"radarmap.commands.{_name}").register(app)


_SAID: set[str] = set()


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    # A repaired input is said in one line, like an error, not with the warning machinery's source line; and
    # once: a command opens its log in several places, and the warnings registry forgets when filters change.
    text = str(message)
    if text in _SAID:
        return
    _SAID.add(text)
    print(f"radarmap: warning: {text}", file=sys.stderr if file is None else file)


def main() -> None:
    warnings.showwarning = _show_warning
    warnings.simplefilter("default", InputWarning)  # once per message: a log opened twice warns once
    try:
        app()
    except RadarmapError as exc:
        print(f"radarmap: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    except OSError as exc:
        # A path the user named cannot be read or written (missing folder,
        # permissions, a file where a folder is expected): one line, no traceback.
        where = exc.filename if exc.filename is not None else "file system"
        print(f"radarmap: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
