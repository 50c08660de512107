"""Acceptance of the onboard estimator (docs/onboard.md), in process, no ROS:

- accuracy: inertial hold with the default sensors, 10 seeded runs: per sensor axis the steady-state
  attitude sigma of the filter's covariance and of the actual error within 20% of the steady state of
  the single-axis linear Kalman filter with the same gyro and star tracker (a discrete Riccati equation
  solved here with scipy, independent of the filter); the bias estimate within 3 sigma of the truth;
- outage: 60 s without the star tracker mid-run: the covariance grows as the gyro model predicts (the
  analytic single-axis growth under ARW + RRW + bias uncertainty), the error stays inside 3 sigma, and
  10 s after the outage the filter is back to its steady-state sigma;
- consistency: NEES (6 dof) and NIS (3 dof) averaged over 50 seeded 600-s pointing runs inside their 95%
  chi-square bands, with the matched sensors (the filter models neither scale factor nor misalignment)
  and with the default ones (their unmodelled 100 ppm and 0.1 mrad residuals);
- the paper's scenario with the estimate in the loop: observation-node q_e max / avg beside truth feedback.
"""
import time

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from adcs_tracker.mekf import ATT, BIAS
from adcs_tracker.onboard import chi2_band, whole_ticks
from adcs_tracker.onboard_cases import hold_campaign, pointing_campaign, scenario_comparison
from adcs_tracker.sensors import SensorSuite, sensor_to_body

pytestmark = pytest.mark.slow

SEEDS_HOLD, SEEDS_CONSISTENCY = list(range(10)), list(range(50))
OUTAGE = (270.0, 330.0)
TABLE5 = (0.0653, 0.0085)                                   # paper, Table 5, LQR row: q_e max / avg


def single_axis_steady_state(arw, rrw, tick, every, sigma):
    """Posterior (P_aa, P_ab, P_bb) at the measurement times of the single-axis filter: theta_dot =
    -b + eta_v, b_dot = eta_u, propagated ``every`` ticks between measurements of theta (noise sigma)."""
    F = np.array([[1.0, -tick], [0.0, 1.0]])
    Q = np.array([[arw ** 2 * tick + rrw ** 2 * tick ** 3 / 3, -rrw ** 2 * tick ** 2 / 2],
                  [-rrw ** 2 * tick ** 2 / 2, rrw ** 2 * tick]])
    Fp, Qp = np.eye(2), np.zeros((2, 2))
    for _ in range(every):
        Fp, Qp = F @ Fp, F @ Qp @ F.T + Q
    H = np.array([[1.0, 0.0]])
    prior = solve_discrete_are(Fp.T, H.T, Qp, np.array([[sigma ** 2]]))
    K = prior @ H.T / (H @ prior @ H.T + sigma ** 2)
    return (np.eye(2) - K @ H) @ prior


@pytest.fixture(scope="module")
def suite():
    return SensorSuite.load()


@pytest.fixture(scope="module")
def hold(suite):
    t0 = time.perf_counter()
    gains, res = hold_campaign(suite.with_outages([OUTAGE]), SEEDS_HOLD, T=600.0, log_covariance=True)
    print(f"\nhold campaign: 10 runs x 600 s in {time.perf_counter() - t0:.1f} s")
    return res.estimation


def _sensor_frame(suite, v):
    """Vectors (..., 3) of the body frame in the star tracker's frame."""
    return v @ sensor_to_body(suite.star_tracker.boresight)


