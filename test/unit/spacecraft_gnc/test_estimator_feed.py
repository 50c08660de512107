"""The estimator node's core (spacecraft_gnc.loop.estimator_feed): fed the samples of the plant's sensors in
whatever order the topics deliver them, it gives the in-process chain's estimate (adcs_tracker.onboard),
takes a star-tracker sample offered twice once, drops what it cannot place, and waits for a step whose
gyro sample has not come."""
import numpy as np
import pytest

from adcs_tracker.lqr import design_tracker
from adcs_tracker.onboard import Onboard
from adcs_tracker.sensors import SensorSuite
from adcs_tracker.simulate import simulate
from adcs_tracker.synthetic import synthetic_reference
from spacecraft_gnc.loop.estimator_feed import ATTITUDE, GYRO, TACHOMETERS, EstimatorFeed
from spacecraft_gnc.loop.plant_sensors import PlantSensors

SEED = 3


@pytest.fixture(scope="module")
def suite():
    return SensorSuite.load()


@pytest.fixture(scope="module")
def truth(sc):
    """A flown trajectory sampled on the gyro's ticks (0.1 s: the control step)."""
    gains = design_tracker(synthetic_reference("smooth", T=8.0, seed=1, sc=sc), sc, dt=0.1)
    return simulate(gains, plant_spacecraft=sc.perturbed()).x


def _samples(suite, X):
    """Per tick the plant's samples (PlantSensors), as (kind, stamp_ns, value, key)."""
    sensors = PlantSensors(suite, SEED)
    ticks = [sensors.start(X[0], 0.0)] + [sensors.step(X[k], 0.1 * k) for k in range(1, len(X))]
    out = []
    for tick in ticks:
        out.append([(s.kind, int(round(s.t * 1e9)), s.value, s.number) for s in tick])
    return sensors, out


def _feed_value(sensors, kind, value):
    return (value, sensors.sampler.star_tracker.covariance_body()) if kind == ATTITUDE else value


def _run(suite, X, order, late=()):
    """The feed's estimates at every step; ``order(tick_samples)`` reorders a tick's samples; the
    star-tracker samples numbered in ``late`` come one step later, after that step's gyro sample."""
    sensors, ticks = _samples(suite, X)
    feed = EstimatorFeed(suite, SEED)
    held, out = [], []
    for k, tick in enumerate(ticks):
        now = [s for s in tick if not (s[0] == ATTITUDE and s[3] in late)]
        for kind, t, value, n in order(now) + held:
            feed.add(kind, t, _feed_value(sensors, kind, value), key=("run", n) if kind == ATTITUDE else None)
        held = [s for s in tick if s[0] == ATTITUDE and s[3] in late]
        est = feed.marker("run", "ref", k, int(round(0.1 * k * 1e9)), 0.1 * k, prior=X[0][:4])
        assert est is not None, k
        out.append(est.x_hat)
    return feed, np.array(out)


def test_any_order_within_a_step_gives_the_in_process_estimate(suite, truth):
    chain = Onboard(suite, [SEED], truth[0][None])
    expected = [chain.estimate()[0]]
    for x in truth[1:]:
        chain.step(x[None])
        expected.append(chain.estimate()[0])
    expected = np.array(expected)
    feed, as_made = _run(suite, truth, lambda s: s)
    _, attitude_first = _run(suite, truth, lambda s: sorted(s, key=lambda v: v[0] != ATTITUDE))
    assert np.max(np.abs(as_made - expected)) <= 1e-12
    assert np.max(np.abs(attitude_first - expected)) <= 1e-12
    assert feed.filter.used[0] == chain.filter.used[0] > 0 and feed.counts["attitude_dropped"] == 0


def test_a_late_star_tracker_sample_is_a_lagged_update(suite, truth):
    """A sample that misses its step's marker is applied at the next one, at the time it is valid (O9): the
    next estimates equal the in-process chain's again."""
    chain = Onboard(suite, [SEED], truth[0][None])
    expected = [chain.estimate()[0]]
    for x in truth[1:]:
        chain.step(x[None])
        expected.append(chain.estimate()[0])
    feed, got = _run(suite, truth, lambda s: s, late={4})
    differs = np.max(np.abs(got - np.array(expected)), axis=1) > 1e-12
    assert differs.any()                                   # the step it missed is another estimate
    first = int(np.argmax(differs))
    assert not differs[first + 1:].any() and feed.counts["attitude_dropped"] == 0


