"""The user guide: no lab notebook in docs/, generated references in step with the code, a strict mkdocs build."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GEN = DOCS / "gen"

#: what belongs in commit messages and notes/, never in the guide (each pattern with an example it must catch)
FORBIDDEN = {
    "a commit hash": (re.compile(r"\b[0-9a-f]{40}\b"), "measured at " + "0123456789abcdef" * 2 + "01234567"),
    "a machine load": (re.compile(r"load average", re.I), "(Load average 3.1)"),
    "a session": (re.compile(r"this session", re.I), "measured in this session"),
    "a branch": (re.compile(r"this branch", re.I), "on this branch"),
    "an issue number": (re.compile(r"\(issue #?\d+\)", re.I), "the gate (issue 13)"),
}
TEXT_SUFFIXES = {".md", ".py", ".toml", ".yml", ".yaml", ".txt", ".css", ".js", ".html"}


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, GEN / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("what", sorted(FORBIDDEN))
def test_the_patterns_catch_their_examples(what):
    pattern, example = FORBIDDEN[what]
    assert pattern.search(example), f"the {what} pattern misses its own example {example!r}"


def test_docs_hold_no_lab_notebook():
    found = []
    for path in sorted(DOCS.rglob("*")):
        if not path.is_file() or path.suffix not in TEXT_SUFFIXES:
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for what, (pattern, _) in FORBIDDEN.items():
                if pattern.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {what}: {line.strip()[:100]}")
    assert not found, "docs/ is the user guide; move these to notes/:\n" + "\n".join(found)


def test_scenario_reference_covers_every_key_the_parser_allows():
    ref = _load("scenario_reference")
    text = ref.markdown()
    for key in ("`file`", "`kind`", "`knows`", "`false_safe`", "`station_keeping`", "`directions`"):
        assert key in text
    for heading in ("`[vessel]`", "`[estimator]`", "`[gates]`", "`[[truth.sea.changes]]`", "`[predictor.deck_point]`"):
        assert heading in text


def test_scenario_reference_refuses_a_missing_or_stale_description():
    ref = _load("scenario_reference")
    import tomllib

    described = tomllib.loads(ref.KEYS_FILE.read_text(encoding="utf-8"))
    sections = ref.survey()
    missing = {k: dict(v) for k, v in described.items()}
    del missing["vessel"]["file"]
    with pytest.raises(ref.ReferenceError, match=r"\[vessel\] file: the parser allows it"):
        ref.check(sections, missing)
    stale = {k: dict(v) for k, v in described.items()}
    stale["truth"]["speeed"] = "a misspelt key"
    with pytest.raises(ref.ReferenceError, match=r"\[truth\] speeed: described, but the parser does not allow it"):
        ref.check(sections, stale)


def test_cli_reference_lists_every_sub_command():
    ref = _load("cli_reference")
    sys.path.insert(0, str(ROOT / "src"))
    from shipcast.cli import build_parser

    text = ref.markdown()
    for name, _, sub in ref._subparsers(build_parser()):
        assert f"## `shipcast {name}`" in text
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in text, f"shipcast {name} {option} is missing from the CLI reference"


def _have_mkdocs() -> bool:
    return all(importlib.util.find_spec(m) is not None for m in ("mkdocs", "material", "mkdocstrings_handlers"))


@pytest.mark.slow  # 8 s on an idle 2-core machine, 35 s under load: the whole guide, API pages and report tables
@pytest.mark.skipif(not _have_mkdocs(), reason="mkdocs, mkdocs-material and mkdocstrings[python] not installed "
                    "(pip install '.[docs]')")
def test_mkdocs_strict_build(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]),
               SHIPCAST_CACHE=str(tmp_path / "cache"), NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(ROOT / "mkdocs.yml"),
                           "-d", str(tmp_path / "site")], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    for page in ("reference/cli/index.html", "reference/scenario/index.html", "reference/api/index.html",
                 "validation/index.html", "tutorial/estimator/index.html"):
        assert (tmp_path / "site" / page).is_file(), page
    estimator = re.sub(r"<[^>]+>", "", (tmp_path / "site" / "tutorial/estimator/index.html").read_text(encoding="utf-8"))
    assert "class Smoother" in estimator  # examples/my_estimator.py included, not copied


def _toml_blocks():
    for path in sorted(DOCS.rglob("*.md")):
        for m in re.finditer(r"```toml\n(.*?)```", path.read_text(encoding="utf-8"), re.S):
            yield path.relative_to(ROOT), m.group(1)


def test_the_guide_s_scenario_and_gate_snippets_parse():
    import tomllib

    parse = _load("scenario_reference")._parser()
    parse_gates = parse.__globals__["parse_gates"]  # what the scenario parser itself checks [gates] with
    scenarios = gates = 0
    for path, block in _toml_blocks():
        data = tomllib.loads(block)
        if "truth" in data:  # a whole scenario
            parse(data, source=str(path))
            scenarios += 1
        elif "gates" in data and len(data) == 1:
            parse_gates(data["gates"], source=str(path))
            gates += 1
    assert scenarios >= 1 and gates >= 1, (scenarios, gates)


#: a dotted name the guide or the README shows in backticks, e.g. `shipcast.testbench.scoring.gates` or
#: `shipcast.estimation.online.OnlinePredictor(...)`
_DOTTED = re.compile(r"`(shipcast(?:\.[A-Za-z_][A-Za-z0-9_]*)+)")


def _resolves(dotted: str) -> bool:
    """A module, or an attribute of the longest importable module prefix, chained (``pkg.mod.Class.method``)."""
    import importlib
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_the_guide_names_only_modules_and_objects_that_exist():
    files = [ROOT / "README.md", *sorted(p for p in DOCS.rglob("*.md") if GEN not in p.parents)]
    missing = sorted({f"{p.relative_to(ROOT)}: {name}" for p in files
                      for name in _DOTTED.findall(p.read_text(encoding="utf-8")) if not _resolves(name)})
    assert missing == []


def test_the_name_check_catches_a_stale_path():
    assert _resolves("shipcast.testbench.scoring.gates.parse_gates")
    assert not _resolves("shipcast.testbench.gates")
    assert not _resolves("shipcast.estimation.OnlinePredictorX")
