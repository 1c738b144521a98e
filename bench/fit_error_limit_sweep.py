"""Which filter models of the shipped WAMIT sets the force-fit limit ``max_fit_error`` refuses, and whether a larger
limit moves a model that builds at the default.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/fit_error_limit_sweep.py [--sets fpso,tanker,semisub]
        [--tp 8,9,10,11,12,13] [--headings 0,-45,-90] [--limits 0.2,0.25,0.3] [--json OUT]

Per set, peak period, report heading and group (heave-pitch, sway-roll-yaw), the filter model is built as the run
of ``bench/vessel_wamit_end_to_end.py --run`` builds it (the vessel file of that script, its station keeping,
JONSWAP γ 3.3, Hs 3.5 m, zero speed) but with hydro "constant" and no cache: the limit decides only the force fits,
which do not depend on ``hydro`` (the radiation states are fitted from A and B alone), so a model whose constant
form is bit-identical at two limits is so with radiation states too.  Each build prints "refused" (the FitError's
DOF and its error) or each force's order, fit kind and in-band error, and a sha256 of the model's matrices (A, G,
W, C); a limit that builds a model the default refuses, or gives another hash, is marked.  A model that builds at
the first limit is built again at the others only when one of the errors its build held against the limit (the
limit is passed as a float that records what it is compared with) lies between the limits; otherwise every
comparison with the limit comes out the same, and so does the model ("same path").
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from vessel_wamit_end_to_end import ROLL_DAMPING, vessel_file  # noqa: E402

from shipcast.models.database import database_model as dm  # noqa: E402
from shipcast.models.database import force_fit as ff  # noqa: E402
from shipcast.models.database import force_spectrum_fit as fsf  # noqa: E402
from shipcast.models.database.force_fit import band_error  # noqa: E402
from shipcast.vessel.registry import vessel_from_file  # noqa: E402

GROUPS = ("heave-pitch", "sway-roll-yaw")


def model_hash(model) -> str:
    h = hashlib.sha256()
    for name in ("A", "B", "C", "D", "G", "W", "Q"):
        a = getattr(model, name, None)
        if isinstance(a, np.ndarray):
            h.update(name.encode())
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


class _Limit(float):
    """A limit that records every value compared with it (Python floats defer to a subclass's reflected operator),
    so a build tells which errors were held against ``max_fit_error``."""
    seen: list[float]

    def _cmp(op):
        def f(self, other):
            self.seen.append(float(other))
            return getattr(float, op)(self, other)
        return f

    __le__, __lt__, __ge__, __gt__ = _cmp("__le__"), _cmp("__lt__"), _cmp("__ge__"), _cmp("__gt__")


def _memoised(fn):
    """``fit_force_rao`` remembered by its arguments' bytes: it is deterministic (its docstring), so the builds of
    one case at other limits repeat the fits their paths share at no cost, and give the same bits."""
    memo = {}

    def key(v):
        return (v.dtype.str, v.shape, v.tobytes()) if isinstance(v, np.ndarray) else repr(v)

    def wrapped(*args, **kw):
        k = (tuple(key(a) for a in args), tuple(sorted((n, key(v)) for n, v in kw.items())))
        if k not in memo:
            memo[k] = fn(*args, **kw)
        return memo[k]
    return wrapped


ff.fit_force_rao = fsf.fit_force_rao = _memoised(ff.fit_force_rao)


def build(db, *, group, tp, heading_deg, limit):
    in_band = {}
    orig = dm._choose_order
    lim = _Limit(limit)
    lim.seen = []

    def spy(fit_one, **kw):  # the in-band error of each force's chosen fit, as the model carries it
        order, res, why = orig(fit_one, **kw)
        in_band[getattr(fit_one, "keywords", {}).get("dof", "?")] = band_error(res[0], kw["we_fit"], kw["F"], kw["Sfit"])
        return order, res, why

    dm._choose_order = spy
    try:
        model, rep = dm.build_database_model(db, group=group, heading=math.radians(heading_deg), hs=3.5,
                                             wm=2 * math.pi / tp, spectrum="jonswap", gamma=3.3, hydro="constant",
                                             max_fit_error=lim)
    except dm.FitError as exc:
        return {"built": False, "dof": exc.dof, "why": str(exc)[-300:], "seen": lim.seen}
    finally:
        dm._choose_order = orig
    forces = {f.dof: dict(order=f.order, status=f.status, weighted=f.weighted_error, in_band=in_band.get(f.dof))
              for f in rep.forces if f.status != "not-excited"}
    return {"built": True, "hash": model_hash(model), "forces": forces, "seen": lim.seen}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="fpso,tanker,semisub")
    ap.add_argument("--tp", default="8,9,10,11,12,13", help="peak periods, s")
    ap.add_argument("--headings", default="-90,-45,0", help="report headings, deg")
    ap.add_argument("--groups", default="sway-roll-yaw,heave-pitch")
    ap.add_argument("--limits", default="0.2,0.3", help="max_fit_error values, the first the reference")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    limits = [float(x) for x in a.limits.split(",")]
    variants = [("limit", lim) for lim in limits]  # the reference first
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.sets.split(","):
            vf = vessel_file(name, Path(tmp), roll_damping_ratio=ROLL_DAMPING.get(name))
            v = vessel_from_file(vf)
            for group in a.groups.split(","):
                db = v._held_database(v.station_keeping(group, speed_m_s=0.0))
                for hd in (float(x) for x in a.headings.split(",")):
                    for tp in (float(x) for x in a.tp.split(",")):
                        row = {"set": name, "group": group, "tp": tp, "heading": hd, "by_limit": {}}
                        for rule, lim in variants:
                            ref = row["by_limit"].get(variants[0])
                            if (ref is not None and rule == variants[0][0] and ref["built"]
                                    and not any(min(lim, variants[0][1]) < e <= max(lim, variants[0][1])
                                                for e in ref["seen"])):
                                # no error between the limits: the same path, the same model (module docstring)
                                row["by_limit"][(rule, lim)] = dict(ref, wall_s=0.0, same_path=True)
                                continue
                            t0 = time.perf_counter()
                            r = build(db, group=group, tp=tp, heading_deg=hd, limit=lim)
                            r["wall_s"] = time.perf_counter() - t0
                            row["by_limit"][(rule, lim)] = r
                        ref = row["by_limit"][variants[0]]
                        marks = []
                        for v_ in variants[1:]:
                            r = row["by_limit"][v_]
                            if r["built"] and not ref["built"]:
                                marks.append(f"NEW at {v_[1]:g}")
                            elif r["built"] and r["hash"] != ref["hash"]:
                                marks.append(f"MOVED at {v_[1]:g}")
                        def desc(r):
                            if not r["built"]:
                                return f"refused ({r['dof']}: ...{r['why'][-110:]})"
                            if r.get("same_path"):
                                return "same path"
                            return r["hash"] + " " + ", ".join(
                                f"{d} o{f['order']} {f['status']} in-band {100 * f['in_band']:.1f}% w {100 * f['weighted']:.1f}%"
                                for d, f in r["forces"].items())
                        print(f"{name} {group} Tp {tp:g} φ {hd:g}: " + " | ".join(
                            f"[{lim[1]:g}] {desc(row['by_limit'][lim])} ({row['by_limit'][lim]['wall_s']:.0f} s)"
                            for lim in variants) + ("  <<< " + "; ".join(marks) if marks else ""), flush=True)
                        out.append(row)
    if a.json:
        Path(a.json).write_text(json.dumps([dict(r, by_limit={f"{k[1]:g}": v for k, v in r["by_limit"].items()}) for r in out],
                                         indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
