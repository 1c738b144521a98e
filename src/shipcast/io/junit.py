"""JUnit XML of accuracy gates, so a CI system (GitLab, Jenkins, GitHub test reporters) shows each gate
as a test: one ``<testsuite>`` per run (scenario / estimator), one ``<testcase>`` per gate, a
``<failure>`` element when the gate failed, and the gate's line (measured value, bound, rule) as its
``<system-out>``.  A run that could not be gated at all (bad input) may be recorded as one testcase
with an ``<error>``.

Every name and message is made valid XML 1.0 text: a control character (which XML cannot carry, even
escaped) is written as a visible ``\\xNN`` escape, so a plugin's odd name cannot make the file unparseable."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping, Sequence

from ..testbench.scoring.gates import GateReport
from .results import atomic_write_bytes

__all__ = ["junit_xml", "write_junit"]

_UNSAFE = re.compile(r"[^A-Za-z0-9_.\-]+")
#: characters XML 1.0 does not allow (tab, newline and carriage return are allowed)
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def _text(value) -> str:
    """``value`` as XML-safe text: each character XML 1.0 cannot hold as its ``\\xNN``/``\\uNNNN`` escape."""
    return _NOT_XML.sub(lambda m: m.group().encode("unicode_escape", "backslashreplace").decode("ascii"), str(value))


def _classname(suite: str) -> str:
    return "shipcast.gates." + (_UNSAFE.sub("_", suite).strip("_") or "run")


def junit_xml(reports: Sequence[GateReport], *, errors: Mapping[str, str] | None = None,
              name: str = "shipcast gates") -> bytes:
    """The JUnit XML document (UTF-8 bytes) of ``reports``; ``errors`` {suite: one-line message} adds
    a suite with one errored testcase for each run that could not be gated."""
    errors = dict(errors or {})
    root = ET.Element("testsuites", name=_text(name))
    n_tests = n_fail = n_err = 0
    for rep in reports:
        fails = len(rep.failed)
        suite = ET.SubElement(root, "testsuite", name=_text(rep.suite), tests=str(len(rep.results)),
                              failures=str(fails), errors="0", skipped="0")
        for r in rep.results:
            line = _text(r.line())
            case = ET.SubElement(suite, "testcase", classname=_classname(rep.suite), name=_text(r.name), time="0")
            if not r.passed:
                f = ET.SubElement(case, "failure", message=line, type="GateFailure")
                f.text = line
            ET.SubElement(case, "system-out").text = line
        n_tests += len(rep.results)
        n_fail += fails
    for suite_name, msg in errors.items():
        msg = _text(msg)
        suite = ET.SubElement(root, "testsuite", name=_text(suite_name), tests="1", failures="0", errors="1",
                              skipped="0")
        case = ET.SubElement(suite, "testcase", classname=_classname(suite_name), name="gates", time="0")
        e = ET.SubElement(case, "error", message=msg, type="GateError")
        e.text = msg
        n_tests += 1
        n_err += 1
    root.set("tests", str(n_tests))
    root.set("failures", str(n_fail))
    root.set("errors", str(n_err))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_junit(path: str | Path, reports: Sequence[GateReport], *, errors: Mapping[str, str] | None = None,
                name: str = "shipcast gates") -> Path:
    """Write :func:`junit_xml` to ``path`` atomically; returns the path."""
    return atomic_write_bytes(path, junit_xml(reports, errors=errors, name=name))
