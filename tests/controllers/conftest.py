"""A small design point for the control tests: 2 feathers and 4 strips per wing."""

from __future__ import annotations

import pytest

from featherbond.control import design_h2, design_hybrid, design_lqr, design_plant, load_spec

SMALL = {"design_point": {"feathers_per_wing": 2, "strips": 4},
         "digital": {"sample_rate_Hz": 200.0}}


@pytest.fixture(scope="session")
def small_spec():
    return load_spec(overrides=SMALL)


@pytest.fixture(scope="session")
def small_plant(small_spec):
    return design_plant(small_spec)


@pytest.fixture(scope="session")
def small_designs(small_plant):
    lqr = design_lqr(small_plant)
    h2 = design_h2(small_plant)
    return {"lqr": lqr, "h2": h2, "hybrid": design_hybrid(small_plant, lqr, h2)}


@pytest.fixture(scope="session")
def small():
    """The small design point's controller-file overlay."""
    return {k: dict(v) for k, v in SMALL.items()}
