"""Export a :class:`~featherbond.bondgraph.CompiledModel` as an FMU (FMI 3.0 or 2.0, model
exchange or co-simulation).

How it is made
--------------
* **Equations: generated C.** CasADi's :class:`casadi.CodeGenerator` writes ``fb_model.c``
  from the model's own compiled functions ``f(x, u, t, p) -> x'`` and
  ``g(x, u, t, p) -> y`` (densified, so that a structurally zero derivative is still
  written).
* **Interface: a thin wrapper.** ``fmi3_wrapper.c`` or ``fmi2_wrapper.c`` (shipped with
  this package, in ``c/``) maps the FMI calls onto those two functions through
  ``fb_core.h``; ``fb_config.h`` is generated with the sizes, value references, start
  values and nominal values of this model.
* **Description: generated XML.** ``modelDescription.xml`` names every state, derivative,
  input, output and tunable parameter, with units, start values and the model structure
  taken from the structural sparsity of ``df/dx``, ``df/du``, ``dg/dx``, ``dg/du`` (and
  ``d/dp`` for the initial unknowns).
* **Binary: the system C compiler**, into ``binaries/<platform>/<id>.so``; the sources, the
  FMI headers and their licence ship in the FMU too.

Co-simulation wraps the same equations with an explicit adaptive Dormand-Prince 5(4)
integrator (the method of SciPy's ``RK45``; no CVODE is linked in), tolerance from the
importer's ``tolerance`` or ``cs_rtol``, error weights ``rtol * nominal``; the inputs are
held constant over each communication step.
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import casadi as ca
import numpy as np

from ..bondgraph.compile import CompiledModel
from .errors import FMUCompileError, UnsupportedModelError

KINDS = ("me", "cs")
VERSIONS = (2, 3)

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_QCHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_"
              "!#$%&()*+,-./:;<>=?@[]^{}|~ ")


# ------------------------------------------------------------------------------------------
def fmi_name(name: str) -> str:
    """The FMI name of a featherbond name under the *structured* naming convention.

    Each dot-separated part that is an identifier is kept as it is (so ``wing_r.f1.gust``
    stays ``wing_r.f1.gust``); any other part is quoted (``p_body.6dof.1`` gives
    ``p_body.'6dof'.'1'``). Characters a quoted name may not hold become ``_``.
    """
    parts = []
    for part in name.split("."):
        if _IDENT.match(part):
            parts.append(part)
        else:
            q = "".join(ch if ch in _QCHARS else "_" for ch in part) or "_"
            parts.append(f"'{q}'")
    return ".".join(parts)


@dataclass
class _Var:
    name: str  # featherbond name
    fmi: str  # FMI name
    vr: int
    role: str  # state, derivative, input, output, parameter
    start: float | None = None
    unit: str = ""
    nominal: float | None = None
    description: str = ""
    derivative_of: int | None = None  # vr of the state (derivatives)
    index: int = 0  # 1-based position in ModelVariables (FMI 2)


@dataclass
class FMUInfo:
    """What :func:`export_fmu` wrote.

    Attributes
    ----------
    path : pathlib.Path
        The FMU.
    model_identifier : str
        Name of the shared library and of the FMI interface element.
    fmi_version, kind : int, str
    n_states, n_inputs, n_outputs, n_parameters : int
    states, inputs, outputs, parameters : dict
        featherbond name -> FMI name, per kind of variable.
    variables : dict
        The same, merged (states, inputs and outputs first, for a name in two kinds).
    timings : dict
        Seconds spent generating, compiling and packing.
    """

    path: Path
    model_identifier: str
    fmi_version: int
    kind: str
    n_states: int
    n_inputs: int
    n_outputs: int
    n_parameters: int
    states: dict[str, str] = field(default_factory=dict)
    inputs: dict[str, str] = field(default_factory=dict)
    outputs: dict[str, str] = field(default_factory=dict)
    parameters: dict[str, str] = field(default_factory=dict)
    variables: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


# ------------------------------------------------------------------------------------------
def find_compiler() -> str | None:
    """The C compiler the export uses: ``$CC``, else ``cc``, ``gcc`` or ``clang`` on the
    ``PATH``; ``None`` when there is none."""
    env = os.environ.get("CC")
    if env:
        exe = shutil.which(env.split()[0])
        if exe:
            return env
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return name
    return None


def _platform(fmi_version: int) -> tuple[str, str]:
    """(binaries folder, shared-library suffix) of this machine."""
    machine = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64",
            "aarch64": "aarch64"}.get(machine, machine)
    if sys.platform.startswith("linux"):
        os_name, ext, fmi2 = "linux", ".so", "linux64"
    elif sys.platform == "darwin":
        os_name, ext, fmi2 = "darwin", ".dylib", "darwin64"
    elif sys.platform == "win32":
        os_name, ext, fmi2 = "windows", ".dll", "win64"
    else:
        raise UnsupportedModelError(f"FMU export: no FMI platform name for {sys.platform!r}",
                                    culprit="platform")
    if fmi_version == 3:
        return f"{arch}-{os_name}", ext
    if arch != "x86_64":
        raise UnsupportedModelError(
            f"FMU export: FMI 2.0 names no binaries folder for {arch}-{os_name}; use FMI 3.0",
            culprit="fmi_version")
    return fmi2, ext


def _identifier(name: str) -> str:
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name) or "model"
    return ident if _IDENT.match(ident) else "m_" + ident


def _check_finite(kind: str, names: Sequence[str], values: np.ndarray) -> None:
    for n, v in zip(names, values, strict=True):
        if not math.isfinite(float(v)):
            raise UnsupportedModelError(
                f"FMU export: {kind} {n!r} has no finite numeric value ({v!r}); an FMU needs "
                f"a number as its start value", culprit=n)


def _input_units(model: CompiledModel) -> dict[str, str]:
    out: dict[str, str] = {}
    flat = getattr(model.system, "flat", None)
    for sc in getattr(flat, "scopes", {}).values():
        for name, unit in getattr(sc.graph, "input_units", {}).items():
            if unit:
                out[sc.full(name)] = unit
    return out


def _nominals(model: CompiledModel, nominals: Any) -> np.ndarray:
    n = model.n_states
    if nominals is None:
        return np.ones(n)
    if isinstance(nominals, Mapping):
        vec = np.ones(n)
        for k, v in nominals.items():
            if k not in model.states:
                raise UnsupportedModelError(f"FMU export: nominals name no state {k!r}",
                                            culprit=str(k))
            vec[model.states.index(k)] = float(v)
    else:
        vec = np.asarray(nominals, dtype=float).reshape(-1)
        if vec.size == 1:
            vec = np.full(n, float(vec[0]))
        if vec.size != n:
            raise UnsupportedModelError(
                f"FMU export: {vec.size} nominal values for {n} states", culprit="nominals")
    bad = [model.states[i] for i in range(n) if not (math.isfinite(vec[i]) and vec[i] > 0)]
    if bad:
        raise UnsupportedModelError(f"FMU export: the nominal value of state {bad[0]!r} must "
                                    f"be positive and finite", culprit=bad[0])
    return vec


# ------------------------------------------------------------------------------------------
class _Plan:
    """Everything the files are made from, checked before any file is written."""

    def __init__(self, model: CompiledModel, fmi_version: int, kind: str, name: str,
                 nominals: Any, description: str, cs_rtol: float):
        if not isinstance(model, CompiledModel):
            raise UnsupportedModelError(
                f"FMU export: expected a CompiledModel, got {type(model).__name__}",
                culprit="model")
        if fmi_version not in VERSIONS:
            raise UnsupportedModelError(f"FMU export: fmi_version must be 2 or 3, not "
                                        f"{fmi_version!r}", culprit="fmi_version")
        if kind not in KINDS:
            raise UnsupportedModelError(f"FMU export: kind must be 'me' (model exchange) or "
                                        f"'cs' (co-simulation), not {kind!r}", culprit="kind")
        if not (math.isfinite(cs_rtol) and 0 < cs_rtol < 1):
            raise UnsupportedModelError(f"FMU export: cs_rtol = {cs_rtol!r} must be in (0, 1)",
                                        culprit="cs_rtol")
        s = model.system
        self.model, self.version, self.kind = model, fmi_version, kind
        self.name = name or s.name
        self.ident = _identifier(self.name)
        self.description = description or f"featherbond model {s.name}"
        self.cs_rtol = cs_rtol
        self.binaries, self.ext = _platform(fmi_version)
        x0 = np.asarray(model.x0, dtype=float)
        u0 = np.asarray(s.u0, dtype=float)
        p0 = np.asarray(model.param_values, dtype=float)
        _check_finite("the initial value of state", model.states, x0)
        _check_finite("input", model.inputs, u0)
        _check_finite("parameter", model.params, p0)
        self.x0, self.u0, self.p0 = x0, u0, p0
        self.nominal = _nominals(model, nominals)
        nx, nu, ny, npar = model.n_states, len(model.inputs), len(model.outputs), \
            len(model.params)
        self.nx, self.nu, self.ny, self.np = nx, nu, ny, npar
        # the functions, rebuilt on fresh symbols (any CompiledModel) and densified
        x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        t, p = ca.SX.sym("t"), ca.SX.sym("p", npar)
        try:
            fx = ca.densify(model.f(x, u, t, p))
            gy = ca.densify(model.g(x, u, t, p))
        except Exception as exc:  # noqa: BLE001 - CasADi raises RuntimeError of its own
            raise UnsupportedModelError(f"FMU export: the model's functions cannot be "
                                        f"evaluated symbolically ({exc})",
                                        culprit="f") from None
        self.F = ca.Function("fb_f", [x, u, t, p], [fx], ["x", "u", "t", "p"], ["xdot"])
        self.G = ca.Function("fb_g", [x, u, t, p], [gy], ["x", "u", "t", "p"], ["y"])
        for fun in (self.F, self.G):
            if fun.has_free():
                raise UnsupportedModelError(
                    f"FMU export: {fun.name()} has free symbols {fun.get_free()}",
                    culprit=fun.name())
        self.dep = {key: self._sparsity(expr, var) for key, (expr, var) in {
            "fx": (fx, x), "fu": (fx, u), "fp": (fx, p),
            "gx": (gy, x), "gu": (gy, u), "gp": (gy, p)}.items()}
        # variables: value references 0 time, then the blocks
        self.vr_x = 1
        self.vr_dx = self.vr_x + nx
        self.vr_u = self.vr_dx + nx
        self.vr_y = self.vr_u + nu
        self.vr_p = self.vr_y + ny
        units_u = _input_units(model)
        units_p = dict(getattr(s, "param_units", {}) or {})
        info = {si.name: si for si in getattr(s, "state_info", [])}
        vars_: list[_Var] = []
        for i, n in enumerate(model.states):
            si = info.get(n)
            what = {"p": "momentum", "q": "displacement", "x": "integrator"}.get(
                getattr(si, "kind", ""), "state")
            owner = f" of {si.element}" if si is not None else ""
            vars_.append(_Var(n, fmi_name(n), self.vr_x + i, "state", float(x0[i]),
                              nominal=float(self.nominal[i]),
                              description=f"{n}: {what} state{owner}"))
        for i, n in enumerate(model.states):
            vars_.append(_Var(f"der({n})", f"der({fmi_name(n)})", self.vr_dx + i,
                              "derivative", derivative_of=self.vr_x + i,
                              description=f"time derivative of {n}"))
        for i, n in enumerate(model.inputs):
            vars_.append(_Var(n, fmi_name(n), self.vr_u + i, "input", float(u0[i]),
                              unit=units_u.get(n, ""), description=f"{n}: input"))
        for i, n in enumerate(model.outputs):
            vars_.append(_Var(n, fmi_name(n), self.vr_y + i, "output",
                              description=f"{n}: output"))
        for i, n in enumerate(model.params):
            rule = getattr(s, "positive_params", {}).get(n, "")
            vars_.append(_Var(n, fmi_name(n), self.vr_p + i, "parameter", float(p0[i]),
                              unit=units_p.get(n, ""),
                              description=f"{n}: parameter" + (f" ({rule})" if rule else "")))
        # featherbond keeps states, inputs, outputs and parameters in separate namespaces
        # (a parameter and an output may both be called theta); FMI has one. A later name
        # that collides gets its role as a suffix (theta_parameter); the description keeps
        # the featherbond name.
        seen = {"time"}
        for k, v in enumerate(vars_):
            v.index = k + 1
            if v.fmi in seen:
                base, count = f"{v.fmi}_{v.role}", 1
                v.fmi = base
                while v.fmi in seen:
                    count += 1
                    v.fmi = f"{base}{count}"
            seen.add(v.fmi)
        self.vars = vars_
        self.token = "{" + str(uuid.uuid4()) + "}"

    @staticmethod
    def _sparsity(expr: Any, var: Any) -> list[list[int]]:
        """For each row of ``expr``, the columns of ``var`` it structurally depends on."""
        rows: list[list[int]] = [[] for _ in range(expr.numel())]
        if var.numel() == 0 or expr.numel() == 0:
            return rows
        sp = ca.jacobian_sparsity(expr, var)
        r, c = sp.get_triplet()
        for i, j in zip(r, c, strict=True):
            rows[i].append(j)
        return rows

    # -- files ------------------------------------------------------------------------------
    def units(self) -> list[str]:
        return sorted({v.unit for v in self.vars if v.unit})

    def _deps(self, row: int, which: str, with_p: bool) -> list[int]:
        """Value references (FMI 3) a row of f (``which='f'``) or g depends on."""
        out = [self.vr_x + j for j in self.dep[which + "x"][row]]
        out += [self.vr_u + j for j in self.dep[which + "u"][row]]
        if with_p:
            out += [self.vr_p + j for j in self.dep[which + "p"][row]]
        return sorted(out)

    def model_description(self) -> str:
        return self._md3() if self.version == 3 else self._md2()

    def _attrs(self, **kw: Any) -> str:
        return "".join(f" {k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)

    def _units_and_experiment(self) -> str:
        """UnitDefinitions (every unit a variable names) and DefaultExperiment, the same
        elements in FMI 2.0 and 3.0."""
        units = "".join(f"    <Unit{self._attrs(name=u)}/>\n" for u in self.units())
        out = f"  <UnitDefinitions>\n{units}  </UnitDefinitions>\n" if units else ""
        return out + "  <DefaultExperiment" + self._attrs(startTime=0.0) + "/>\n"

    def _header(self) -> str:
        from .. import __version__

        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        token = "instantiationToken" if self.version == 3 else "guid"
        return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription'
                + self._attrs(fmiVersion="3.0" if self.version == 3 else "2.0",
                              modelName=self.name, **{token: self.token},
                              description=self.description,
                              generationTool=f"featherbond {__version__} (featherbond.fmi)",
                              generationDateAndTime=stamp,
                              variableNamingConvention="structured")
                + (self._attrs(numberOfEventIndicators=0) if self.version == 2 else "")
                + ">\n")

    def _md3(self) -> str:
        L = [self._header()]
        if self.kind == "me":
            L.append(f"  <ModelExchange{self._attrs(modelIdentifier=self.ident)}"
                     ' canGetAndSetFMUState="false" canSerializeFMUState="false"'
                     ' providesDirectionalDerivatives="false"/>\n')
        else:
            L.append(f"  <CoSimulation{self._attrs(modelIdentifier=self.ident)}"
                     ' canHandleVariableCommunicationStepSize="true"'
                     ' canGetAndSetFMUState="false" canSerializeFMUState="false"'
                     ' providesDirectionalDerivatives="false"'
                     ' hasEventMode="false" providesIntermediateUpdate="false"/>\n')
        L.append(self._units_and_experiment())
        L.append("  <ModelVariables>\n")
        L.append('    <Float64 name="time" valueReference="0" causality="independent"'
                 ' variability="continuous" description="time"/>\n')
        for v in self.vars:
            a: dict[str, Any] = {"name": v.fmi, "valueReference": v.vr,
                                 "description": v.description}
            if v.role == "state":
                a.update(causality="local", variability="continuous", initial="exact",
                         start=repr(v.start), nominal=repr(v.nominal))
            elif v.role == "derivative":
                a.update(causality="local", variability="continuous", initial="calculated",
                         derivative=v.derivative_of)
            elif v.role == "input":
                a.update(causality="input", variability="continuous", start=repr(v.start))
            elif v.role == "output":
                a.update(causality="output", variability="continuous", initial="calculated")
            else:
                a.update(causality="parameter", variability="tunable", start=repr(v.start))
            if v.unit:
                a["unit"] = v.unit
            L.append(f"    <Float64{self._attrs(**a)}/>\n")
        L.append("  </ModelVariables>\n  <ModelStructure>\n")
        for i in range(self.ny):
            L.append(f"    <Output valueReference=\"{self.vr_y + i}\""
                     f" dependencies=\"{' '.join(map(str, self._deps(i, 'g', False)))}\"/>\n")
        for i in range(self.nx):
            L.append(f"    <ContinuousStateDerivative valueReference=\"{self.vr_dx + i}\""
                     f" dependencies=\"{' '.join(map(str, self._deps(i, 'f', False)))}\"/>\n")
        for i in range(self.ny):
            L.append(f"    <InitialUnknown valueReference=\"{self.vr_y + i}\""
                     f" dependencies=\"{' '.join(map(str, self._deps(i, 'g', True)))}\"/>\n")
        for i in range(self.nx):
            L.append(f"    <InitialUnknown valueReference=\"{self.vr_dx + i}\""
                     f" dependencies=\"{' '.join(map(str, self._deps(i, 'f', True)))}\"/>\n")
        L.append("  </ModelStructure>\n</fmiModelDescription>\n")
        return "".join(L)

    def _md2(self) -> str:
        L = [self._header()]
        files = "".join(f'      <File name="{f}"/>\n' for f in self.c_sources())
        if self.kind == "me":
            L.append(f"  <ModelExchange{self._attrs(modelIdentifier=self.ident)}"
                     ' canGetAndSetFMUstate="false" canSerializeFMUstate="false"'
                     ' providesDirectionalDerivative="false">\n')
            L.append(f"    <SourceFiles>\n{files}    </SourceFiles>\n  </ModelExchange>\n")
        else:
            L.append(f"  <CoSimulation{self._attrs(modelIdentifier=self.ident)}"
                     ' canHandleVariableCommunicationStepSize="true"'
                     ' canGetAndSetFMUstate="false" canSerializeFMUstate="false"'
                     ' providesDirectionalDerivative="false">\n')
            L.append(f"    <SourceFiles>\n{files}    </SourceFiles>\n  </CoSimulation>\n")
        L.append(self._units_and_experiment())
        L.append("  <ModelVariables>\n")
        by_vr = {v.vr: v for v in self.vars}
        for v in self.vars:
            a: dict[str, Any] = {"name": v.fmi, "valueReference": v.vr,
                                 "description": v.description}
            real: dict[str, Any] = {}
            if v.role == "state":
                a.update(causality="local", variability="continuous", initial="exact")
                real.update(start=repr(v.start), nominal=repr(v.nominal))
            elif v.role == "derivative":
                a.update(causality="local", variability="continuous", initial="calculated")
                assert v.derivative_of is not None
                real.update(derivative=by_vr[v.derivative_of].index)
            elif v.role == "input":
                a.update(causality="input", variability="continuous")
                real.update(start=repr(v.start))
            elif v.role == "output":
                a.update(causality="output", variability="continuous", initial="calculated")
            else:
                a.update(causality="parameter", variability="tunable", initial="exact")
                real.update(start=repr(v.start))
            if v.unit:
                real["unit"] = v.unit
            L.append(f"    <ScalarVariable{self._attrs(**a)}>\n"
                     f"      <Real{self._attrs(**real)}/>\n    </ScalarVariable>\n")
        L.append("  </ModelVariables>\n  <ModelStructure>\n")

        def idx(vrs: list[int]) -> str:
            return " ".join(str(by_vr[r].index) for r in vrs)

        def unknown(vr: int, deps: list[int]) -> str:
            return f'      <Unknown index="{by_vr[vr].index}" dependencies="{idx(deps)}"/>\n'

        if self.ny:
            L.append("    <Outputs>\n")
            L += [unknown(self.vr_y + i, self._deps(i, "g", False)) for i in range(self.ny)]
            L.append("    </Outputs>\n")
        if self.nx:
            L.append("    <Derivatives>\n")
            L += [unknown(self.vr_dx + i, self._deps(i, "f", False)) for i in range(self.nx)]
            L.append("    </Derivatives>\n")
        if self.ny or self.nx:
            L.append("    <InitialUnknowns>\n")
            rows = [(self.vr_y + i, self._deps(i, "g", True)) for i in range(self.ny)]
            rows += [(self.vr_dx + i, self._deps(i, "f", True)) for i in range(self.nx)]
            L += [unknown(vr, d) for vr, d in sorted(rows, key=lambda r: by_vr[r[0]].index)]
            L.append("    </InitialUnknowns>\n")
        L.append("  </ModelStructure>\n</fmiModelDescription>\n")
        return "".join(L)

    def c_sources(self) -> list[str]:
        return ["fb_model.c", f"fmi{self.version}_wrapper.c"]

    def config_header(self) -> str:
        def arr(v: np.ndarray) -> str:
            return "{" + ", ".join(repr(float(a)) for a in v) + "}" if v.size else "{0.0}"

        sz = {k: max(getattr(self.F, k)(), getattr(self.G, k)())
              for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
        return "\n".join([
            f"/* generated by featherbond.fmi for model {self.name!r}: do not edit */",
            "#ifndef FB_CONFIG_H", "#define FB_CONFIG_H",
            f'#define FB_TOKEN "{self.token}"',
            f"#define FB_HAS_ME {int(self.kind == 'me')}",
            f"#define FB_HAS_CS {int(self.kind == 'cs')}",
            f"#define FB_NX {self.nx}", f"#define FB_NU {self.nu}",
            f"#define FB_NY {self.ny}", f"#define FB_NP {self.np}",
            f"#define FB_VR_X {self.vr_x}u", f"#define FB_VR_DX {self.vr_dx}u",
            f"#define FB_VR_U {self.vr_u}u", f"#define FB_VR_Y {self.vr_y}u",
            f"#define FB_VR_P {self.vr_p}u",
            f"#define FB_SZ_ARG {max(sz['sz_arg'], 4)}",
            f"#define FB_SZ_RES {max(sz['sz_res'], 1)}",
            f"#define FB_SZ_IW {sz['sz_iw']}", f"#define FB_SZ_W {sz['sz_w']}",
            f"#define FB_CS_RTOL {self.cs_rtol!r}",
            "#define FB_CS_MAX_STEPS 10000000L",
            f"#define FB_X0 {arr(self.x0)}", f"#define FB_U0 {arr(self.u0)}",
            f"#define FB_P0 {arr(self.p0)}", f"#define FB_NOMINAL {arr(self.nominal)}",
            "#endif", ""])

    def build_description(self) -> str:
        files = "".join(f'      <SourceFile name="{f}"/>\n' for f in self.c_sources())
        return ('<?xml version="1.0" encoding="UTF-8"?>\n'
                '<fmiBuildDescription fmiVersion="3.0">\n'
                f"  <BuildConfiguration{self._attrs(modelIdentifier=self.ident)}>\n"
                '    <SourceFileSet language="C99">\n'
                f"{files}"
                "    </SourceFileSet>\n"
                "  </BuildConfiguration>\n"
                "</fmiBuildDescription>\n")


# ------------------------------------------------------------------------------------------
def _package_file(*parts: str) -> bytes:
    return resources.files("featherbond.fmi").joinpath(*parts).read_bytes()


_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
            3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}


def _write_tree(plan: _Plan, root: Path) -> None:
    """The FMU's directory tree, without the binary."""
    src = root / "sources"
    src.mkdir(parents=True)
    cg = ca.CodeGenerator("fb_model.c", {"with_header": True, "with_export": False})
    cg.add(plan.F)
    cg.add(plan.G)
    cg.generate(str(src) + os.sep)
    (src / "fb_config.h").write_text(plan.config_header())
    for name in ("fb_core.h", f"fmi{plan.version}_wrapper.c"):
        (src / name).write_bytes(_package_file("c", name))
    for name in _HEADERS[plan.version]:
        (src / name).write_bytes(_package_file("headers", name))
    lic = _package_file("headers", "LICENSE.txt")
    (src / "LICENSE-FMI-headers.txt").write_bytes(lic)
    docs = root / "documentation" / "licenses"
    docs.mkdir(parents=True)
    (docs / "FMI-headers-BSD-2-Clause.txt").write_bytes(lic)
    if plan.version == 3:
        (src / "buildDescription.xml").write_text(plan.build_description())
    (root / "modelDescription.xml").write_text(plan.model_description())


