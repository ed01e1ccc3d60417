"""Statistical verdicts: the Clopper-Pearson interval, Okamoto's bound and Wald's SPRT against
their definitions, and ``sweep --domain`` end to end on the planted law of test_falsify."""

import json
import math

import numpy as np
import pytest
from scipy.stats import binom

from formation_mj import stats
from formation_mj.cli import main


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (10, 10), (40, 738), (1, 1)])
def test_clopper_pearson_is_the_exact_binomial_interval(k, n):
    lo, hi = stats.clopper_pearson(k, n)
    # its ends are where the binomial tails hold 2.5 % each (or 0 and 1 at the extremes)
    if k > 0:
        assert binom.sf(k - 1, n, lo) == pytest.approx(0.025, rel=1e-6)
    else:
        assert lo == 0.0
    if k < n:
        assert binom.cdf(k, n, hi) == pytest.approx(0.025, rel=1e-6)
    else:
        assert hi == 1.0
    assert lo <= k / n <= hi


def test_okamoto_is_the_chernoff_hoeffding_count():
    assert stats.okamoto(0.05, 0.05) == 738  # the (and UPPAAL SMC's) number
    n = stats.okamoto(0.01, 0.01)
    assert math.log(2 / 0.01) / (2 * 0.01**2) <= n < math.log(2 / 0.01) / (2 * 0.01**2) + 1


def test_sprt_decides_each_side_and_keeps_its_error_rates():
    rng = np.random.default_rng(0)
    wrong = {True: 0, False: 0}
    for truth, p in ((True, 0.97), (False, 0.83)):  # outside [0.85, 0.95]: it must decide right
        for _ in range(400):
            test = stats.SPRT(0.9, 0.05, 0.05)
            while test.decision is None:
                test.add(rng.random() < p)
            wrong[truth] += test.decision != truth
    assert wrong[True] / 400 <= 0.05 and wrong[False] / 400 <= 0.05, wrong
    assert "n/a" in stats.SPRT(0.9, 0.05, 0.05).verdict()


def test_a_domain_sweep_draws_its_points_and_gives_intervals(planted, tmp_path, capsys):
    out = tmp_path / "sw"
    argv = ["sweep", str(planted), "--domain", "30", "--workers", "1", "--out", str(out)]
    main(argv)
    text = capsys.readouterr().out
    assert "95 % CI" in text and "Clopper-Pearson" in text
    record = json.loads((out / "sweep.json").read_text())
    runs = record["runs"]
    assert len(runs) == 30 and len({tuple(r["overrides"]) for r in runs}) == 30
    assert [r["seed"] for r in runs] == list(range(30))
    (agrees,) = [r for r in record["summary"] if r["claim"] == "agrees"]
    assert agrees["interval"] == list(stats.clopper_pearson(agrees["passed"], agrees["runs"]))


def test_a_threshold_stops_as_soon_as_wald_decides(planted, capsys):
    # 'settled' always passes: 'agrees' fails in about 2 %; at P0 = 0.5 both decide within a
    # round or two, long before Okamoto's 738
    argv = ["sweep", str(planted), "--threshold", "0.5", "--workers", "1"]
    main(argv)
    text = capsys.readouterr().out
    assert "P(pass) >= 0.5, decided after" in text
    (line,) = [x for x in text.splitlines() if x.startswith("planted on ideal:")]
    assert int(line.split(": ")[1].split()[0]) < 738


@pytest.mark.parametrize(
    "args, says",
    [
        (["--domain", "10", "--grid", "law.gain=1,2"], "--grid"),
        (["--domain", "10", "--seeds", "4"], "--seeds"),
        (["--epsilon", "0.1"], "--epsilon and --delta go together"),
        (["--epsilon", "1.5", "--delta", "0.1"], "--epsilon"),
    ],
)
def test_bad_domain_sweeps_are_one_line_and_exit_2(planted, capsys, args, says):
    assert main(["sweep", str(planted), *args]) == 2
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1, err
