"""The shipcast command line: the report's ship-motion models, filters and predictors, and the MuJoCo testbench.

Each sub-command lives in its own module and exposes register(subparsers); the function it sets as func
returns an exit status.  The modules by subject: ``report/`` (model, tables, filter, predict: the report's
method), ``runs/`` (run, scenarios, compare, gate, sweep: the testbench), ``data/`` (vessel, stream, replay:
the user's own files and measurements); the shared checks, help formatting and progress beside them.
Errors the user can fix (bad parameters, bad files: ShipcastError and the other ValueErrors, and
the operating system's errors on the files named) are printed as one line and exit with status 2,
without a traceback.
"""

from __future__ import annotations

import os

# One BLAS/OpenMP thread unless the user sets otherwise, before anything imports numpy: every
# matrix shipcast multiplies is at most 16x16 or N x 16, so BLAS threads buy nothing, and on a
# busy machine their spinning made a run several times slower (bench/bench_pipeline.py
# --blas-threads: predict + score of a 600 s run 3.04 s with the default threads under load,
# 0.052 s with one; notes/validation_bench.md).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402

from ..lazy import install_module_aliases  # noqa: E402

#: each sub-command and its module (relative to this package), in the order ``--help`` lists them
_COMMANDS = {"model": "report.model", "tables": "report.tables", "filter": "report.filter",
             "predict": "report.predict", "run": "runs.run", "scenarios": "runs.scenarios", "compare": "runs.compare",
             "gate": "runs.gate", "vessel": "data.vessel", "sweep": "runs.sweep", "stream": "data.stream",
             "replay": "data.replay"}

#: the module paths of the flat layout, which docs, bench/ and users' scripts may name, and the module that holds
#: their code now (``import`` gives that module itself)
MOVED_MODULES = {f"{__name__}.{name}": f"{__name__}.{module}" for name, module in _COMMANDS.items()}
install_module_aliases(MOVED_MODULES)


def _version() -> str:
    import importlib.metadata as md

    try:
        return md.version("shipcast")
    except md.PackageNotFoundError:  # pragma: no cover - running from a source tree without metadata
        return "unknown"


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole command line, or with ``only`` the one sub-command named (what :func:`main` builds
    when the command line names one: each sub-command module imports its own stack — MuJoCo, the
    testbench, statsmodels — and ``shipcast stream`` should not pay ~1.5 CPU-s of imports for the others)."""
    from .help import HelpFormatter

    parser = argparse.ArgumentParser(prog="shipcast", description=__doc__.splitlines()[0],
                                     formatter_class=HelpFormatter)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("--version", action="version", version=f"shipcast {_version()}")
    # bad arguments are one line and exit status 2, like the commands' ValueErrors (no usage dump)
    parser.error = lambda message: parser.exit(2, f"{parser.prog}: error: {message}\n")  # type: ignore[method-assign]
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in ((only,) if only in _COMMANDS else _COMMANDS):
        importlib.import_module(f"{__name__}.{_COMMANDS[name]}").register(sub)
    _uniform_help(parser)
    return parser


def _uniform_help(parser: argparse.ArgumentParser) -> None:
    """Every sub-command (nested ones too): a description (its one-line help when it has none), no RST
    markup, and its defaults shown (:class:`shipcast.cli.help.HelpFormatter`)."""
    from .help import HelpFormatter, plain

    for action in parser._actions:
        if not isinstance(action, argparse._SubParsersAction):
            continue
        helps = {a.dest: a.help for a in action._choices_actions}
        for name, p in action.choices.items():
            p.description = plain(p.description or helps.get(name) or name)
            p.formatter_class = HelpFormatter
            p.error = _one_line_error(p)  # type: ignore[method-assign]
            _uniform_help(p)


def _one_line_error(p: argparse.ArgumentParser):
    def error(message: str):
        hint = " (a value starting with '-' needs '=', e.g. --hs=-1ft)" if "expected one argument" in message else ""
        p.exit(2, f"{p.prog}: error: {message}{hint}\n")
    return error


def _named_command(argv: list[str]) -> str | None:
    """The sub-command ``argv`` names, when only top-level flags (``-v``) come before it."""
    for token in argv:
        if token in _COMMANDS:
            return token
        if not token.startswith("-") or token in ("-h", "--help", "--version"):
            return None
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(only=_named_command(argv))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING - 10 * args.verbose, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        # the reader went away (``shipcast model --json | head``): not an error of ours, no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except (ValueError, OSError) as exc:  # ShipcastError is a ValueError; OSError: a file named on the line
        print(f"shipcast {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        print(f"shipcast {args.command}: error: out of memory ({_one_line(exc)}); lower the duration or sizes",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"shipcast {args.command}: interrupted", file=sys.stderr)
        return 130

def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line; an OSError as 'PATH: problem'."""
    if isinstance(exc, OSError) and not isinstance(exc, ValueError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        text = f"{where}{exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
