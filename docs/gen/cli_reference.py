"""The command-line reference, generated from shipcast's own argparse parsers.

    python docs/gen/cli_reference.py            # print the Markdown

The mkdocs hook (``docs/gen/hooks.py``) puts the output into ``reference/cli.md`` at build time, so the page
is the parser: a new option, a changed default or a new sub-command appears without an edit to the docs.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# usage lines wrapped at a fixed width, whatever the terminal of the build
os.environ["COLUMNS"] = "100"


def _cell(text: str) -> str:
    """Text for one Markdown table cell: one line, pipes escaped, ``<name>`` shown (not read as HTML)."""
    parts = " ".join(str(text).split()).replace("|", "\\|").split("`")
    parts[::2] = [p.replace("<", "&lt;").replace(">", "&gt;") for p in parts[::2]]  # outside code spans
    return "`".join(parts)


def _subparsers(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, one-line help, parser) of each sub-command of ``parser``, in the order ``--help`` lists them."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                out.append((name, helps.get(name, ""), sub))
    return out


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.choices is not None:
        return " \\| ".join(f"`{c}`" for c in action.choices)
    if action.metavar is not None:
        metavar = action.metavar if isinstance(action.metavar, str) else " ".join(action.metavar)
        return f"`{metavar}`"
    return f"`{action.dest.upper()}`"


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help:
        return ""
    formatter = parser._get_formatter()
    return _cell(formatter._expand_help(action))  # %(default)s and the like, as --help prints them


def _arguments_table(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) or action.help == argparse.SUPPRESS:
            continue
        name = ", ".join(f"`{s}`" for s in action.option_strings) if action.option_strings else f"`{action.dest}`"
        if not action.option_strings:
            name += " (positional)"
        rows.append(f"| {name} | {_value(action)} | {_help(parser, action)} |")
    if not rows:
        return []
    return ["| argument | value | meaning (and default, as `--help` shows it) |", "|---|---|---|", *rows, ""]


def _command(parser: argparse.ArgumentParser, words: list[str], summary: str, level: int) -> list[str]:
    title = " ".join(words)
    anchor = "-".join(words)
    lines = [f"{'#' * level} `{title}` {{#{anchor}}}", ""]
    if summary:
        lines += [summary[0].upper() + summary[1:] + ".", ""]
    lines += ["```text", parser.format_usage().strip(), "```", ""]
    description = (parser.description or "").strip()
    if description and description.rstrip(".") != summary.rstrip("."):
        lines += ["```text", description, "```", ""]
    lines += _arguments_table(parser)
    for name, helptext, sub in _subparsers(parser):
        lines += _command(sub, [*words, name], helptext, level + 1)
    return lines


def markdown(level: int = 2) -> str:
    """The whole reference as Markdown, headings from ``level`` down."""
    if str(ROOT / "src") not in sys.path:
        sys.path.insert(0, str(ROOT / "src"))
    from shipcast.cli import build_parser

    parser = build_parser()
    lines = []
    lines += ["The top-level options come before the sub-command (`shipcast -v run`).", ""]
    lines += _arguments_table(parser)
    lines += ["| command | what it does |", "|---|---|"]
    for name, helptext, _ in _subparsers(parser):
        lines.append(f"| [`shipcast {name}`](#shipcast-{name}) | {_cell(helptext)} |")
    lines.append("")
    for name, helptext, sub in _subparsers(parser):
        lines += _command(sub, ["shipcast", name], helptext, level)
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown())
