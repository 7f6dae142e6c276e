"""The `dlomimic` command. Each command group lives in its own module of this package
(`dlomimic.cli.<group>`) with `add_parser(subparsers)`; the parser it registers carries the
function to run as `func(args) -> int`. These modules only wire arguments to library calls and
print: the library (`dlomimic.*`) holds no argparse.

One error path for every command (`main`): a `dlomimic.Error` or an `OSError` (a user's path that
cannot be read or written) becomes ONE line on stderr, `dlomimic <command>: <message>`, and exit
status 2; a bad option value is a one-line usage error with status 2 as well; Ctrl-C prints one
line (what was kept, where an unfinished recording is) and exits with 130; a warning is one line
`dlomimic <command>: warning: <message>`. `--debug` (anywhere on the command line) or
DLOMIMIC_DEBUG=1 shows the traceback instead.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import re
import signal
import sys
import threading
import warnings

# Subcommand modules, in the order `dlomimic --help` lists them.
_COMMANDS = ["bench", "scene", "view", "plan", "experiment", "execute", "run", "demo", "inspect", "render", "teleop", "robot"]

#: Exit status of a command that failed on its input (as argparse's usage errors).
EXIT_ERROR = 2
#: Exit status after Ctrl-C (128 + SIGINT, what a shell reports).
EXIT_INTERRUPTED = 130


#: What argparse takes for a value although it starts with "-": a minus sign before a digit (no
#: option does), so also a list of numbers (`--internal-force-band -10,10`), which argparse alone
#: would read as an unknown option; the option's type then checks the value.
_NUMBERS = re.compile(r"^-\.?\d")


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line usage errors: `dlomimic plan: error: ... (see 'dlomimic plan
    --help')`, exit status 2; a negative number or a comma-separated list of numbers that starts
    with one (`-10,10`) is an option's value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NUMBERS  # argparse's own knows single numbers only

    def error(self, message: str):
        self.exit(EXIT_ERROR, f"{self.prog}: error: {one_line(message)} (see '{self.prog} --help')\n")


def one_line(text: str) -> str:
    """A message on one line: its lines joined with '; '."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:  # argparse offers no public way to walk the tree
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.values()


def _finish_tree(parser: argparse.ArgumentParser) -> None:
    """Every subcommand accepts --debug and knows its own name (for the error line)."""
    for sub in _subparsers(parser):
        sub.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                         help="show the traceback of an error")
        sub.set_defaults(command_name=sub.prog)
        _finish_tree(sub)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = ArgumentParser(
        prog="dlomimic",
        description="Teach a bimanual robot to manipulate a deformable linear object from one "
        "teleoperated demonstration.",
    )
    parser.add_argument("--version", action="version", version=f"dlomimic {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in _COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(subparsers)
    _finish_tree(parser)
    return parser


def _os_error_text(error: OSError) -> str:
    if error.filename is not None and error.strerror:
        return f"{error.filename}: {error.strerror}"
    return str(error)


def _unfinished_recordings() -> list[str]:
    """Temporary files of recordings that did not finish (closed incomplete, or still open)."""
    files = sys.modules.get("dlomimic.recording.files")  # loaded with the first writer
    return files.close_unfinished_recordings() if files is not None else []


def _interrupted_text(error: KeyboardInterrupt) -> str:
    message = one_line(str(error)) or "interrupted"
    for path in _unfinished_recordings():
        message += f"; the unfinished recording is kept in {path} (dlomimic.Demonstration.load reads it)"
    return message


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    name = getattr(args, "command_name", "dlomimic")
    with _library_log(debug=args.debug):
        if args.debug or os.environ.get("DLOMIMIC_DEBUG") == "1":
            return int(args.func(args) or 0)
        with warnings.catch_warnings():  # restores showwarning when main() is called in-process
            warnings.showwarning = lambda message, *_, **__: print(
                f"{name}: warning: {one_line(str(message))}", file=sys.stderr)
            return _run(args, name)


@contextlib.contextmanager
def _library_log(debug: bool = False):
    """The library logs (`logging.getLogger("dlomimic.*")`) and never prints: while a command runs,
    its INFO records (DEBUG with --debug, or for a logger a command turned up) are lines on
    stderr, beside the progress bars; stdout keeps the command's results."""
    logger = logging.getLogger("dlomimic")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    saved = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(logging.DEBUG if debug else logging.INFO)
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(saved[0])
        logger.propagate = saved[1]


def _terminated(signum, frame) -> None:
    raise KeyboardInterrupt


def _run(args: argparse.Namespace, name: str) -> int:
    """Runs the command; SIGTERM (`kill PID`, a batch system's stop) takes the Ctrl-C path, so an
    experiment stops its workers and keeps its finished trials, and a recording keeps its file."""
    from .._core import Error

    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminated)
    try:
        return int(args.func(args) or 0)
    except Error as error:
        message = one_line(str(error))
    except OSError as error:
        message = one_line(_os_error_text(error))
    except KeyboardInterrupt as error:
        print(f"{name}: {_interrupted_text(error)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    for path in _unfinished_recordings():
        if path not in message:
            message += f"; the unfinished recording is kept in {path}"
    print(f"{name}: {message}", file=sys.stderr)
    return EXIT_ERROR
