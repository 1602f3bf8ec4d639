"""Flags that were renamed (one name per concept across the scripts): the old one stops with a line
naming the new. Without torch, so that deploy.py's parser uses it too."""

import argparse
import sys


class RenamedFlag(argparse.Action):
    """A flag that was renamed: using it stops with a one-line error naming the new one."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help=argparse.SUPPRESS, **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        sys.exit(f"error: {option_string} is now {self.new} (one name per concept across the scripts)")


def add_renamed(parser: argparse.ArgumentParser, old: str, new: str):
    """`old` on `parser` as a RenamedFlag pointing at `new` (its value, if any, is an unknown argument)."""
    parser.add_argument(old, action=RenamedFlag, new=new, dest=f"renamed_{old.lstrip('-')}")
