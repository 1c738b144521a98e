"""The outputs README.md shows are the outputs this version prints, so they cannot drift.

The README's blocks are regression snapshots of the command line (they are not validation: the validation
of these numbers is in the gates and the report-table tests). Each line the README shows must be a line
of the command's output with the same words and every number equal to within one unit of its last
printed digit: the number printed is the value rounded to that digit, and one unit leaves room for a
value within round-off of a rounding boundary on another platform; the drift the test exists to catch
(sway 1.034 against 1.038, NEES 3.071 against 3.080) is several units.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from shipcast.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
_NUM = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def _blocks() -> list[str]:
    """The README's fenced code blocks without a language (the ones that show output)."""
    blocks, current, lang = [], None, None
    for line in README.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            if current is None:
                current, lang = [], line[3:].strip()
            else:
                if not lang:
                    blocks.append("\n".join(current))
                current = None
        elif current is not None:
            current.append(line)
    return blocks


def _last_digit(text: str) -> float:
    """One unit of the last printed digit of the number ``text`` (``1.034`` → 0.001, ``12`` → 1)."""
    mant = re.split(r"[eE]", text)[0]
    scale = 10.0 ** -(len(mant.split(".")[1]) if "." in mant else 0)
    return scale * (10.0 ** int(re.split(r"[eE]", text)[1]) if re.search(r"[eE]", text) else 1.0)


def _matches(shown: str, printed: str) -> bool:
    """``printed`` has ``shown``'s words, and its numbers within one unit of the shown last digit."""
    words_shown, words_printed = _NUM.split(shown), _NUM.split(printed)
    if [" ".join(w.split()) for w in words_shown] != [" ".join(w.split()) for w in words_printed]:
        return False
    return all(abs(float(a) - float(b)) <= _last_digit(a) * (1 + 1e-9)
               for a, b in zip(_NUM.findall(shown), _NUM.findall(printed)))


def _check(shown_lines: list[str], printed: str) -> None:
    out = printed.splitlines()
    for line in shown_lines:
        if not line.strip() or line.strip() == "…":
            continue
        assert any(_matches(line, p) for p in out), (
            f"README shows {line.strip()!r}; the command printed none like it:\n{printed}")


def test_number_matching_is_to_the_last_printed_digit():
    assert _matches("sway 1.034 1.057", "sway   1.035  1.057")
    assert not _matches("sway 1.034 1.057", "sway 1.038 1.057")  # the drift the README had
    assert not _matches("sway 1.034", "roll 1.034")
    assert _matches("horizon 3.82 s", "horizon 3.83 s") and not _matches("horizon 3.82 s", "horizon 3.84 s")


@pytest.mark.slow
def test_readme_default_run_table(tmp_path, capsys, monkeypatch):
    """``shipcast run`` (the default case): every line of the README's table, NEES and NIS lines included."""
    block = next(b for b in _blocks() if b.startswith("scenario dd963_sry_ss5_model:"))
    shown = [ln for ln in block.splitlines() if not ln.startswith(("real-time factor", "results in"))]
    assert len(shown) >= 6  # the header, the table, NEES and NIS
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--no-figures"]) == 0
    _check(shown, capsys.readouterr().out)


@pytest.mark.parametrize("command", ["filter", "predict"])
def test_readme_filter_and_predict_lines(command, capsys):
    """The README's ``shipcast filter`` and ``shipcast predict`` lines, run with the arguments it shows."""
    block = next(b for b in _blocks() if "$ .venv/bin/shipcast filter" in b)
    runs: list[tuple[list[str], list[str]]] = []
    for line in block.splitlines():
        if line.startswith("$ "):
            runs.append((shlex.split(line[2:])[1:], []))
        else:
            runs[-1][1].append(line)
    argv, shown = next((a, s) for a, s in runs if a[0] == command)
    assert shown, f"README shows no output of shipcast {command}"
    assert main(argv) == 0
    _check(shown, capsys.readouterr().out)
