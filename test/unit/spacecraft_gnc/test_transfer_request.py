"""The SolveTransfer service edge (spacecraft_gnc.service.transfer_request): the validator, its normalization
and the in-process hypothesis fuzz (canonical units, radians). The node's jobs, cache and response
formatting: test/unit/spacecraft_gnc/test_transfer_jobs.py."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings

from spacecraft_gnc.service.transfer_request import (FLOAT_FIELDS, REQUEST_FIELDS, Limits, RequestError, ServiceRequest,
                                    core_default_max_iterations, translate_core_error, validate_request)

BRYSON_HO = dict(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488)
NAN, INF = math.nan, math.inf

# (fields on top of Bryson-Ho, the field the message must name): every kind of bad input docs/reliability.md lists
BAD_INPUTS = [
    (dict(final_radius=0.0), "final_radius"),
    (dict(final_radius=-2.0), "final_radius"),
    (dict(final_radius=1.0), "final_radius"),
    (dict(final_radius=1e7), "final_radius"),
    (dict(thrust=0.0), "thrust"),
    (dict(thrust=-0.1), "thrust"),
    (dict(mass_flow_rate=0.01), "mass_flow_rate"),
    (dict(inclination=-0.1), "inclination"),
    (dict(inclination=4.0), "inclination"),
    (dict(inclination=45.0), "inclination"),          # degrees sent as radians
    (dict(inclination=0.5, raan=90.0), "raan"),
    (dict(final_tangential_velocity=-0.5), "final_tangential_velocity"),
    (dict(formulation="best"), "formulation"),
    (dict(formulation="x" * 10000), "formulation"),
    (dict(max_iterations=501), "max_iterations"),
    (dict(max_iterations=2**32 - 1), "max_iterations"),
    (dict(trajectory_samples=1), "trajectory_samples"),
    (dict(trajectory_samples=10**6), "trajectory_samples"),
    (dict(initial_guess=[3.3, 0.5]), "initial_guess"),              # wrong length (2D needs 3)
    (dict(initial_guess=[-1.0, 0.5, 1.0]), "initial_guess"),        # tf <= 0
    (dict(initial_guess=[3.3, 0.0, 0.0]), "initial_guess"),         # no thrust direction
    (dict(initial_guess=[3.3, NAN, 1.0]), "initial_guess"),
    (dict(initial_guess=[20.0, 0.5, 1.0]), "initial_guess"),        # mass used up (burnout 13.35 TU)
    (dict(inclination=0.3, initial_guess=[3.3, 0.5, 1.0]), "initial_guess"),   # 3D needs 7
] + [(dict([(name, bad)]), name) for name in FLOAT_FIELDS for bad in (NAN, INF, -INF)]


@pytest.mark.parametrize("extra,field_name", BAD_INPUTS, ids=[f"{f}-{i}" for i, (_, f) in enumerate(BAD_INPUTS)])
def test_bad_input_names_the_field(extra, field_name):
    with pytest.raises(RequestError) as info:
        validate_request({**BRYSON_HO, **extra})
    assert info.value.field == field_name
    assert str(info.value).startswith(f"{field_name}: ")
    assert len(str(info.value)) < 300


def test_normalization():
    base = validate_request(BRYSON_HO)
    assert base.formulation == "optimal" and base.max_iterations == core_default_max_iterations()
    assert base.planar and base.raan == 0.0 and base.initial_guess == ()
    assert validate_request({**BRYSON_HO, "formulation": " Paper ", "max_iterations": base.max_iterations,
                             "raan": 1.0, "inclination": -0.0}) == base
    assert hash(validate_request(dict(BRYSON_HO))) == hash(base)
    paper = validate_request({**BRYSON_HO, "formulation": "paper", "inclination": 0.2, "raan": 0.1})
    assert paper.raan == 0.1 and not paper.planar
    guess = validate_request({**BRYSON_HO, "initial_guess": [3.3, 0.5, 1.0]})
    assert guess.initial_guess == (3.3, 0.5, 1.0)
    assert math.isclose(guess.burnout_time, 1 / 0.07488)


def test_core_errors_are_translated_to_srv_field_names():
    assert str(translate_core_error(ValueError("mdot: mass exhausted at t = 2 TU"))) == \
        "mass_flow_rate: mass exhausted at t = 2 TU"
    assert translate_core_error(ValueError("radius: bad")).field == "final_radius"
    assert translate_core_error(ValueError("inclination_deg: x")).field == "inclination"
    assert translate_core_error(ValueError("something odd")).field == "request"
    err = translate_core_error(ValueError("tangential_velocity: must be >= 0"))
    import pickle
    again = pickle.loads(pickle.dumps(err))      # raised in pool workers
    assert again.field == err.field and str(again) == str(err)


def test_unknown_field_and_bad_types():
    with pytest.raises(RequestError, match="^colour: "):
        validate_request({**BRYSON_HO, "colour": 1})
    with pytest.raises(RequestError, match="^thrust: "):
        validate_request({**BRYSON_HO, "thrust": "fast"})
    with pytest.raises(RequestError, match="^max_iterations: "):
        validate_request({**BRYSON_HO, "max_iterations": -1})
    with pytest.raises(RequestError, match="^formulation: "):
        validate_request({**BRYSON_HO, "formulation": 3})


# ---------------------------------------------------------------- fuzz (hypothesis, in-process)

from support.transfer_requests import REQUESTS  # noqa: E402


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(REQUESTS)
def test_fuzz_validator(fields):
    try:
        req = validate_request(fields)
    except RequestError as exc:
        assert exc.field in REQUEST_FIELDS
        assert str(exc).startswith(exc.field + ": ")
        assert len(str(exc)) < 400
        return
    # accepted: the invariants the core relies on
    assert isinstance(req, ServiceRequest)
    values = [getattr(req, f) for f in FLOAT_FIELDS] + list(req.initial_guess)
    assert all(math.isfinite(v) for v in values)
    assert req.final_radius > 0 and req.final_radius != 1
    assert req.thrust > 0 and req.mass_flow_rate <= 0
    assert 0 <= req.inclination < math.pi
    assert req.formulation in ("optimal", "paper")
    assert 1 <= req.max_iterations <= Limits().max_iterations
    assert req.trajectory_samples != 1 and req.trajectory_samples <= Limits().max_trajectory_samples
    if req.initial_guess:
        assert 0 < req.initial_guess[0] < req.burnout_time
    # normalization is idempotent: the cache key of a re-validated request is the same
    assert validate_request(req.as_dict()) == req
    hash(req)


def test_node_method_setting_reaches_the_core():
    from spacecraft_gnc.service.transfer_request import Limits, core_request, validate_request
    fields = {"final_radius": 2.0, "thrust": 0.1, "mass_flow_rate": 0.0}
    assert core_request(validate_request(fields)).method == "auto"
    single = validate_request(fields, Limits(method="single"))
    assert core_request(single).method == "single"
    assert single != validate_request(fields)                 # a different cache key
    assert "method" not in single.as_dict()                   # not a .srv field


def test_inclined_lowering_is_a_valid_request_now():
    """The core used to refuse R < 1 with an inclination ('final_radius: ... coplanar only')."""
    req = validate_request(dict(final_radius=0.8, thrust=0.1405, mass_flow_rate=-0.07488, inclination=0.3))
    assert req.final_radius == 0.8 and req.inclination == 0.3


# --- the direct arbiter (node parameter direct_budget) ---------------------------------------------------

def test_3d_requests_get_the_direct_arbiter_within_the_budget(monkeypatch):
    import spacecraft_gnc.service.transfer_request as service
    from spacecraft_gnc.service.transfer_request import core_request
    monkeypatch.setattr(service, "casadi_installed", lambda: True)
    fields = dict(final_radius=1.525, thrust=0.1405, mass_flow_rate=-0.07488, inclination=1.0)
    req = core_request(validate_request(fields, Limits(direct_budget=42.0)))
    assert (req.fallback, req.budget_s) == ("direct", 42.0)
    off = core_request(validate_request(fields, Limits(direct_budget=0.0)))
    assert off.fallback is True and off.budget_s is None
    planar = core_request(validate_request(dict(fields, inclination=0.0), Limits(direct_budget=42.0)))
    assert planar.fallback is True
    monkeypatch.setattr(service, "casadi_installed", lambda: False)
    assert core_request(validate_request(fields, Limits(direct_budget=42.0))).fallback is True
    # the budget is the node's setting: not part of the cache key, not a request field
    assert validate_request(fields, Limits(direct_budget=1.0)) == validate_request(fields, Limits(direct_budget=2.0))
    assert "direct_budget" not in validate_request(fields).as_dict()


def test_the_answer_says_which_extremal_and_what_the_direct_check_said():
    from types import SimpleNamespace
    from spacecraft_gnc.service.transfer_request import arbiter_note
    bare = SimpleNamespace(extremal=None, stage="homotopy", direct_check=None)
    assert arbiter_note(bare) == ""
    checked = SimpleNamespace(extremal="minimum", stage="direct method", direct_check={
        "ran": True, "agreed": True, "tf_direct": 7.24850976312506, "message": "tf equal to the direct minimum"})
    assert arbiter_note(checked) == ("; extremal: minimum (from direct method); direct check agreed "
                                     "(direct tf 7.24850976): tf equal to the direct minimum")
    longer = SimpleNamespace(extremal="stationary", stage="homotopy", direct_check={
        "ran": True, "agreed": False, "tf_direct": 6.5, "message": "the direct minimum is shorter"})
    assert "direct check did not agree (direct tf 6.5): the direct minimum is shorter" in arbiter_note(longer)
