"""What the subcommands share: JSON output (progress bars and maps: :mod:`.parallel`)."""
from __future__ import annotations

import json
import math
import sys

import numpy as np


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def emit_json(obj) -> None:
    """Print ``obj`` as one JSON line (the last line of a ``--json`` run). NaN/inf become null."""
    sys.stdout.write(json.dumps(_jsonable(obj), separators=(", ", ": ")) + "\n")
    sys.stdout.flush()

