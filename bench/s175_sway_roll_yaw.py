"""The S-175 in sway-roll-yaw through ``run_scenario``: the tables of docs/validation_vessel.md, "Database vessels
end to end".

    OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/s175_sway_roll_yaw.py [--duration 1200] [--station-keeping auto|off|PERIOD_S] [--no-slow-states]

The shipped ``s175_hp_jonswap`` scenario (JONSWAP Hs 5 m, ωp 0.56 rad/s, 45°, cos-2s s = 4, dt 0.01 s) switched to
group sway-roll-yaw, channels sway/roll/yaw, noise V = 1e-3 m² (sway), 3e-7 rad² (roll, yaw) per 0.1-s sample;
``--station-keeping``: unset (the vessel's default), ``off`` (the free hull) or a period in s (damping 0.7).
Prints, per DOF over the scored window (t ≥ 200 s): the truth's mean and RMS about it, the filter's RMS error,
σ and error/σ, the raw measurement error, the estimate's mean and its correlation with the truth.
"""

from __future__ import annotations

import argparse
import tomllib
from dataclasses import replace

import numpy as np

from shipcast.io.series_names import named_series
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import scenario_from_dict, scenarios_dir
from shipcast.vessel import get_vessel


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1200.0, help="sea time, s")
    ap.add_argument("--station-keeping", default="auto", help="auto, off or a natural period in s")
    ap.add_argument("--no-slow-states", action="store_true", help="the filter without its slow (low-frequency) states")
    args = ap.parse_args(argv)
    if args.no_slow_states:
        get_vessel("s175").low_frequency_sigma = None  # the registry's one instance, which run_scenario uses
    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    d["vessel"]["group"] = "sway-roll-yaw"
    d["sensors"]["channels"] = ["sway", "roll", "yaw"]
    d["sensors"]["noise"] = {"sway": "1e-3m^2", "roll": "3e-7rad^2", "yaw": "3e-7rad^2"}
    if args.station_keeping == "off":
        d["truth"]["station_keeping"] = False
    elif args.station_keeping != "auto":
        d["truth"]["station_keeping"] = {"period": f"{float(args.station_keeping):g}s"}
    scn = scenario_from_dict(d, source="s175_sway_roll_yaw")
    r = run_scenario(replace(scn, truth=replace(scn.truth, duration_s=args.duration)))
    a, _ = named_series(r)
    sel = a["t"] >= scn.scoring.skip_s
    print(f"station keeping: {r.meta['truth_info'].get('station_keeping')}; timings {r.meta['timings']}")
    print(f"{'':6s}{'truth mean':>12s}{'truth rms':>11s}{'rms err':>10s}{'sigma':>10s}{'err/sig':>9s}{'raw':>10s}"
          f"{'est mean':>10s}{'corr':>7s}")
    for k in ("sway", "roll", "yaw"):
        t_, e_, m_ = a[f"truth.{k}"][sel], a[f"est.{k}"][sel], a[f"meas.{k}"][sel]
        s = r.scores.to_dict()["estimation"][k]
        raw = float(np.sqrt(np.nanmean((m_ - t_) ** 2)))
        print(f"{k:6s}{t_.mean():12.4g}{t_.std():11.4g}{s['rms_error']:10.4g}{s['sigma']:10.4g}{s['ratio']:9.3g}"
              f"{raw:10.4g}{e_.mean():10.4g}{np.corrcoef(t_, e_)[0, 1]:7.3f}")


if __name__ == "__main__":
    main()
