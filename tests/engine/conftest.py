"""Hypothesis profiles: ``fast`` (the default, in ``make test``) and ``fuzz`` (``make
fuzz``: many more examples)."""

from __future__ import annotations

import os

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # pragma: no cover - hypothesis is a dev dependency
    pass
else:
    common = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow],
              "derandomize": False}
    settings.register_profile("fast", max_examples=60, **common)
    settings.register_profile("fuzz", max_examples=1500, **common)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fast"))
