"""Write the WAMIT files tanker.1, tanker.3 and tanker.4 of this folder from tanker_out_extract.txt.

The MSS tanker's WAMIT run left no .1 file (its fort.1 is an error message); its added mass, damping,
exciting forces and RAOs exist only as printed in tanker.out.  tanker_out_extract.txt holds those numbers
as tanker.out prints them (see README.md for how they were taken and checked), one per line:

    period PER [kL]                  a block's header (PER -1: omega = 0, PER 0: omega = infinity)
    a I J A                          added mass at PER -1 and 0
    ab I J A B                       added mass and damping at a finite period
    diff BETA I MOD PHA              diffraction exciting force (PHA in whole degrees, as printed)
    rao BETA I MOD PHA               response amplitude operator (likewise)

and this script writes them in WAMIT's own file layouts (User Manual, ch. 4): ``PER I J A [B]`` (.1),
``PER BETA I MOD PHA RE IM`` (.3 and .4), with RE, IM = MOD cos PHA, MOD sin PHA.  Run it from anywhere:

    python tests/data/wamit/tanker/build_set.py [--check]

``--check`` writes nothing and exits 1 when a file here differs from what the extract gives.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def parse(text: str) -> tuple[list, dict, dict]:
    """(blocks [(PER, [(I, J, A, B or None)])], {(PER, BETA, I): (MOD, PHA)} forces, same for RAOs)."""
    blocks, diff, rao = [], {}, {}
    per = None
    for n, line in enumerate(text.splitlines(), 1):
        f = line.split()
        if not f or f[0].startswith("#"):
            continue
        kind = f[0]
        if kind == "period":
            per = f[1]
            blocks.append((per, []))
        elif kind in ("a", "ab"):
            i, j = int(f[1]), int(f[2])
            blocks[-1][1].append((i, j, f[3], f[4] if kind == "ab" else None))
        elif kind in ("diff", "rao"):
            key = (per, int(f[1]), int(f[2]))
            (diff if kind == "diff" else rao)[key] = (f[3], int(f[4]))
        else:
            raise SystemExit(f"tanker_out_extract.txt line {n}: unknown record {kind!r}")
    return blocks, diff, rao


def per_field(per: str) -> str:
    return f"{float(per):14.6E}"


def files(text: str) -> dict[str, str]:
    blocks, diff, rao = parse(text)
    one = []
    for per, rows in blocks:
        for i, j, a, b in rows:
            one.append(f"{per_field(per)}{i:6d}{j:6d}  {float(a):14.6E}" + ("" if b is None else f"  {float(b):14.6E}"))
    out = {"tanker.1": "\n".join(one) + "\n"}
    for name, table in (("tanker.3", diff), ("tanker.4", rao)):
        lines = []
        for (per, beta, i), (mod, pha) in sorted(table.items(), key=lambda kv: (float(kv[0][0]), kv[0][1], kv[0][2])):
            x = float(mod)
            re, im = x * math.cos(math.radians(pha)), x * math.sin(math.radians(pha))
            lines.append(f"{per_field(per)}{float(beta):14.6E}{i:6d}{x:14.6E}{float(pha):14.6E}{re:14.6E}{im:14.6E}")
        out[name] = "\n".join(lines) + "\n"
    return out


def main(argv: list[str]) -> int:
    text = (HERE / "tanker_out_extract.txt").read_text()
    want = files(text)
    if "--check" in argv:
        bad = [n for n, t in want.items() if not (HERE / n).is_file() or (HERE / n).read_text() != t]
        for n in bad:
            print(f"{n} differs from what tanker_out_extract.txt gives")
        return 1 if bad else 0
    for n, t in want.items():
        (HERE / n).write_text(t)
        print(f"wrote {n}: {t.count(chr(10))} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
