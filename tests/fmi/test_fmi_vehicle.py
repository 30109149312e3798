"""The 8-feathers-per-wing vehicle as an FMU, driven through one of its disturbance inputs
by FMPy's input table, against the vehicle's own ``simulate``.

Written against the public names only (``Vehicle.build``, ``.model``,
``.disturbance_inputs``, ``.simulate``): no state or output is named here.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmi_helpers import close, fmpy
from fmpy.validation import validate_fmu

from featherbond.fmi import export_fmu
from featherbond.uav import Vehicle

T_END, T_STEP, GUST = 0.5, 0.1, 5.0


@pytest.fixture(scope="module")
def case(tmp_path_factory: pytest.TempPathFactory):
    v = Vehicle.build(feathers_per_wing=8)
    gust = v.disturbance_inputs[1]
    ref = v.simulate(T_END, inputs={gust: f"{GUST}*if_else(t>={T_STEP},1,0)"}, n_out=51,
                     rtol=1e-10, atol=1e-13)
    assert ref.success, ref.message
    # nominal magnitudes from the reference run (FMPy's CVODE uses atol = rtol * nominal)
    peak = np.max(np.abs(np.asarray(ref.y)), axis=1)
    nominals = np.where(peak > 0, peak, 1.0)
    path = tmp_path_factory.mktemp("vehicle") / "vehicle8.fmu"
    info = export_fmu(v.model, path, nominals=nominals)
    return v, gust, ref, path, info


def test_vehicle_fmu_passes_fmpy_validation(case):
    _v, _g, _ref, path, _info = case
    assert validate_fmu(str(path)) == []


def _gust_table(model, gust: str, info) -> np.ndarray:
    """Every input at its nominal value; ``gust`` steps to GUST at T_STEP."""
    names = list(model.inputs)
    t_tab = [0.0, T_STEP, T_STEP, T_END]
    cols = []
    for i, n in enumerate(names):
        u0 = float(model.system.u0[i])
        cols.append([u0, u0, GUST, GUST] if n == gust else [u0] * 4)
    return np.array(list(zip(t_tab, *cols, strict=True)),
                    dtype=[("time", float)] + [(info.inputs[n], float) for n in names])


def test_vehicle_fmu_under_a_gust_input_table_matches_vehicle_simulate(case):
    v, gust, ref, path, info = case
    model = v.model
    table = _gust_table(model, gust, info)
    got = fmpy.simulate_fmu(str(path), stop_time=T_END, output_interval=T_END / 50,
                            relative_tolerance=1e-10, input=table, record_events=False,
                            output=[info.variables[o] for o in model.outputs])
    np.testing.assert_allclose(got["time"], ref.t, atol=1e-12)
    moved = 0
    for o in model.outputs:
        close(got[info.variables[o]], ref[o])
        moved += float(np.ptp(np.asarray(ref[o]))) > 0
    assert moved > 0  # the gust drives the outputs, so the comparison has something to see


def test_vehicle_fmi2_co_simulation_under_the_gust_table_matches_vehicle_simulate(case,
                                                                                 tmp_path):
    """The FMU integrating itself (Dormand-Prince 5(4)), FMI 2.0 as Simulink reads it."""
    v, gust, ref, _path, _info = case
    path = tmp_path / "vehicle8_cs2.fmu"
    peak = np.max(np.abs(np.asarray(ref.y)), axis=1)
    info = export_fmu(v.model, path, kind="cs", fmi_version=2,
                      nominals=np.where(peak > 0, peak, 1.0))
    assert validate_fmu(str(path)) == []
    got = fmpy.simulate_fmu(str(path), stop_time=T_END, output_interval=T_END / 50,
                            relative_tolerance=1e-10, input=_gust_table(v.model, gust, info),
                            output=[info.outputs[o] for o in v.model.outputs])
    # at the step's own instant FMPy records the outputs before it sets the new input (an
    # output fed through from the gust shows the old value there); everywhere else the
    # same as simulate
    keep = ~np.isclose(got["time"], T_STEP)
    assert keep.sum() == len(keep) - 1
    for o in v.model.outputs:
        close(got[info.outputs[o]][keep], np.asarray(ref[o])[keep])


def _open_fmu(path, version: int, nx: int):
    """An instance of the FMU in continuous-time mode, through FMPy's low-level classes."""
    from ctypes import c_double

    from fmpy import extract, read_model_description

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(path), unzipdir=str(path) + ".unzipped")
    ident = md.modelExchange.modelIdentifier
    if version == 3:
        from fmpy.fmi3 import FMU3Model

        fmu = FMU3Model(guid=md.instantiationToken, unzipDirectory=unzipped,
                        modelIdentifier=ident, instanceName="check")
        fmu.instantiate()
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        set_, get = fmu.setFloat64, fmu.getFloat64
        deriv = fmu.getContinuousStateDerivatives
    else:
        from fmpy.fmi2 import FMU2Model

        fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident,
                        instanceName="check")
        fmu.instantiate()
        fmu.setupExperiment()
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        set_, get = fmu.setReal, fmu.getReal
        deriv = fmu.getDerivatives
    return fmu, vr, set_, get, deriv, nx, c_double


def _check_point(model, info, path, version, rng):
    x = model.x0 + rng.normal(scale=0.1, size=model.n_states)
    u = model.system.u0 + rng.normal(scale=1.0, size=len(model.inputs))
    p = model.param_values * (1 + 0.05 * rng.random(len(model.params)))
    t = 0.37
    nx = model.n_states
    fmu, vr, set_, get, deriv, nx, c_double = _open_fmu(path, version, nx)
    try:
        if len(model.params):
            set_([vr[info.parameters[n]] for n in model.params], list(p))
        if len(model.inputs):
            set_([vr[info.inputs[n]] for n in model.inputs], list(u))
        fmu.setTime(t)
        fmu.setContinuousStates((c_double * nx)(*x), nx)
        dx = (c_double * nx)()
        deriv(dx, nx)
        y = get([vr[info.outputs[n]] for n in model.outputs])
    finally:
        fmu.terminate()
        fmu.freeInstance()
    want = model.with_params(dict(zip(model.params, p, strict=True)))
    np.testing.assert_allclose(np.array(dx[:]), want.rhs(x, u, t), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array(y), want.output(x, u, t), rtol=1e-12, atol=1e-12)


def test_vehicle_fmu_equations_are_the_compiled_functions_at_a_random_point(case):
    """f and g of the FMU (C from CasADi) against the CompiledModel's, at random states,
    inputs and parameters: the same numbers to rounding."""
    v, _gust, _ref, path, info = case
    _check_point(v.model, info, path, 3, np.random.default_rng(13))


def test_vehicle_fmi2_fmu_equations_are_the_compiled_functions(tmp_path):
    v = Vehicle.build(feathers_per_wing=1)
    path = tmp_path / "vehicle1_fmi2.fmu"
    info = export_fmu(v.model, path, fmi_version=2)
    _check_point(v.model, info, path, 2, np.random.default_rng(2))
