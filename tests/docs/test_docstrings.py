"""Every public function and class is documented: its parameters, what it returns, what
it raises (numpydoc validation).

The public names are those of each package's ``__all__``, for the packages of the API
reference (``API_PACKAGES`` in ``docs/conf.py``). For each, numpydoc's validator must
report none of ``CHECKS``, and a function whose body raises one of featherbond's error
classes needs a ``Raises`` section (``RA01``, a check of ours: numpydoc has none).

``KNOWN`` lists the gaps there were when the check came in; it may only shrink. A name
not in it must pass, and an entry whose gap is fixed must be taken out (the test says
so), so the list cannot go stale.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import textwrap
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString
from numpydoc.validate import validate

ROOT = Path(__file__).resolve().parents[2]
CHECKS = {
    "GL08": "no docstring",
    "PR01": "a parameter is not documented",
    "PR02": "a documented parameter does not exist",
    "RT01": "no Returns section",
    "RA01": "raises a featherbond error but has no Raises section",
}

# Gaps when this check came in (public name -> codes), re-listed once after the engine's split
# into packages moved names and featherbond.flight joined. Fix one, then delete it here.
KNOWN: dict[str, set[str]] = {
    "featherbond.bondgraph.causality.Causality": {"PR01"},
    "featherbond.bondgraph.causality.assign_causality": {"PR01"},
    "featherbond.bondgraph.compile.CompiledModel": {"PR01"},
    "featherbond.bondgraph.compile.compile_model": {"RT01"},
    "featherbond.bondgraph.derivation.system.EquationSystem": {"PR01"},
    "featherbond.bondgraph.draw.DrawingError": {"PR01"},
    "featherbond.bondgraph.draw.dot_available": {"RT01"},
    "featherbond.bondgraph.draw.draw_svg": {"PR01", "RT01"},
    "featherbond.bondgraph.draw.to_graphviz": {"RA01"},
    "featherbond.bondgraph.elements.C": {"PR01"},
    "featherbond.bondgraph.elements.CF": {"PR01"},
    "featherbond.bondgraph.elements.De": {"PR01"},
    "featherbond.bondgraph.elements.Df": {"PR01"},
    "featherbond.bondgraph.elements.Element": {"PR01"},
    "featherbond.bondgraph.elements.GY": {"PR01"},
    "featherbond.bondgraph.elements.I": {"PR01"},
    "featherbond.bondgraph.elements.IF": {"PR01"},
    "featherbond.bondgraph.elements.MGY": {"PR01"},
    "featherbond.bondgraph.elements.MSe": {"PR01"},
    "featherbond.bondgraph.elements.MSf": {"PR01"},
    "featherbond.bondgraph.elements.MTF": {"PR01"},
    "featherbond.bondgraph.elements.One": {"PR01"},
    "featherbond.bondgraph.elements.R": {"PR01"},
    "featherbond.bondgraph.elements.RF": {"PR01"},
    "featherbond.bondgraph.elements.Se": {"PR01"},
    "featherbond.bondgraph.elements.Sf": {"PR01"},
    "featherbond.bondgraph.elements.TF": {"PR01"},
    "featherbond.bondgraph.elements.Zero": {"PR01"},
    "featherbond.bondgraph.elements.make_element": {"PR01", "RT01"},
    "featherbond.bondgraph.errors.AlgebraicLoopError": {"PR01"},
    "featherbond.bondgraph.errors.CausalityConflictError": {"PR01"},
    "featherbond.bondgraph.errors.ConnectionError_": {"PR01"},
    "featherbond.bondgraph.errors.DerivativeCausalityError": {"PR01"},
    "featherbond.bondgraph.errors.DuplicateNameError": {"PR01"},
    "featherbond.bondgraph.errors.ExpressionError": {"PR01"},
    "featherbond.bondgraph.errors.ModelFileError": {"PR01"},
    "featherbond.bondgraph.errors.ModelValidationError": {"PR01"},
    "featherbond.bondgraph.errors.ParameterError": {"PR01"},
    "featherbond.bondgraph.errors.SimulationError": {"PR01"},
    "featherbond.bondgraph.errors.UnconnectedPortError": {"PR01"},
    "featherbond.bondgraph.errors.UnknownElementError": {"PR01"},
    "featherbond.bondgraph.graph.flatten": {"RT01"},
    "featherbond.bondgraph.linearize.LinearModel": {"PR01"},
    "featherbond.bondgraph.linearize.finite_difference_jacobians": {"PR01", "RT01"},
    "featherbond.bondgraph.modelfile.reading.load_model": {"RA01"},
    "featherbond.bondgraph.modelfile.reading.loads": {"RT01"},
    "featherbond.bondgraph.modelfile.writing.dump_model": {"PR01", "RT01"},
    "featherbond.bondgraph.modelfile.writing.save_model": {"PR01", "RT01"},
    "featherbond.bondgraph.results.SimulationResult": {"PR01"},
    "featherbond.bondgraph.simulate.EnergyAudit": {"PR01"},
    "featherbond.bondgraph.simulate.energy_audit": {"PR01", "RT01"},
    "featherbond.bondgraph.simulate.simulate": {"PR01"},
    "featherbond.bondgraph.solvers.register_solver": {"RT01"},
    "featherbond.flight.geometry.FlightGeometry": {"PR01"},
    "featherbond.flight.strips.add_strip": {"RA01"},
    "featherbond.flight.strips.lifting_line_slope": {"PR01", "RT01"},
    "featherbond.flight.surfaces.strip_wing": {"RA01"},
    "featherbond.flight.surfaces.tail": {"PR01", "RT01"},
    "featherbond.flight.vehicle.FlyingVehicle": {"PR01"},
    "featherbond.flight.vehicle.build_flying_vehicle": {"PR01", "RA01", "RT01"},
    "featherbond.flight.vehicle.crank_angle_for": {"PR01", "RT01"},
    "featherbond.fmi.errors.FMUCompileError": {"PR01"},
    "featherbond.fmi.errors.FMUExportError": {"PR01"},
    "featherbond.fmi.errors.UnsupportedModelError": {"PR01"},
    "featherbond.fmi.export.FMUInfo": {"PR01"},
    "featherbond.fmi.export.export_fmu": {"PR01"},
    "featherbond.fmi.export.find_compiler": {"RT01"},
    "featherbond.fmi.export.fmi_name": {"PR01", "RT01"},
    "featherbond.gusts.errors.GustError": {"PR01"},
    "featherbond.gusts.turbulence.LowAltitudeParameters": {"PR01"},
    "featherbond.studies.runner.SweepSummary": {"PR01"},
    "featherbond.studies.spec.Case": {"PR01"},
    "featherbond.studies.spec.Study": {"PR01"},
    "featherbond.studies.store.failed_ids": {"PR01", "RT01"},
    "featherbond.studies.store.iter_records": {"PR01"},
    "featherbond.studies.store.read_record": {"PR01", "RT01"},
    "featherbond.uav.body.body": {"PR01", "RT01"},
    "featherbond.uav.feather.feather": {"PR01", "RT01"},
    "featherbond.uav.feather.feather_coefficients": {"PR01", "RT01"},
    "featherbond.uav.mechanism.mechanism": {"PR01", "RA01", "RT01"},
    "featherbond.uav.motor.motor": {"PR01", "RA01", "RT01"},
    "featherbond.uav.params.VehicleParameter": {"PR01"},
    "featherbond.uav.params.VehicleParameters": {"PR01"},
    "featherbond.uav.vehicle.Vehicle": {"PR01"},
    "featherbond.uav.vehicle.build_vehicle": {"PR01", "RA01", "RT01"},
    "featherbond.uav.wing.wing": {"PR01", "RA01", "RT01"},
}


def api_packages() -> list[str]:
    """``API_PACKAGES`` of docs/conf.py, read without running it."""
    tree = ast.parse((ROOT / "docs" / "conf.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "API_PACKAGES" for t in node.targets):
            return [pkg for pkg, _ in ast.literal_eval(node.value)]
    raise LookupError("docs/conf.py has no API_PACKAGES")


def public_objects() -> dict[str, object]:
    out: dict[str, object] = {}
    for package in api_packages():
        mod = importlib.import_module(package)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) \
                    and obj.__module__.startswith("featherbond."):
                out[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return out


def _raises_featherbond_error(func: object) -> bool:
    """Whether the function's own body has ``raise SomethingError(...)`` for an error
    class of featherbond."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))  # type: ignore[arg-type]
    except (OSError, TypeError, SyntaxError):
        return False
    module = inspect.getmodule(func)
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) \
                and isinstance(node.exc.func, ast.Name):
            cls = getattr(module, node.exc.func.id, None)
            if inspect.isclass(cls) and issubclass(cls, Exception) \
                    and cls.__module__.startswith("featherbond."):
                return True
    return False


