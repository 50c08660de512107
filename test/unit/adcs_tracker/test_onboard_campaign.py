"""adcs_tracker.onboard_campaign and the per-run sensor parameters it flies: a run does not depend on the
chunk it is in, each run's units carry their own dispersed noise (the same numbers as a unit built with
that run's datasheet values), the filter keeps the datasheet's, and the consistency summary is the
chi-square band test it says."""
from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import chi2

from adcs_tracker.dispersions import ONBOARD_SENSORS, Dispersions
from adcs_tracker.onboard import chi2_band
from adcs_tracker.onboard_campaign import (ESTIMATION_METRICS, SCALE_NAMES, consistency, dispersed_units,
                                           make_onboard_setup, run_onboard_seeds)
from adcs_tracker.sensors import RateGyro, SensorSuite, StarTracker
from adcs_tracker.synthetic import synthetic_reference

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


@pytest.fixture(scope="module")
def suite():
    return SensorSuite.load()


@pytest.fixture(scope="module")
def setup(sc, suite):
    ref = synthetic_reference("smooth", T=6.0, sc=sc, level=0.5)
    return make_onboard_setup(ref, sc, Dispersions.load(), suite, dt=0.1)[0]


def test_sensor_scales_are_log_normal_per_seed_and_off_at_zero():
    d = Dispersions.load()
    s = d.sensor_scales([5, 6])
    c = d[ONBOARD_SENSORS]
    sigma = np.array([c["gyro_arw_sigma"], c["gyro_rrw_sigma"]] + [c["star_tracker_noise_sigma"]] * 2)
    np.testing.assert_array_equal(s[1], np.exp(sigma * np.random.default_rng([6, 2]).standard_normal(4)))
    np.testing.assert_array_equal(d.sensor_scales([6]), s[1:])                  # per seed, not per batch
    assert np.all(s > 0) and not np.allclose(s, 1.0)
    np.testing.assert_array_equal(Dispersions.none().sensor_scales([5, 6]), np.ones((2, 4)))


def test_per_run_units_draw_as_the_unit_of_their_own_values(suite):
    scales = np.array([[1.3, 0.7, 1.2, 0.8], [0.9, 1.5, 0.6, 1.1]])
    units = dispersed_units(suite, scales)
    w = np.random.default_rng(0).normal(0, 0.01, (2, 40, 3))
    q = np.tile([0.1, 0.2, -0.3, 0.9] / np.linalg.norm([0.1, 0.2, -0.3, 0.9]), (2, 1))
    batch_g, batch_st = RateGyro(units.gyro, [3, 4]), StarTracker(units.star_tracker, [3, 4])
    out_g, out_st = batch_g.measure_block(w), batch_st.measure(q)
    for b, seed in enumerate((3, 4)):
        g = replace(suite.gyro, arw=suite.gyro.arw * scales[b, 0], rrw=suite.gyro.rrw * scales[b, 1])
        st = replace(suite.star_tracker, cross_boresight=suite.star_tracker.cross_boresight * scales[b, 2],
                     roll=suite.star_tracker.roll * scales[b, 3])
        np.testing.assert_allclose(out_g[b], RateGyro(g, [seed]).measure_block(w[b:b + 1])[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(out_st[b], StarTracker(st, [seed]).measure(q[b:b + 1])[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(batch_st.covariance_body()[b], StarTracker(st, [seed]).covariance_body(),
                                   rtol=1e-15)
    assert batch_g.white_sigma.shape == (2,)


def test_a_run_is_the_same_in_any_chunk_or_worker_and_the_filter_keeps_the_datasheet(setup, monkeypatch):
    import adcs_tracker.onboard_campaign as oc
    seen = {}
    real = oc.simulate_onboard_batch

    def spy(*args, **kw):
        seen.update(kw, suite=args[3])
        return real(*args, **kw)
    monkeypatch.setattr(oc, "simulate_onboard_batch", spy)
    one = run_onboard_seeds(setup, [0, 1, 2])
    assert seen["filter_gyro"] is setup.suite.gyro and seen["filter_star_tracker"] is setup.suite.star_tracker
    np.testing.assert_allclose(seen["suite"].gyro.arw, setup.suite.gyro.arw * np.array(
        [r["sampled"]["sensor_scales"]["gyro_arw"] for r in one["rows"]]), rtol=1e-15)
    monkeypatch.setattr(oc, "simulate_onboard_batch", real)
    shipped = pickle.loads(pickle.dumps(setup))                # what a process or Dask worker receives
    split = run_onboard_seeds(setup, [0]), run_onboard_seeds(shipped, [1, 2])
    rows = split[0]["rows"] + split[1]["rows"]
    for a, b in zip(one["rows"], rows):
        assert a["seed"] == b["seed"] and a["sampled"] == b["sampled"]
        assert set(SCALE_NAMES) == set(a["sampled"]["sensor_scales"])
        for k in ("q_e_max", "q_e_avg", "peak_torque") + ESTIMATION_METRICS:
            assert a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-15), k
    np.testing.assert_allclose(one["nees"], np.concatenate([split[0]["nees"], split[1]["nees"]]), rtol=1e-5)
    assert one["nees"].shape == (3, len(setup.tables.t)) and one["nis"].shape[1] == 30    # 5-Hz updates over 6 s
    assert all(r["updates_used"] + r["updates_rejected"] == 30 for r in one["rows"])


def test_consistency_is_the_chi_square_band_of_the_run_mean():
    rng = np.random.default_rng(1)
    nees, nis = chi2.rvs(6, size=(40, 500), random_state=rng), chi2.rvs(3, size=(40, 200), random_state=rng)
    c = consistency(nees, nis)
    assert c["runs"] == 40 and c["nees"]["band"] == list(chi2_band(6, 40)) and c["nis"]["dof"] == 3
    assert c["nees"]["mean_inside"] and c["nis"]["mean_inside"]
    assert 0.9 < c["nees"]["share_inside"] <= 1.0 and 0.9 < c["nis"]["share_inside"] <= 1.0
    over = consistency(1.5 * nees, nis)                       # a filter 1.5x too confident
    assert not over["nees"]["mean_inside"] and over["nees"]["share_inside"] < 0.05 and over["nis"]["mean_inside"]
