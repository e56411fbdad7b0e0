"""How ``nh-envs`` reports a failure: one ``error: ...`` line on stderr and an exit status.

Every command runs inside :func:`report` (``nh_envs.bench.cli.main``). An exception becomes one
line: the message of an expected error (a bad argument, a file that cannot be read or parsed,
a missing optional package), or ``internal error: <type>: <message>`` with a hint to rerun with
``NH_ENVS_DEBUG=1``, which lets every exception through with its traceback.

Exit statuses (:data:`EPILOG`, shown by ``nh-envs --help``): 0 success; 1 the command could not
finish (no display, a missing optional package, an I/O error, an episode that raised, an
internal error); 2 invalid input (argparse's usage errors, unknown names, malformed JSON or
YAML, bad values, a missing file, an ``--out`` in the way); 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

__all__ = [
    "CLIError",
    "EXIT_OK",
    "EXIT_FAILURE",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "EPILOG",
    "DEBUG_ENV",
    "describe",
    "one_line",
    "report",
]

EXIT_OK = 0
EXIT_FAILURE = 1  # the input was fine, the command could not finish
EXIT_USAGE = 2  # the input was invalid (argparse uses 2 too)
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
DEBUG_ENV = "NH_ENVS_DEBUG"

EPILOG = f"""\
exit status:
  0    success
  1    the command could not finish: no display, a missing optional package
       (the message says what to pip install), an I/O error, an episode that
       raised (bench), an internal error
  2    invalid input: a usage error, an unknown env id, policy, suite or
       scenario, malformed JSON or YAML, a bad value, a missing file, an --out
       that is a file or a non-empty directory (without --overwrite)
  130  interrupted (Ctrl-C)
A failure prints one "error: ..." line on stderr; {DEBUG_ENV}=1 shows the traceback."""

#: the optional extra that provides a top-level module (for the pip hint of an ImportError)
_EXTRAS = {
    "torch": "rl",
    "stable_baselines3": "rl",
    "yaml": "rl",
    "tqdm": "rl",
    "rich": "rl",
    "pymunk": "pymunk",
    "pygame": "render",
    "moviepy": "render",
    "imageio_ffmpeg": "render",
    "matplotlib": "plots",
    "PIL": "plots",
    "casadi": "mpc",
    "optuna": "tune",
}


class CLIError(Exception):
    """An error the user can fix, printed as one line; ``status`` is the exit status."""

    def __init__(self, message: str, status: int = EXIT_USAGE) -> None:
        super().__init__(message)
        self.status = status


def one_line(text: str) -> str:
    """``text`` on one line: its non-blank lines stripped and joined by spaces."""
    return " ".join(s.strip() for s in str(text).splitlines() if s.strip())


def _module(exc: BaseException) -> str:
    return type(exc).__module__.split(".")[0]


def _import_message(exc: ImportError) -> str:
    msg = str(exc) or f"cannot import {exc.name}"
    extra = _EXTRAS.get((exc.name or "").split(".")[0])
    if "pip install" not in msg and extra is not None:
        msg += f"; install it with: pip install 'nh-envs[{extra}]'"
    return msg


def _os_message(exc: OSError) -> str:
    if exc.strerror and exc.filename is not None:
        where = f"{exc.filename} -> {exc.filename2}" if exc.filename2 else str(exc.filename)
        return f"{where}: {exc.strerror}"
    return str(exc) or type(exc).__name__


#: OS errors about a path the user named (exit 2); the others are failures (exit 1)
_BAD_PATH = (FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError)


def describe(exc: BaseException) -> tuple[str, int]:
    """``(message, exit status)`` of an exception raised by a command."""
    if isinstance(exc, CLIError):
        return str(exc), exc.status
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted", EXIT_INTERRUPTED
    if isinstance(exc, ImportError):
        return _import_message(exc), EXIT_FAILURE
    if isinstance(exc, OSError):
        return _os_message(exc), EXIT_USAGE if isinstance(exc, _BAD_PATH) else EXIT_FAILURE
    if isinstance(exc, KeyError):  # str(KeyError("x")) is "'x'": print the message itself
        arg = exc.args[0] if exc.args else ""
        return (arg if isinstance(arg, str) and " " in arg else f"unknown key {arg!r}"), EXIT_USAGE
    if isinstance(exc, (ValueError, TypeError)):
        return str(exc) or type(exc).__name__, EXIT_USAGE
    module = _module(exc)
    if module == "yaml":  # yaml.YAMLError (pyyaml is optional: no import here)
        return f"invalid YAML: {exc}", EXIT_USAGE
    if module == "gymnasium":  # gymnasium.error.Error: a bad id, seed, space or option
        return f"gymnasium: {exc}", EXIT_USAGE
    if module == "pygame":  # pygame.error: no video device, a display that went away
        return f"pygame: {exc}", EXIT_FAILURE
    text = str(exc)
    what = type(exc).__name__ + (f": {text}" if text else "")
    return f"internal error: {what} (run with {DEBUG_ENV}=1 for the traceback)", EXIT_FAILURE


def _exit_status(code: object) -> int:
    """A ``SystemExit`` code as an exit status (argparse: 0 for --help, 2 for a usage error)."""
    if code is None:
        return EXIT_OK
    if isinstance(code, int):
        return code
    print(f"error: {one_line(str(code))}", file=sys.stderr)
    return EXIT_FAILURE


def report(run: Callable[[], int]) -> int:
    """``run()``'s exit status; an exception is printed as one ``error:`` line (module
    docstring) unless :data:`DEBUG_ENV` is set, which lets it through with its traceback."""
    try:
        return int(run() or 0)
    except SystemExit as exc:  # argparse has printed its usage and "error: ..." line
        return _exit_status(exc.code)
    except BrokenPipeError:  # `nh-envs list | head`: the reader went away; stay quiet
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return EXIT_FAILURE
    except (Exception, KeyboardInterrupt) as exc:
        if os.environ.get(DEBUG_ENV):
            raise
        message, status = describe(exc)
        try:
            sys.stdout.flush()  # what the command printed comes before the error line
        except (OSError, ValueError):
            pass
        print(f"error: {one_line(message)}", file=sys.stderr)
        return status
