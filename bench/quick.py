"""The benches' shared ``--quick`` option: a smoke run with tiny settings (the suite runs every
bench that way, ``tests/test_bench_quick.py``); options given explicitly still win."""

from __future__ import annotations

import argparse


def parse_args(parser: argparse.ArgumentParser, quick: dict,
               what: str = "a smoke run") -> argparse.Namespace:
    """Add ``--quick`` (the defaults ``quick``) to ``parser`` and parse the command line."""
    parser.add_argument("--quick", action="store_true",
                        help=f"{what} ({quick}); given options still win")
    args = parser.parse_args()
    if args.quick:
        parser.set_defaults(**quick)
        args = parser.parse_args()
    return args