def test_accuracy_inertial_hold(suite, hold):
    st, g = suite.star_tracker, suite.gyro
    every = whole_ticks(st.period, g.period, "star_tracker")
    steady = [np.sqrt(single_axis_steady_state(g.arw, g.rrw, g.period, every, s)[0, 0])
              for s in (st.cross_boresight, st.cross_boresight, st.roll)]
    sel = (hold.update_t >= 150.0) & (hold.update_t < OUTAGE[0])
    C = sensor_to_body(st.boresight)
    P_sensor = np.einsum("ji,bmjk,kl->bmil", C, _posterior_P(hold, sel), C)
    sigma_filter = np.sqrt(np.mean(np.diagonal(P_sensor, axis1=-2, axis2=-1), axis=(0, 1)))
    err = _sensor_frame(suite, hold.posterior_error[:, sel, :3])
    sigma_actual = np.sqrt(np.mean(err ** 2, axis=(0, 1)))
    print("steady-state attitude sigma [arcsec] (cross, cross, roll): single-axis KF",
          np.round(np.array(steady) * 206264.8, 3), "filter", np.round(sigma_filter * 206264.8, 3),
          "actual", np.round(sigma_actual * 206264.8, 3))
    np.testing.assert_allclose(sigma_filter, steady, rtol=0.20)
    np.testing.assert_allclose(sigma_actual, steady, rtol=0.20)
    end = hold.t >= 500.0                                     # bias after convergence (and the outage)
    ratio = np.abs(hold.bias_error[:, end]) / hold.sigma[:, end, 3:]
    print(f"bias error / sigma over the last 100 s: max {ratio.max():.2f}, rms {np.sqrt(np.mean(ratio ** 2)):.2f}")
    assert ratio.max() <= 3.0


def _posterior_P(log, sel):
    """The posterior P's attitude block just after the selected updates, at their times."""
    return log.posterior_P[:, sel, :3, :3]


def test_outage_growth_error_and_recovery(suite, hold):
    g, st = suite.gyro, suite.star_tracker
    C = sensor_to_body(st.boresight)
    i0 = int(np.searchsorted(hold.t, OUTAGE[0] - 1e-9))       # 270.0 s: the last update (269.8 s) is in
    inside = (hold.t >= OUTAGE[0]) & (hold.t <= OUTAGE[1])
    tau = hold.t[inside] - hold.t[i0]
    P0 = hold.P[:, i0]
    Paa, Pab, Pbb = (np.diagonal(C.T @ P0[:, a, b] @ C, axis1=-2, axis2=-1)
                     for a, b in ((ATT, ATT), (ATT, BIAS), (BIAS, BIAS)))     # (B, 3) per sensor axis
    analytic = (Paa[:, None] - 2 * Pab[:, None] * tau[:, None] + Pbb[:, None] * tau[:, None] ** 2
                + g.arw ** 2 * tau[:, None] + g.rrw ** 2 * tau[:, None] ** 3 / 3)          # (B, n, 3)
    P_in = np.einsum("ji,bnjk,kl->bnil", C, hold.P[:, inside, :3, :3], C)
    growth = np.diagonal(P_in, axis1=-2, axis2=-1)
    print(f"outage: sigma at the end {np.sqrt(growth[:, -1].mean(0)) * 206264.8} arcsec, "
          f"analytic {np.sqrt(analytic[:, -1].mean(0)) * 206264.8}; ARW share "
          f"{g.arw ** 2 * 60 / analytic[:, -1].mean():.2f}, bias share {Pbb.mean() * 3600 / analytic[:, -1].mean():.2f}")
    np.testing.assert_allclose(growth, analytic, rtol=0.01)
    e = _sensor_frame(suite, hold.attitude_error[:, inside])
    within = np.abs(e) <= 3 * np.sqrt(growth)
    print(f"outage: {within.mean():.4f} of (tick, run, axis) inside 3 sigma")
    assert within.mean() >= 0.99
    steady = hold.sigma[:, (hold.t >= 200.0) & (hold.t < OUTAGE[0]), :3].max(axis=1)
    after = hold.sigma[:, (hold.t >= OUTAGE[1] + 10.0) & (hold.t < OUTAGE[1] + 15.0), :3].max(axis=1)
    print(f"10 s after the outage: sigma / steady-state sigma max {np.max(after / steady):.4f}")
    assert np.all(after <= 1.02 * steady)
    assert np.all(hold.sigma[:, inside, :3].max(axis=1) > 5 * steady)    # the outage did open P


@pytest.fixture(scope="module")
def reference(pointing_solution):
    return pointing_solution.to_reference()


@pytest.fixture(scope="module")
def pointing_gains(reference, sc):
    from adcs_tracker.lqr import design_tracker
    return design_tracker(reference, sc, dt=0.1)


