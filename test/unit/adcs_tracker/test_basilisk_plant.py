"""The Basilisk plant backend (adcs_tracker.basilisk_plant, needs ``bsk``: make setup-basilisk) against the
built-in gyrostat plant: the mapping (hub inertia J + J_r sum g g^T, wheel momentum |a_i| r_i, motor torque
|a_i| u_i, MRP) makes them agree to round-off, open loop and closed loop; eq. 76's J~ is refused; wheel
friction runs and slows the wheels."""
import os

import numpy as np
import pytest

if os.environ.get("GNC_REQUIRE_BASILISK"):     # .ci/run: after make setup-basilisk these must run
    import Basilisk  # noqa: F401
else:
    pytest.importorskip("Basilisk")

from adcs_planner.quaternion import quat_normalize  # noqa: E402
from adcs_tracker.basilisk_plant import BasiliskPlant, mrp_to_quat, quat_to_mrp  # noqa: E402
from adcs_tracker.dispersions import Dispersions  # noqa: E402
from adcs_tracker.lqr import design_tracker  # noqa: E402
from adcs_tracker.plant import GyrostatPlant  # noqa: E402
from adcs_tracker.simulate import reference_metrics, simulate  # noqa: E402
from adcs_tracker.synthetic import synthetic_reference  # noqa: E402

def test_mrp_round_trip():
    q = quat_normalize(np.random.default_rng(0).standard_normal((20, 4)))
    q[:, 3] = np.abs(q[:, 3])
    assert np.allclose(mrp_to_quat(quat_to_mrp(q)), q, atol=1e-15)

def test_open_loop_steps_agree_with_the_builtin_plant(sc):
    rng = np.random.default_rng(2)
    for trial in range(2):
        q = quat_normalize(rng.standard_normal(4))
        x0 = np.r_[q, rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.3, 0.3, 4)]
        a, b = GyrostatPlant(sc, x0, 0.1), BasiliskPlant(sc, x0, 0.1)
        for _ in range(100):
            u = rng.uniform(-0.06, 0.06, 4)
            xa, xb = a.step(u), b.step(u)
            assert np.array_equal(a.last_applied, b.last_applied)
        assert np.abs(xa - xb).max() <= 1e-10

def test_eq76_is_refused_with_the_violation_named(sc):
    with pytest.warns(UserWarning):
        plant = sc.perturbed()
    with pytest.raises(ValueError, match="triangle inequality"):
        BasiliskPlant(plant, None, 0.1)

@pytest.fixture(scope="module")
def short_gains(sc):
    return design_tracker(synthetic_reference("smooth", T=20.0, sc=sc, level=0.5), sc, dt=0.1)

def test_closed_loop_agrees_on_a_dispersed_disturbed_plant(sc, short_gains):
    d = Dispersions.load()
    run = d.sample(1, sc, short_gains.x_ref[0], d.orbit())
    kw = dict(plant_spacecraft=run.spacecraft, x0=run.x0, disturbance=run.tau_const)
    a = simulate(short_gains, **kw)
    b = simulate(short_gains, plant_factory=BasiliskPlant, **kw)
    assert np.abs(a.x - b.x).max() <= 1e-9

def test_friction_runs_and_slows_the_wheels(sc):
    x0 = np.r_[0, 0, 0, 1.0, 0, 0, 0, 0.4, -0.3, 0.2, 0.1]
    free = BasiliskPlant(sc, x0, 0.1)
    rub = BasiliskPlant(sc, x0, 0.1, friction={"fCoulomb": 1e-3, "cViscous": 1e-4})
    for _ in range(100):
        xf, xr = free.step(np.zeros(4)), rub.step(np.zeros(4))
    # with zero command and no friction the wheel momenta only trade through the body; with friction
    # the wheels lose momentum to the body (total momentum is still conserved)
    assert np.abs(xr[7:] - xf[7:]).max() > 1e-3
    assert np.all(np.abs(xr[7:]) < np.abs(x0[7:]))

@pytest.mark.slow
def test_default_scenario_closed_loop_agrees_to_1e9(pointing_solution, sc):
    """The default 600-s scenario at 10 Hz (601-node reference, 6000 steps), plant = the nominal J and a
    dispersed physical one (J~ itself is not physical: Basilisk refuses it)."""
    reference = pointing_solution.to_reference()
    gains = design_tracker(reference, sc, dt=0.1)
    d = Dispersions.from_dict({"wheels": {"misalignment_deg": 0.0}})
    plant = d.sample(0, sc, gains.x_ref[0]).spacecraft
    for p in (sc, plant):
        a = simulate(gains, plant_spacecraft=p)
        b = simulate(gains, plant_spacecraft=p, plant_factory=BasiliskPlant)
        assert np.abs(a.x - b.x).max() <= 1e-9
        ma, mb = reference_metrics(a, gains, reference), reference_metrics(b, gains, reference)
        assert abs(ma["q_e_max"] - mb["q_e_max"]) <= 1e-9


def _rows(ref, sc, disp, backend):
    from adcs_tracker.campaign import make_setup, run_seeds
    return run_seeds(make_setup(ref, sc, disp, dt=0.1, backend=backend)[0], [0, 1])["rows"]


@pytest.mark.parametrize("exact, tol", [(True, 1e-11), (False, 1e-5)])
def test_campaign_rows_agree_between_backends(sc, exact, tol):
    """Noise, delay, scale errors, misalignment, constant torque on: the rows agree to round-off (1e-11).
    With the quantizers on (rate and torque LSB), a 1e-14 difference between the backends can move a
    quantized value by one LSB, and a torque LSB (1e-5 N m) over a 0.1-s step is 1e-6 N m s of rotor
    momentum: measured 2e-6 in the peak momentum, 2e-9 in q_e_avg, so the bound is 1e-5 there. (The
    gravity gradient is also on then: Basilisk holds it over each 0.05-s substep.)"""
    from adcs_tracker.batch import METRICS
    ref = synthetic_reference("smooth", T=20.0, sc=sc, level=0.5)
    off = {"disturbances": {"gravity_gradient": False}, "sensors": {"rate_lsb": 0.0},
           "actuators": {"torque_lsb": 0.0}}
    disp = Dispersions.from_dict(off if exact else {})
    for a, b in zip(_rows(ref, sc, disp, "builtin"), _rows(ref, sc, disp, "basilisk")):
        assert a["sampled"] == b["sampled"]
        bad = {k: a[k] - b[k] for k in METRICS if abs(a[k] - b[k]) > tol}
        assert not bad, bad
