"""Argument types and the parser of the ``seisliq`` command line.

Every numeric option goes through one of these types, so bad values end in one line naming the
option and its allowed range (argparse adds the option name): NaN, infinities, negative depths
and zero sizes are refused at the door, never turned into a default. ``0`` is a value: options
test ``is None``, not truthiness.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import NoReturn
from urllib.parse import urlparse


class Renamed(argparse.Action):
    """An option with a renamed flag: the first option string is the name; the others are
    the old names, which still work for one release and say so on stderr."""

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string is not None and option_string != self.option_strings[0]:
            print(
                f"{parser.prog}: warning: {option_string} is deprecated (removed in seisliq "
                f"0.3); use {self.option_strings[0]}",
                file=sys.stderr,
            )
        setattr(namespace, self.dest, values)


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line (and exit status 2)."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def finite(text: str) -> float:
    """Any finite number."""
    return _number(text)


def nonnegative(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def fraction(text: str) -> float:
    """A number in [0, 1)."""
    value = _number(text)
    if not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"must be in [0, 1), got {text!r}")
    return value


def probability(text: str) -> float:
    """A number in [0, 1]."""
    value = _number(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return value


def nonempty(text: str) -> str:
    """A string with something in it."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text


#: The range of every ``--memory``: 1 MiB to 1 PiB (no machine holds more; a larger number is
#: a typing error, not a budget).
MEMORY_MIN = 1 << 20
MEMORY_MAX = 1 << 50
_UNITS = (("K", 1 << 10), ("M", 1 << 20), ("G", 1 << 30), ("T", 1 << 40), ("P", 1 << 50))


def _size(text: str, minimum: int) -> int:
    t = text.strip().upper().removesuffix("IB").removesuffix("B")
    scale = 1
    for unit, factor in _UNITS:
        if t.endswith(unit):
            t, scale = t[:-1], factor
            break
    try:
        value = float(t) * scale
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a memory size (e.g. 2G, 512M): {text!r}") from None
    if not (math.isfinite(value) and minimum <= value <= MEMORY_MAX):
        low = _format_size(minimum)
        raise argparse.ArgumentTypeError(
            f"must be a memory size from {low} to 1P (e.g. 2G, 512M), got {text!r}"
        )
    return int(value)


def _format_size(n: int) -> str:
    for unit, factor in reversed(_UNITS):
        if n >= factor and n % factor == 0:
            return f"{n // factor}{unit}"
    return f"{n}"


def size_bytes(text: str) -> int:
    """A memory size from 1M to 1P: bytes, or with a unit K, M, G, T, P (powers of 1024;
    ``2G``, ``512MiB``)."""
    return _size(text, MEMORY_MIN)


def memory_size(minimum: int):
    """The type of a ``--memory`` whose command needs at least ``minimum`` bytes (its
    interpreter and libraries): :func:`size_bytes` refused below ``minimum`` at parse time."""

    def parse(text: str) -> int:
        return _size(text, max(int(minimum), MEMORY_MIN))

    parse.__name__ = "memory size"
    return parse


def warn_if_remote(address: str, prog: str) -> None:
    """A dask scheduler runs the code its clients send; one on another machine can run code
    here too (results are unpickled). Say so on stderr, as command ``prog``, when the
    address is not this machine's (the one warning of ``seisliq map`` and ``seisliq hazard``)."""
    host = urlparse(address if "://" in address else f"tcp://{address}").hostname or ""
    if host not in ("localhost", "127.0.0.1", "::1", "") and not host.startswith("127."):
        print(
            f"{prog}: warning: --scheduler {address} is not on this machine: a dask "
            "scheduler and its workers exchange pickled code and data; use only a cluster you "
            "trust (see docs/maps.md, Security)",
            file=sys.stderr,
        )