def test_offered_twice_taken_once_and_a_step_waits_for_its_gyro_and_tachometers(suite, truth):
    feed = EstimatorFeed(suite, SEED)
    q0 = truth[0][:4]
    feed.add(GYRO, 0, np.zeros(3))
    feed.add(TACHOMETERS, 0, truth[0][7:])
    first = feed.marker("run", "ref", 0, 0, 0.0, prior=q0)
    assert first is not None and feed.marker("run", "ref", 0, 0, 0.0, prior=q0) is first
    assert feed.marker("run", "ref", 1, 100_000_000, 0.1, prior=q0) is None          # its gyro is not in
    feed.add(ATTITUDE, 0, (q0, 1e-9 * np.eye(3)), key=("run", 0))
    feed.add(ATTITUDE, 0, (q0, 1e-9 * np.eye(3)), key=("run", 0))                     # offered again
    feed.add(GYRO, 100_000_000, np.zeros(3))
    assert feed.marker("run", "ref", 1, 100_000_000, 0.1, prior=q0) is None          # its tachometers are not
    feed.add(TACHOMETERS, 100_000_000, truth[1][7:])
    assert feed.marker("run", "ref", 1, 100_000_000, 0.1, prior=q0) is not None
    assert feed.filter.used[0] + feed.filter.rejected[0] == 1
    feed.add(ATTITUDE, 50_000_000, (q0, 1e-9 * np.eye(3)), key=("run", 1))           # no state at that time
    feed.add(GYRO, 200_000_000, np.zeros(3))
    feed.add(TACHOMETERS, 200_000_000, truth[2][7:])
    assert feed.marker("run", "ref", 2, 200_000_000, 0.2, prior=q0) is not None
    assert feed.counts["attitude_dropped"] == 1
    assert feed.marker("other", "ref", 5, 900_000_000, 0.9, prior=q0) is None         # joined mid-run


def test_a_step_waits_a_while_for_a_star_tracker_sample_due_at_it(suite, truth):
    """Samples every 0.2 s, delivered 0.1 s later: one is due at 0.1 s, none at 0.2 s."""
    feed = EstimatorFeed(suite, SEED, attitude_wait=0.05)
    q0 = truth[0][:4]
    for k in range(3):
        feed.add(GYRO, k * 100_000_000, np.zeros(3))
        feed.add(TACHOMETERS, k * 100_000_000, truth[k][7:])
    assert feed.marker("run", "ref", 0, 0, 0.0, prior=q0, waited=0.0) is not None
    assert feed.marker("run", "ref", 1, 100_000_000, 0.1, prior=q0, waited=0.01) is None      # due, not in
    feed.add(ATTITUDE, 0, (q0, 1e-9 * np.eye(3)), key=("run", 0))
    assert feed.marker("run", "ref", 1, 100_000_000, 0.1, prior=q0, waited=0.01) is not None
    assert feed.marker("run", "ref", 2, 200_000_000, 0.2, prior=q0, waited=0.0) is not None   # none due
    feed.add(GYRO, 300_000_000, np.zeros(3))
    feed.add(TACHOMETERS, 300_000_000, truth[3][7:])
    assert feed.marker("run", "ref", 3, 300_000_000, 0.3, prior=q0, waited=0.01) is None      # due (outage?)
    assert feed.marker("run", "ref", 3, 300_000_000, 0.3, prior=q0, waited=0.06) is not None  # gone on
    assert feed.filter.used[0] + feed.filter.rejected[0] == 1


def test_a_step_offered_again_naming_a_new_reference_keeps_the_filter(suite, truth):
    """A run that continues with a replanned reference offers the hand-over step again naming it: the same
    estimate (the filter is not started again), now naming the new reference, and the next step goes on."""
    feed = EstimatorFeed(suite, SEED)
    q0 = truth[0][:4]
    feed.add(GYRO, 0, np.zeros(3))
    feed.add(TACHOMETERS, 0, truth[0][7:])
    feed.marker("run", "ref-a", 0, 0, 0.0, prior=q0)
    feed.add(GYRO, 100_000_000, np.zeros(3))
    feed.add(TACHOMETERS, 100_000_000, truth[1][7:])
    old = feed.marker("run", "ref-a", 1, 100_000_000, 0.1, prior=q0)
    new = feed.marker("run", "ref-b", 1, 100_000_000, 0.1, prior=None)
    assert new.reference_id == "ref-b" and old.reference_id == "ref-a" and np.array_equal(new.x_hat, old.x_hat)
    assert feed.counts["runs"] == 1
    feed.add(GYRO, 200_000_000, np.zeros(3))
    feed.add(TACHOMETERS, 200_000_000, truth[2][7:])
    assert feed.marker("run", "ref-b", 2, 200_000_000, 0.2).reference_id == "ref-b"
