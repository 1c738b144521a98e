"""Help text shared by the sub-commands: defaults shown, descriptions kept as written, no RST markup."""

from __future__ import annotations

import argparse
import re

__all__ = ["HelpFormatter", "description_of", "plain"]


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows each option's default (``(default: 30s)``) and keeps the description's paragraphs."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "%(default)" in text or action.default in (None, False, argparse.SUPPRESS) or action.nargs == 0:
            return text
        return super()._get_help_string(action)


def plain(text: str) -> str:
    """``text`` without reStructuredText markup: ````x```` → x, ``:func:`x``` → x, ``*x*`` → x."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    text = text.replace("``", "")
    text = re.sub(r"(?<![\w*])\*([^*\s][^*]*)\*(?![\w*])", r"\1", text)
    return text


def description_of(doc: str | None) -> str:
    """A sub-command's description from its module docstring: the whole text, markup removed.
    Never empty (an empty description would print an empty header)."""
    text = plain(doc or "").strip()
    return text or "(no description)"
