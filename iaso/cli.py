"""The ``iaso`` command: one parser, subcommands registered by each package's ``cli`` module.

Every ``<package>/cli.py`` exposes ``register(subparsers)``, adding its subcommands with
``set_defaults(func=handler)``; a handler takes the parsed namespace and returns an exit
code. Modules import their heavy dependencies (MediaPipe, Tk) inside the handlers so that
``iaso --help`` stays instant.

``-v`` / ``-q`` are accepted before or after the command. Unless ``-v``, native libraries'
log lines are kept off stderr (`iaso.native_logs`). Errors derived from `IasoError` become
one line on stderr and their exit code, an ``OSError`` nobody wrapped exits `EXIT_IO`, and
anything else is a bug: one line, `EXIT_INTERNAL`, the traceback with ``-v`` (exit codes:
`iaso.errors`). Long offline work draws a progress bar (`iaso.progress.for_command`).
Every command runs under the umask `iaso.privacy` asks for (``077`` unless a clinic group
shares the recordings): nothing it writes is readable by other users.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import logging
import re
import sys
from collections.abc import Sequence

from iaso import __version__
from iaso.errors import EXIT_INTERNAL, EXIT_IO, EXIT_USAGE, IasoError, name_too_long
from iaso.native_logs import filtered_native_stderr
from iaso.session import UP_AXES

COMMAND_MODULES = (
    "capture.cli",
    "calibration.cli",
    "classifier.cli",
    "analysis.cli",
    "kinematics.cli",
    "exports.cli",
    "replay.cli",
    "app.cli",
    "robot.cli",
)


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (exit 2) instead of the usage dump."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def build_parser() -> Parser:
    parser = Parser(prog="iaso", description="Markerless motion capture for the Iaso robot.")
    parser.add_argument("--version", action="version", version=f"iaso-mocap {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more log output, and native libraries' (anywhere on the line)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="warnings and errors only, no progress bar (anywhere on the line)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name in (name, name.split(".")[0]):  # package not in this build
                continue
            raise
        module.register(sub)
    return parser


def configure_logging(verbose: int, quiet: bool) -> None:
    level = logging.WARNING if quiet else (logging.DEBUG if verbose else logging.INFO)
    logging.basicConfig(level=level, format="iaso: %(message)s", stream=sys.stderr, force=True)


def _attach_axis_values(argv: list[str]) -> list[str]:
    """``--up -y`` -> ``--up=-y``: argparse would take ``-y`` for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] == "--up" and i + 1 < len(argv) and argv[i + 1] in UP_AXES:
            out.append(f"--up={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


_VERBOSITY = re.compile(r"-v+|-q|--verbose|--quiet")


def _verbosity_first(argv: list[str]) -> list[str]:
    """``-v`` / ``-q`` anywhere (before a ``--``) moved in front of the command, where the
    main parser reads them; argparse would take them for options there too."""
    end = argv.index("--") if "--" in argv else len(argv)
    flags = [a for a in argv[:end] if _VERBOSITY.fullmatch(a)]
    return flags + [a for a in argv[:end] if not _VERBOSITY.fullmatch(a)] + argv[end:]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_verbosity_first(_attach_axis_values(
        list(sys.argv[1:] if argv is None else argv))))
    with filtered_native_stderr(enabled=not args.verbose):
        configure_logging(args.verbose, args.quiet)
        return run(args)


def run(args: argparse.Namespace) -> int:
    """The command's handler; every failure becomes one line and its exit code."""
    from iaso.privacy import access_from_environment, umask_for

    try:
        with umask_for(access_from_environment()):  # whatever a library writes: private
            return int(args.func(args) or 0)
    except IasoError as err:
        sys.stderr.write(f"iaso: error: {err}\n")
        return err.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("iaso: interrupted\n")
        return 130
    except OSError as err:
        if err.errno == errno.ENAMETOOLONG:
            sys.stderr.write(f"iaso: error: {name_too_long(err.filename)}\n")
            return EXIT_USAGE
        where = f"{err.filename}: " if err.filename else ""
        sys.stderr.write(f"iaso: error: {where}{err.strerror or err}\n")
        return EXIT_IO
    except Exception as err:
        if args.verbose:
            import traceback

            traceback.print_exc()
        sys.stderr.write(f"iaso: internal error: {type(err).__name__}: {err} (a bug; "
                         f"'iaso -v ...' prints where)\n")
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
