"""The page's babbling section lists the held-out checks of babbling.json beside the twin table."""

import numpy as np

from pipeline.capture import statistics as st
from pipeline.report.stage import twin_table
from tests.conftest import synthetic_rows


def test_the_babbling_section_lists_every_held_out_check_with_both_sides():
    t = np.arange(500)
    sine = np.sin(2 * np.pi * t / 12)[:, None]
    v = 40 * np.repeat(sine, 4, 1) + np.random.default_rng(0).normal(0, 1, (500, 4))
    series = {"u": np.repeat(sine, 4, 1), "q": np.repeat(sine, 4, 1), "v": v, "touch": v[:, 1] > 30,
              "sound": v[:, 1] > 38, "fps": 4.0}
    doc = st.report(series, "rec.mcap", real_rows=synthetic_rows(300).astype(np.float64), real_source="real.mat")
    text = twin_table(doc, "reports/metrics/babbling.json")
    assert "| autocorrelation_lag1.u |" in text and "Held-out checks" in text and "`real.mat`" in text
    for key, e in doc["held_out_checks"].items():
        line = next(x for x in text.splitlines() if x.startswith(f"- {key}:"))
        assert "real " in line and "twin " in line and ("distance" in line or "ratio" in line), line
    # without the real file: each check named, the reason given
    doc = st.report(series, "rec.mcap", real_missing="no file x.mat")
    assert "not available: no file x.mat" in twin_table(doc, "b.json")
    # a babbling.json from before the held-out checks: the table alone
    old = {k: v for k, v in doc.items() if k not in ("held_out_checks",)}
    assert "Held-out checks" not in twin_table(old, "b.json")
