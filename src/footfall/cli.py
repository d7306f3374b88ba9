"""The `footfall` command line.

Each subcommand lives in ``footfall/commands/<name>.py`` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
taking the parsed arguments and returning an exit code. Bad input raises
:class:`footfall.FootfallError`; this module turns it into a one-line message
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

from footfall.errors import FootfallError

COMMANDS = ["plan", "gaits", "robots", "show", "simulate", "cross", "compare", "sweep"]


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, exit status 2,
    and that takes no abbreviations (``--friction`` must not silently mean
    ``--friction-scale``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def _get_values(self, action, arg_strings):
        # argparse drops a lone "--" given as an option's value (--knots=--)
        # and stores [] unchecked: refuse it like any value its type refuses
        if action.nargs is None and action.option_strings and list(arg_strings) == ["--"]:
            self.error(f"argument {action.option_strings[0]}: expected a value, got '--'")
        return super()._get_values(action, arg_strings)

    def error(self, message: str):
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="footfall",
        description="Plan gaits for legged robots by optimization, and check them in physics.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = f"footfall.commands.{name}"
        if importlib.util.find_spec(module) is not None:
            importlib.import_module(module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0), or a value argparse refused (2), said on stderr
        return 0 if e.code is None else int(e.code)
    try:
        return int(args.func(args) or 0)
    except FootfallError as e:
        print(f"footfall {args.command}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"footfall {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (e.g. `footfall gaits | head`): stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:  # e.g. a full disk or a folder that vanished while writing
        print(f"footfall {args.command}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
