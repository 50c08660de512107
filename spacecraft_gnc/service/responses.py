"""SolveTransfer outcomes as plain dicts: failures, the log line's summaries, and copying an outcome into
a response object (any object with the .srv's fields; no message package is imported here).

An outcome is the response fields by name (``success``, ``message``, ``time_of_flight`` [TU], ...), as the
solver returns them; a failure has ``success`` and ``message`` only, the rest keep the message defaults.
"""
from __future__ import annotations

import array
import math

RESPONSE_FIELDS = ("success", "message", "time_of_flight", "costate_names", "initial_costates", "iterations",
                   "region", "formulation", "state_names", "trajectory_time", "trajectory_states")
FLOAT_ARRAYS = ("initial_costates", "trajectory_time", "trajectory_states")
UINT32_MAX = 2**32 - 1


def failure(message: str) -> dict:
    return {"success": False, "message": message}


def describe_request(fields: dict) -> str:
    """One line of the request's fields for the log (strings cut short, whatever their type)."""
    def num(name):
        value = fields.get(name, 0.0)
        try:
            return f"{float(value):.6g}"
        except (TypeError, ValueError):
            return repr(value)
    text = (f"R={num('final_radius')} T={num('thrust')} mdot={num('mass_flow_rate')} "
            f"i={num('inclination')} raan={num('raan')} vt={num('final_tangential_velocity')} "
            f"vr={num('final_radial_velocity')} form={str(fields.get('formulation', ''))[:16]!r}")
    guess = fields.get("initial_guess") or ()
    if len(guess):
        text += f" guess={len(guess)}"
    return text + f" maxit={fields.get('max_iterations', 0)} samples={fields.get('trajectory_samples', 0)}"


def describe_outcome(outcome: dict) -> str:
    if not outcome.get("success"):
        return f"FAILED: {outcome.get('message', '')}"
    return (f"ok tf={outcome.get('time_of_flight', math.nan):.6f} it={outcome.get('iterations', 0)} "
            f"region={outcome.get('region', '')} form={outcome.get('formulation', '')}")


def request_fields(request) -> dict:
    """The fields of a request message by name (its generated ``get_fields_and_field_types``)."""
    return {name: getattr(request, name) for name in request.get_fields_and_field_types()}


def fill_response(response, outcome: dict):
    """Copy an outcome dict into the response (missing keys keep the message defaults), each value in the
    type the .srv field takes (float64[] as ``array('d')``, uint32 clamped)."""
    for name in RESPONSE_FIELDS:
        if name not in outcome:
            continue
        value = outcome[name]
        if name in ("costate_names", "state_names"):
            value = [str(v) for v in value]
        elif name in FLOAT_ARRAYS:
            if not (isinstance(value, array.array) and value.typecode == "d"):
                value = array.array("d", (float(v) for v in value))
        elif name == "iterations":
            value = max(0, min(int(value), UINT32_MAX))
        elif name == "time_of_flight":
            value = float(value)
        elif name in ("message", "region", "formulation"):
            value = str(value)
        elif name == "success":
            value = bool(value)
        setattr(response, name, value)
    return response


def fill_or_fail(response, outcome: dict):
    """:func:`fill_response`, or a fresh response saying why it could not be filled (never raises for a
    bad outcome)."""
    try:
        return fill_response(response, outcome)
    except Exception as exc:  # noqa: BLE001
        return fill_response(type(response)(), failure(f"internal error filling the response: {exc}"))