def _compile(plan: _Plan, root: Path, compiler: str, opt: str, timeout: float) -> None:
    src = root / "sources"
    out_dir = root / "binaries" / plan.binaries
    out_dir.mkdir(parents=True)
    lib = out_dir / (plan.ident + plan.ext)
    cmd = compiler.split() + ["-shared", "-fPIC", opt, "-fvisibility=hidden",
                              "-I", str(src), "-o", str(lib)]
    cmd += [str(src / f) for f in plan.c_sources()] + ["-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise FMUCompileError(f"FMU export: the C compiler could not run ({exc}); the "
                              f"generated sources are kept in {src}", sources=str(src),
                              compiler_output=str(exc)) from None
    if proc.returncode != 0 or not lib.exists():
        msg = (proc.stderr or proc.stdout).strip()
        raise FMUCompileError(
            f"FMU export: compiling {plan.ident} failed ({' '.join(cmd[:1])} exit "
            f"{proc.returncode}); the generated sources are kept in {src}; compiler said:\n"
            f"{msg[-4000:]}", sources=str(src), compiler_output=msg)


def _pack(root: Path, target: Path) -> None:
    """Zip ``root`` into ``target`` through a temporary file in the same folder, renamed at
    the end: a half-written FMU never stands at ``target``."""
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}-", suffix=".fmu.part",
                               dir=str(target.parent))
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for p in sorted(root.rglob("*")):
                if p.is_file():
                    zf.write(p, p.relative_to(root).as_posix())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def export_fmu(model: CompiledModel, path: str | os.PathLike[str], *, kind: str = "me",
               fmi_version: int = 3, name: str | None = None, nominals: Any = None,
               description: str = "", cs_rtol: float = 1e-6, compiler: str | None = None,
               optimization: str = "-O1", compile_timeout: float = 600.0) -> FMUInfo:
    """Write ``model`` as an FMU at ``path``.

    Parameters
    ----------
    model : CompiledModel
        Any compiled featherbond model; its current parameter values (e.g. after
        :meth:`~featherbond.bondgraph.CompiledModel.with_params`) become the start values.
    path : path-like
        Target file; must end in ``.fmu``. Written through a temporary file and renamed.
    kind : {"me", "cs"}
        ``"me"`` model exchange (the importer integrates), ``"cs"`` co-simulation (the FMU
        integrates with its own adaptive Dormand-Prince 5(4) solver).
    fmi_version : {3, 2}
        FMI 3.0 (default) or FMI 2.0.
    name : str, optional
        Model name (default the model's); the model identifier is made from it.
    nominals : float, sequence or mapping, optional
        Nominal magnitude of each state (default 1): importers scale their absolute
        tolerances by it (``atol_i = rtol * nominal_i`` in FMPy); give small values for
        small states (e.g. charges of 1e-11 C).
    description : str, optional
    cs_rtol : float
        Relative tolerance of the co-simulation solver when the importer sets none.
    compiler : str, optional
        C compiler command (default :func:`find_compiler`).
    optimization : str
        Optimization flag passed to the compiler.

    Returns
    -------
    FMUInfo

    Raises
    ------
    UnsupportedModelError
        A bad option, or a model the FMU cannot represent (a non-finite start value, two
        names that collide); raised before any file is written.
    FMUCompileError
        No C compiler, or compilation failed: the generated sources are kept (the error
        names the folder) and the compiler's message is in the error.
    """
    import time

    t0 = time.perf_counter()
    target = Path(path)
    if target.suffix != ".fmu":
        raise UnsupportedModelError(f"FMU export: the target {str(target)!r} must end in .fmu",
                                    culprit=str(target))
    if not target.parent.is_dir():
        raise UnsupportedModelError(f"FMU export: the folder {str(target.parent)!r} does not "
                                    f"exist", culprit=str(target.parent))
    plan = _Plan(model, int(fmi_version), str(kind), name or "", nominals, description,
                 float(cs_rtol))
    cc = compiler or find_compiler()
    if cc is None:
        raise FMUCompileError("FMU export: no C compiler found (set CC, or install cc, gcc or "
                              "clang); nothing was written")
    build = Path(tempfile.mkdtemp(prefix=f"featherbond-fmu-{plan.ident}-"))
    root = build / "fmu"
    keep = False
    try:
        _write_tree(plan, root)
        t1 = time.perf_counter()
        try:
            _compile(plan, root, cc, optimization, compile_timeout)
        except FMUCompileError:
            keep = True
            raise
        t2 = time.perf_counter()
        _pack(root, target)
        t3 = time.perf_counter()
    finally:
        if not keep:
            shutil.rmtree(build, ignore_errors=True)
    by_role = {r: {v.name: v.fmi for v in plan.vars if v.role == r}
               for r in ("state", "input", "output", "parameter")}
    merged = dict(by_role["parameter"])
    for r in ("output", "input", "state"):
        merged.update(by_role[r])
    return FMUInfo(target, plan.ident, plan.version, plan.kind, plan.nx, plan.nu, plan.ny,
                   plan.np, by_role["state"], by_role["input"], by_role["output"],
                   by_role["parameter"], merged,
                   {"generate": t1 - t0, "compile": t2 - t1, "pack": t3 - t2})
