"""The ``ossid`` command line: generate, preview, demo."""

from __future__ import annotations

import argparse
import logging
import sys

from ossid.cli.adapt import add_adapt_commands
from ossid.cli.analyze import add_analyze_commands
from ossid.cli.common import PROJECT_ERRORS, USER_ERRORS
from ossid.cli.demo import add_demo_command
from ossid.cli.detector import add_detector_commands
from ossid.cli.experiment import add_experiment_command
from ossid.cli.generate import add_generate_commands
from ossid.cli.pose import add_pose_commands


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ossid", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    add_generate_commands(sub)
    add_detector_commands(sub)
    add_pose_commands(sub)
    add_adapt_commands(sub)
    add_experiment_command(sub)
    add_demo_command(sub)
    add_analyze_commands(sub)

    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    # key=value overrides may come before or after options: collect the stray ones.
    args, unknown = parser.parse_known_args(argv)
    stray = [u for u in unknown if u.startswith("-") or "=" not in u]
    if stray:
        parser.error(f"unrecognized arguments: {' '.join(stray)}")
    if unknown:
        if not hasattr(args, "overrides"):
            parser.error(f"'{args.command}' takes no key=value overrides: {' '.join(unknown)}")
        args.overrides = list(args.overrides) + unknown
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return args.func(args)
    except USER_ERRORS as err:
        if args.verbose:
            logging.getLogger(__name__).exception("%s failed", args.command)
        hint = "" if args.verbose or isinstance(err, PROJECT_ERRORS) else " (-v: traceback)"
        print(f"error: {err}{hint}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: re-run the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
