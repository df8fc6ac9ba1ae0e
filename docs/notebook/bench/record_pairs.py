"""The ``records.json DATA`` arguments of the bench's label analyses (``coverage_funnel``,
``support_replay``, ``appearance_labels``): a finished run's records and the dataset folder
its stream was drawn from, repeated.

    ap = argparse.ArgumentParser(...)
    add_record_pairs(ap)
    args = ap.parse_args()
    for records, data in record_pairs(ap, args):
        ...

A missing file or folder is an argument error naming it, before any work starts.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_record_pairs(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("pairs", nargs="+", help="records.json DATA, repeated")


def record_pairs(ap: argparse.ArgumentParser, args: argparse.Namespace) -> list[tuple[str, str]]:
    """The (records.json, DATA) pairs of ``args.pairs``, checked: an odd count, a records
    file that is not there or a dataset folder without ``ossid_dataset.json`` exits through
    ``ap.error`` naming it."""
    if len(args.pairs) % 2:
        ap.error("give records.json and its DATA folder in pairs")
    pairs = list(zip(args.pairs[::2], args.pairs[1::2]))
    for records, data in pairs:
        if not Path(records).is_file():
            ap.error(f"{records}: no such records file (a finished run's records.json)")
        if not (Path(data) / "ossid_dataset.json").is_file():
            ap.error(f"{data}: not a dataset folder (no ossid_dataset.json)")
    return pairs
