"""The ``shipcast`` command line.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``; the function it sets as ``func`` returns an exit status.
Errors the user can fix (bad parameters, bad files) are ``ValueError``s: they are
printed as one line and exit with status 2, without a traceback.
"""

from __future__ import annotations

import os

# One BLAS/OpenMP thread unless the user sets otherwise, before anything imports numpy: every
# matrix shipcast multiplies is at most 16x16 or N x 16, so BLAS threads buy nothing, and on a
# busy machine their spinning made a run several times slower (bench/bench_pipeline.py
# --blas-threads: predict + score of a 600 s run 3.04 s with the default threads under load,
# 0.052 s with one; docs/validation_bench.md).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402

#: sub-command modules, in the order ``--help`` lists them
_COMMANDS = ("model", "tables", "filter", "predict", "run", "compare", "gate", "vessel", "stream", "replay")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="shipcast", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    # bad arguments are one line and exit status 2, like the commands' ValueErrors (no usage dump)
    parser.error = lambda message: parser.exit(2, f"{parser.prog}: error: {message}\n")  # type: ignore[method-assign]
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMANDS:
        importlib.import_module(f"shipcast.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING - 10 * args.verbose, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f"shipcast {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"shipcast {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (``shipcast model --json | head``): not an error of ours, no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
