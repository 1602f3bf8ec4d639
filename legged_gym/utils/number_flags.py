"""The flag types of numbers (argparse `type=`): each refuses what is not a number of its kind and range
in one argparse line. Without torch, so that deploy.py's parser uses them too (cli re-exports them)."""

import argparse


def _number(text: str, kind=float):
    """`text` as a number of `kind`; argparse's message otherwise names the type function (`_port`)."""
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not {'a whole number' if kind is int else 'a number'}: {text!r}") from None


def _positive_int(text: str) -> int:
    value = _number(text, int)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _non_negative_int(text: str) -> int:
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer ≥ 0, got {text}")
    return value


SEED_MAX = 2**32 - 1  # what np.random.seed takes (train.py seeds numpy with it, plus the rank)


def _seed(text: str) -> int:
    value = _number(text, int)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"a seed is a whole number in 0…{SEED_MAX}, got {text}")
    return value


def _finite(text: str) -> float:
    """A finite number of either sign (an offset in metres): nan and inf are no position."""
    value = _number(text)
    if not abs(value) < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def _non_negative(text: str) -> float:
    """A finite number ≥ 0 (a radius in metres, a time in seconds, a gain)."""
    value = _number(text)
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number ≥ 0, got {text}")
    return value


def _positive(text: str) -> float:
    """A finite number > 0 (a speed in m/s, an episode's seconds, a foot-contact threshold)."""
    value = _number(text)
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text}")
    return value


def _unit_interval(text: str) -> float:
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return value


def _port(text: str) -> int:
    value = _number(text, int)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is in 1…65535, got {text}")
    return value
