"""The identified model's robustness to its fit window: fitted on 500 s or on 600 s of a measured record, scored on
the same later samples (from 600 s), paired sample by sample as ``shipcast compare --log`` pairs estimators.

The claim (the identified model's robustness criterion): every channel and horizon changes by less than 2 paired
standard errors.  The tolerance is the criterion itself: 2 SE of the paired difference, the SE from the paired
series' autocovariance (shipcast.testbench.campaign.compare.paired_differences), so a change within it cannot be
told from the sampling noise of the scored window.  Fixed setting: the estimator's defaults.
"""

from pathlib import Path

import pytest

from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_compare import compare_log
from shipcast.testbench.replay.log_replay import horizons_on_clock

DATA = Path(__file__).parent / "data" / "measured"
RECORDS = {
    "buoy": ("waverider_00-01h.csv", "t=time_s,heave=heave_m,north=north_m,west=west_m"),
    "semi-sub": ("semisub_run1_3000.csv", "t=sample,heave=heave,wave=wave_probe"),
}


def window_changes(record):
    fname, columns = RECORDS[record]
    log = read_log(DATA / fname, columns=columns)
    h, _ = horizons_on_clock(log, (2.0, 5.0, 10.0))
    comp = compare_log(log, ["fit500", "fit600"], horizons_s=h, score_from_s=600.0,
                       kinds={"fit500": "identified", "fit600": "identified"},
                       params={"fit500": {"fit_until": 500.0}, "fit600": {"fit_until": 600.0}})
    return {(c, hh): d for hh, per in comp.paired["fit500"]["fit600"]["prediction"].items() for c, d in per.items()}


@pytest.mark.slow
@pytest.mark.parametrize("record", sorted(RECORDS))
@pytest.mark.xfail(strict=True, reason="measured (bench/identified_window.py): with the defaults the 500-s and 600-s fits "
                   "differ by up to 9.9 paired SE on the buoy (north 2.3 s: -0.037 +- 0.004) and 6.3 on the semi-sub "
                   "(wave 5 s: +0.010 +- 0.002); fixed-order, heavier-ridge and Minnesota-type settings stay above "
                   "2 SE on one record or the other (notes/measured_motions.md)")
def test_fit_on_500_or_600_s_changes_every_score_by_less_than_two_paired_se(record):
    changes = window_changes(record)
    assert len(changes) >= 6
    bad = {k: (round(d.diff, 4), round(d.se, 4)) for k, d in changes.items() if not abs(d.diff) < 2.0 * d.se}
    assert not bad, bad