def gaps(name: str, obj: object) -> set[str]:
    found = {code for code, _ in validate(name)["errors"] if code in CHECKS}
    if inspect.isfunction(obj) and _raises_featherbond_error(obj):
        if not NumpyDocString(inspect.getdoc(obj) or "")["Raises"]:
            found.add("RA01")
    return found


PUBLIC = public_objects()


def test_the_check_sees_every_package_of_the_reference() -> None:
    modules = {name.split(".")[1] for name in PUBLIC}
    assert {"bondgraph", "gusts", "uav", "studies", "fmi"} <= modules
    assert len(PUBLIC) > 50


def test_the_check_finds_an_undocumented_parameter() -> None:
    def f(a: int, b: int) -> int:
        """Add.

        Parameters
        ----------
        a : int
            One.

        Returns
        -------
        int
            The sum.
        """
        return a + b

    f.__module__ = __name__
    globals()["_probe"] = f
    f.__qualname__ = "_probe"
    try:
        assert gaps(f"{__name__}._probe", f) == {"PR01"}
    finally:
        del globals()["_probe"]


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_name_is_documented(name: str) -> None:
    found = gaps(name, PUBLIC[name])
    known = KNOWN.get(name, set())
    new = found - known
    assert not new, f"{name}: " + "; ".join(f"{c} {CHECKS[c]}" for c in sorted(new))
    fixed = known - found
    assert not fixed, (f"{name}: {', '.join(sorted(fixed))} fixed, thank you: take it out "
                       f"of KNOWN in {Path(__file__).name}")


def test_known_gaps_name_public_objects() -> None:
    assert not set(KNOWN) - set(PUBLIC), sorted(set(KNOWN) - set(PUBLIC))
