"""A wheel fault asked of a running plant (ROS-free): :func:`requested_fault`.

The plant flies ``adcs_tracker.wheel_faults.FaultyPlant`` (no fault: the commanded torque passes through
unchanged); a request (the ``inject_wheel_fault`` service, InjectWheelFault.srv) names the wheel by the
plant's ``wheel_names`` or by its index, the kind, when it starts on the run's clock (at or before the
current time: at once) and the kind's magnitude and duration. docs/onboard.md gives the kinds. A wheel the
fault detection reports failed (``wheel_status``) is switched off: :func:`switch_off_failed`.
"""
from __future__ import annotations

from adcs_tracker.wheel_faults import WheelFault


def requested_fault(wheel: str, kind: str, start_time: float, magnitude: float, duration: float, wheel_names,
                    now: float) -> WheelFault:
    """The fault of a request; ValueError naming the field (``wheel``, ``kind``, ``magnitude``, ...)."""
    names = list(wheel_names)
    text = str(wheel).strip()
    if text in names:
        index = names.index(text)
    elif text in tuple(str(i) for i in range(len(names))):
        index = int(text)
    else:
        raise ValueError(f"wheel: one of {names} or 0..{len(names) - 1}, got {wheel!r}")
    return WheelFault(index, max(float(start_time), float(now)), kind, magnitude, duration)


def switch_off_failed(plant, failed) -> list[int]:
    """Switch off (``FaultyPlant.switch_off``: the wheel coasts from the next step) each wheel of ``failed``
    (indices) not off yet, as ``adcs_tracker.recovery`` does on a detection; the wheels switched now."""
    new = sorted(i for i in failed if i not in plant.off)
    for i in new:
        plant.switch_off(i)
    return new
