"""The `footfall` subcommands, one module each (see :mod:`footfall.cli`)."""

from __future__ import annotations

import argparse
import math


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends "(default: X)" to an option's help only where it says
    something: not when the help already names its default, and not for
    defaults of None, False or an empty list (an unset option, a flag off)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (
            "default" in text
            or default is None
            or default is False
            or default == []
            or default is argparse.SUPPRESS
        ):
            return text
        return super()._get_help_string(action)


def writable_folder(path, option: str = "--out"):
    """``path`` as a Path, after checking that the output folder can be made
    and written, so that a command fails before its work, not after it. The
    check makes the missing folders and a scratch file and removes them again:
    a command that fails later leaves nothing behind."""
    import tempfile
    from pathlib import Path

    from footfall.errors import ParameterError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{option} {path}: exists and is not a folder; choose another path")
    missing = []
    probe = path
    while not probe.exists() and probe.parent != probe:
        missing.append(probe)
        probe = probe.parent
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as e:
        raise ParameterError(
            f"{option} {path}: cannot write there ({e.strerror or e}); choose another path"
        ) from None
    finally:
        for folder in missing:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                pass
    return path


def finite_float(text: str) -> float:
    """argparse type: a finite number in ASCII digits (not nan or inf)."""
    try:
        if not text.isascii():  # float() also reads other scripts' digits
            raise ValueError
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def integer(text: str) -> int:
    """argparse type: a whole number in ASCII digits."""
    try:
        if not text.isascii():
            raise ValueError
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def number_in(lo: float, hi: float, unit: str = "", *, whole: bool = False, open_lo: bool = False):
    """argparse type: a finite number (an integer if `whole`) in [lo, hi]
    (or (lo, hi] with `open_lo`): a size that cannot be meant is refused
    before any work, with the sensible range."""
    span = f"{'(' if open_lo else '['}{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")

    def parse(text: str):
        value = integer(text) if whole else finite_float(text)
        if not ((value > lo if open_lo else value >= lo) and value <= hi):
            kind = "a whole number" if whole else "a number"
            raise argparse.ArgumentTypeError(f"expected {kind} in {span}, got {text!r}")
        return value

    parse.__name__ = "integer" if whole else "number"  # argparse names the type in errors
    return parse


def add_miqp_limits(parser, *, per: str = "", node_default: str = "no limit") -> None:
    """The MIQP's size and budget flags of `footfall cross` and `footfall
    compare`: --knots N, --time-limit S and --node-limit K (`per`: what one
    limit covers, e.g. " per task"; `node_default`: the node limit's default
    in words)."""
    from footfall.miqp.solvers import DEFAULT_TIME_LIMIT
    from footfall.miqp.task import DEFAULT_KNOTS, KNOT_RANGE

    parser.add_argument(
        "--knots",
        type=integer,
        metavar="N",
        help=f"MIQP knots N, {KNOT_RANGE[0]}-{KNOT_RANGE[1]} (default: {DEFAULT_KNOTS}; the "
        "solve time grows steeply with N)",
    )
    parser.add_argument(
        "--time-limit",
        type=finite_float,
        metavar="S",
        help=f"MIQP time limit{per} [s], at most 86400 (default: {DEFAULT_TIME_LIMIT:g}, or "
        "none with --node-limit)",
    )
    parser.add_argument(
        "--node-limit",
        type=integer,
        metavar="K",
        help=f"stop the MIQP after K branch-and-bound nodes{per} (default: {node_default}); "
        "unlike a time limit, it gives the same plan on any machine",
    )
