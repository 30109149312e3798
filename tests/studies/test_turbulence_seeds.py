"""Turbulence seeds in one process: each seed's field reaches the simulation.

The engine keeps prepared runs keyed on the input expressions' text; a sampled
turbulence field is a CasADi interpolant whose text is its name. Before the field named
its interpolant after a digest of its samples, every seed after the first one run in a
process (a Dask worker runs many) reused the first seed's wind: the sweep's seeds were
one sample repeated.
"""

from __future__ import annotations

from featherbond.studies.vehicle_case import gust_case


def test_two_dryden_seeds_in_one_process_give_two_different_responses():
    case = {"feathers_per_wing": 1, "gust_kind": "dryden", "t_end": 0.6, "warm_up_s": 1.0,
            "baseline": False, "gust_start": 0.1}
    first = gust_case({**case, "seed": 0})
    second = gust_case({**case, "seed": 1})
    again = gust_case({**case, "seed": 0})
    assert first["peak_z_m"] != second["peak_z_m"]
    assert first["peak_load_N"] != second["peak_load_N"]
    assert again == first  # and a seed is still its own sample