@pytest.mark.parametrize("sensors", ["matched", "default"])
def test_consistency_over_50_pointing_runs(suite, reference, pointing_gains, sensors):
    t0 = time.perf_counter()
    _, res = pointing_campaign(reference, suite.matched() if sensors == "matched" else suite, SEEDS_CONSISTENCY,
                               gains=pointing_gains)
    took = time.perf_counter() - t0
    log = res.estimation
    assert log.t[-1] - log.t[0] == pytest.approx(600.0) and log.nees.shape[0] == 50     # the whole run, 50 seeds
    nees, nis = log.nees.mean(axis=0), log.nis.mean(axis=0)
    (lo6, hi6), (lo3, hi3) = chi2_band(6, 50), chi2_band(3, 50)
    in6, in3 = np.mean((nees >= lo6) & (nees <= hi6)), np.mean((nis >= lo3) & (nis <= hi3))
    print(f"\n50 x 600 s pointing runs, {sensors} sensors, MEKF in the loop: {took:.1f} s; NEES mean {nees.mean():.3f} "
          f"(band {lo6:.3f}-{hi6:.3f}), {in6:.3f} of the steps inside; NIS mean {nis.mean():.3f} "
          f"(band {lo3:.3f}-{hi3:.3f}), {in3:.3f} of the updates inside; rejected {log.rejected.sum()} of "
          f"{log.used.sum() + log.rejected.sum()}")
    assert lo6 <= nees.mean() <= hi6 and lo3 <= nis.mean() <= hi3
    assert in6 >= 0.90 and in3 >= 0.90


def test_consistency_can_fail(suite, reference, pointing_gains):
    """A filter that believes its gyro 30% quieter than it is leaves the NEES band (60-s runs)."""
    from dataclasses import replace
    _, res = pointing_campaign(reference, suite.matched(), list(range(20)), gains=_first_steps(pointing_gains, 600),
                               filter_gyro=replace(suite.gyro, arw=0.7 * suite.gyro.arw))
    nees = res.estimation.nees.mean(axis=0)[100:]
    lo, hi = chi2_band(6, 20)
    assert np.mean(nees > hi) > 0.5


def _first_steps(g, n):
    """The gains' first n control steps (a shorter run of the same loop)."""
    from dataclasses import replace
    nodes = g.node_steps[g.node_steps <= n]
    return replace(g, t=g.t[:n + 1], dt_steps=g.dt_steps[:n], x_ref=g.x_ref[:n + 1], u_ff=g.u_ff[:n], K=g.K[:n],
                   P=g.P[:n + 1], A_d=g.A_d[:n], B_d=g.B_d[:n], observe=g.observe[:n + 1], node_steps=nodes)


def test_scenario_with_estimation_in_the_loop(suite, reference, pointing_gains):
    out = scenario_comparison(reference, suite, seed=0, gains=pointing_gains)
    rows = [("truth feedback", out["truth"]), ("MEKF feedback", out["estimate"])]
    print(f"\nobservation nodes, 10 Hz (paper Table 5 limits {TABLE5[0]} / {TABLE5[1]}):")
    for name, m in rows:
        o = m["observation_nodes"]
        print(f"  {name:15s} q_e max {o['q_e_max']:.4f} avg {o['q_e_avg']:.5f}   all nodes {m['q_e_max']:.4f} / "
              f"{m['q_e_avg']:.5f}")
    e = out["estimation"]
    print(f"  estimation error: attitude rms {e['attitude_error_rms'] * 206264.8:.2f} arcsec, max "
          f"{e['attitude_error_max'] * 206264.8:.2f} arcsec; bias rms {np.degrees(e['bias_error_rms']) * 3600:.3f} deg/h; "
          f"NEES {e['nees_mean']:.2f}, NIS {e['nis_mean']:.2f}, updates {e['used']:.0f} used / {e['rejected']:.0f} rejected")
    o = out["estimate"]["observation_nodes"]
    assert o["q_e_max"] <= TABLE5[0] and o["q_e_avg"] <= TABLE5[1]
    assert o["n"] == 165
    assert e["attitude_error_rms"] < 1e-4
