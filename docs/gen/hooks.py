"""mkdocs hook: the reference pages are generated from the code at every build.

A page holds a marker line where generated Markdown goes:

* ``<!-- generated: cli -->`` — the command line, from the argparse parsers (:mod:`cli_reference`);
* ``<!-- generated: scenario-keys -->`` — every key of the scenario file, from the parser (:mod:`scenario_reference`);
* ``<!-- generated: api PACKAGE -->`` — one mkdocstrings block per public name of ``PACKAGE`` (its ``__all__``),
  each pointed at the module that defines it now, so the page follows modules that move;
* ``<!-- generated: report-tables -->`` — the report's tables recomputed (``bench/make_validation_doc.py``).

Any failure (a parser and its description out of step, an import error) stops the build.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
for p in (str(HERE), str(ROOT / "src")):
    if p not in sys.path:
        sys.path.insert(0, p)

import cli_reference  # noqa: E402
import scenario_reference  # noqa: E402

_MARKER = re.compile(r"^<!-- generated: (?P<what>[a-z-]+)(?: (?P<arg>[\w.]+))? -->$", re.M)
_cache: dict[tuple, str] = {}


def api_markdown(package: str, level: int = 2) -> str:
    """A mkdocstrings block per public name of ``package``, under its public name."""
    pkg = importlib.import_module(package)
    names = getattr(pkg, "__all__", None)
    if not names:
        raise RuntimeError(f"{package} has no __all__: the API page lists a package's public names")
    lines = []
    for name in names:
        if name.startswith("_"):
            continue
        obj = getattr(pkg, name)
        if inspect.ismodule(obj):
            lines += [f"{'#' * level} `{package}.{name}`", "", f"The module `{obj.__name__}`.", ""]
            continue
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue  # constants: documented where they are used
        where = f"{obj.__module__}.{obj.__qualname__}"
        lines += [f"{'#' * level} `{package}.{name}` {{#{package}.{name}}}", "",
                  f"::: {where}", "    options:", "      show_root_heading: false", "      show_root_toc_entry: false",
                  f"      heading_level: {level + 1}", ""]
    return "\n".join(lines)


def _report_tables() -> str:
    spec = importlib.util.spec_from_file_location("make_validation_doc", ROOT / "bench" / "make_validation_doc.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.tables_markdown(level=3)


def _generate(what: str, arg: str | None) -> str:
    key = (what, arg)
    if key not in _cache:
        if what == "cli":
            _cache[key] = cli_reference.markdown(level=2)
        elif what == "scenario-keys":
            _cache[key] = scenario_reference.markdown(level=2)
        elif what == "api" and arg:
            _cache[key] = api_markdown(arg, level=2)
        elif what == "report-tables":
            _cache[key] = _report_tables()
        else:
            raise ValueError(f"unknown generated block {what!r} {arg!r}")
    return _cache[key]


def on_page_markdown(markdown: str, page, config, files) -> str:
    return _MARKER.sub(lambda m: _generate(m.group("what"), m.group("arg")), markdown)
