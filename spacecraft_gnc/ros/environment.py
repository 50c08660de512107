"""The environment every ROS process of this project runs in (ROS-free: no rclpy import here).

Rules of the project: DDS discovery never leaves loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and
every process has an explicit ``ROS_DOMAIN_ID``. The PyPI wheels do not set ``AMENT_PREFIX_PATH``, which the
ament index (and so ``ros2 run``-style lookups, package share directories) needs: we set it to the
environment's prefix when it is missing.

Fast DDS carries the suite's data over UDP on loopback (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``, unless the
caller chose its transports). With its default shared-memory transport, a SIGKILLed peer now and then
stalled a live process's DDS for about a second: in the chaos campaigns the plant's loop stopped, its
liveliness lapsed (its peer reported it lost while it ran) and its own loss reports came up to 3.5 s after
the kill; over UDP none of that was seen, at the same loop speed (docs/reliability.md, "Transport").

Every node and ``gnc`` print their threads' Python stacks to stderr on SIGUSR1 and go on
(:func:`stacks_on_signal`): ``kill -USR1 PID`` shows where a stuck process is.
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

DISCOVERY_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DOMAIN_VAR = "ROS_DOMAIN_ID"


STACKS_SIGNAL = signal.SIGUSR1


def stacks_on_signal() -> bool:
    """Print every thread's stack to stderr on STACKS_SIGNAL; False where stderr has no file descriptor
    (a caller that captured it in-process)."""
    try:
        faulthandler.register(STACKS_SIGNAL, all_threads=True)
    except (AttributeError, OSError, ValueError):
        return False
    return True


def ament_prefix_path(env: dict | None = None) -> str:
    """AMENT_PREFIX_PATH of ``env`` (default os.environ) with this interpreter's prefix (the venv, where
    the wheels and our packages live)."""
    env = os.environ if env is None else env
    current = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in current:
        current.append(sys.prefix)
    return os.pathsep.join(current)


def ensure_ament_prefix_path() -> None:
    os.environ["AMENT_PREFIX_PATH"] = ament_prefix_path()


#: Fast DDS's built-in transports (docs: "FASTDDS_BUILTIN_TRANSPORTS"); the suite's choice, see above
TRANSPORT_VAR, TRANSPORT = "FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"


def ros_environment(domain_id: int | None = None, base: dict | None = None) -> dict[str, str]:
    """A copy of ``base`` (default os.environ) confined to loopback with an explicit domain id.

    ``domain_id`` None keeps an existing ROS_DOMAIN_ID and fails if there is none: a ROS process of this
    project is never started in an implicit domain.
    """
    env = dict(os.environ if base is None else base)
    env[DISCOVERY_VAR] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the range above is the one rule
    if domain_id is not None:
        env[DOMAIN_VAR] = str(int(domain_id))
    if not env.get(DOMAIN_VAR, "").strip().isdigit():
        raise RuntimeError(f"{DOMAIN_VAR} must be set explicitly (got {env.get(DOMAIN_VAR)!r})")
    env["AMENT_PREFIX_PATH"] = ament_prefix_path(env)
    env.setdefault(TRANSPORT_VAR, TRANSPORT)
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def apply_ros_environment(domain_id: int | None = None) -> None:
    """Confine this process (before rclpy.init) the same way."""
    os.environ.update(ros_environment(domain_id))


def check_ros_environment() -> None:
    """Called by every node's main(): refuse to start with discovery beyond loopback or no domain id."""
    if os.environ.get(DISCOVERY_VAR) != "LOCALHOST" or not os.environ.get(DOMAIN_VAR, "").strip().isdigit():
        # Default to confinement instead of failing: a user running a node by hand gets a safe setting,
        # and is told so. An explicit, non-loopback range is respected only if asked for on purpose.
        if os.environ.get("SPACECRAFT_GNC_ALLOW_NETWORK") == "1":
            return
        missing = []
        if os.environ.get(DISCOVERY_VAR) != "LOCALHOST":
            missing.append(f"{DISCOVERY_VAR}=LOCALHOST")
            os.environ[DISCOVERY_VAR] = "LOCALHOST"
        if not os.environ.get(DOMAIN_VAR, "").strip().isdigit():
            missing.append(f"{DOMAIN_VAR}=0")
            os.environ[DOMAIN_VAR] = "0"
        print(f"spacecraft_gnc: set {', '.join(missing)} (DDS stays on loopback; "
              f"SPACECRAFT_GNC_ALLOW_NETWORK=1 lifts this)", file=sys.stderr)
    os.environ.setdefault(TRANSPORT_VAR, TRANSPORT)
    ensure_ament_prefix_path()


#: Fast DDS reads its default participant profile from the file this names (Fast DDS 2.x; 3.x: FASTDDS_...)
PROFILES_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
CLIENT_PROFILE = "fastdds_client.xml"     # config/: a 1-s participant lease, announced every 0.2 s


def use_client_lease(env: dict | None = None) -> bool:
    """Give a client process's DDS participant a short lease (``config/fastdds_client.xml``: 1 s, announced
    every 0.2 s), set in ``env`` (default os.environ) before ``rclpy.init``: a server then sees the client
    leave its graph about 1 s after a SIGKILL, not after the default 20 s, and cancels what it asked for.
    A profile file the user set is kept (False then, and when the file is not found)."""
    env = os.environ if env is None else env
    if any(env.get(v) for v in PROFILES_VARS):
        return False
    try:
        path = config_path(CLIENT_PROFILE)
    except FileNotFoundError:
        return False
    for var in PROFILES_VARS:
        env[var] = str(path)
    return True


@contextmanager
def client_lease(env: dict | None = None):
    """:func:`use_client_lease` for the duration of a ``with`` block (the participant made inside it reads the
    profile at ``rclpy.init``); the variables it set are removed again on the way out, so the process's later
    participants and children keep the default lease."""
    env = os.environ if env is None else env
    applied = use_client_lease(env)
    try:
        yield applied
    finally:
        if applied:
            for var in PROFILES_VARS:
                env.pop(var, None)


def config_path(name: str) -> Path:
    """A file of the project's config/ (see adcs_planner.config_paths for where it looks)."""
    from adcs_planner.config_paths import find_config
    return find_config(name)
