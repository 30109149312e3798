"""Strip (blade-element) aerodynamics as bond-graph elements.

A *strip* is a piece of lifting surface of area ``S_j`` at a point ``r`` of the body (or
of a flapping wing), with a unit normal ``n`` and a unit chordwise direction ``a``
(pointing aft). The air's velocity relative to the strip, in the plane ``(a, n)``, is::

    w_n = n . (W_b - v_P),      w_a = a . (W_b - v_P),      v_P = v + omega x r (+ flap)

with ``W_b`` the world wind seen in body axes. Each component is the flow of a
0-junction: a modulated flow source brings the wind, MTFs bring the body's (and the flap
hinge's) velocities, with moduli ``-n_i`` for ``v_i`` and ``-(r x n)_k`` for ``omega_k``
(``n . (omega x r) = omega . (r x n)``), so the strip's force acts at ``r`` and its
moment on the body follows from the same moduli (power conjugacy).

Law (a resistive two-port: two R elements whose laws read each other's flow). With
``V = sqrt(w_n^2 + w_a^2 + eps^2)`` and ``k = rho S_j / 2``, the force on the strip is::

    F_n = k V (C_D w_n + C_L w_a),      F_a = k V (C_D w_a - C_L w_n)

drag along the relative wind, lift normal to it; the power the strip takes from the
motion relative to the air is ``F_n w_n + F_a w_a = k C_D V^3 >= 0`` whatever ``C_L``
(lift does no work in the air's frame). Coefficients, with ``sin``/``cos`` of the
incidence ``alpha + delta`` (``delta`` a fixed incidence, twist or elevator) taken from
the velocities (no ``atan2``)::

    C_L = (1 - sigma) a s_c c + sigma 2 s c            (attached | flat plate)
    C_D = C_D0 + (1 - sigma) (a s_c c)^2 / (pi e_o AR) + sigma 2 s^2
    sigma = s^8 / (s^8 + sin(alpha_s)^8)               (a smooth blend, up to 90 deg)

``a`` is the lifting-line slope ``a0 / (1 + a0 / (pi e AR))`` of the surface's aspect
ratio; the flat plate's normal force is Hoerner's ``C_N = 2 sin(alpha)``. ``C_D >= 0``
everywhere, so every strip is passive.

Unsteady lag (optional, Jones' two-state form, ``s = 2 V t / c``): the attached
(circulatory) part sees a lagged normal velocity
``w_c = (1 - A1 - A2) w_n + x1 + x2``, ``x_k' = b_k (2 V / c) (A_k w_n - x_k)``
(Wagner: ``A = (0.165, 0.335)``, ``b = (0.0455, 0.3)``; Kuessner: ``A = (0.5, 0.5)``,
``b = (0.13, 1.0)``), ``s_c = (w_c cos delta + w_a sin delta) / V``. The lag moves the
lift's size, never its direction: the strip stays passive.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..bondgraph import BondGraph, MSf, R, Zero
from ..bondgraph.errors import ParameterError
from ..uav.multibody import flow_into

#: Jones' two-state approximations: (A1, A2, b1, b2)
LAGS: dict[str, tuple[float, float, float, float]] = {
    "wagner": (0.165, 0.335, 0.0455, 0.3),
    "kuessner": (0.5, 0.5, 0.13, 1.0),
}
#: regularisation of the relative speed (m/s): the law stays smooth at zero air speed
EPS_SPEED = 1e-6


def lifting_line_slope(aspect_ratio: float, a0: float = 2 * math.pi, e: float = 1.0) -> float:
    """Lift slope (per rad) of a wing of aspect ratio ``AR`` by lifting-line theory,
    ``a0 / (1 + a0 / (pi e AR))``.

    Raises
    ------
    ParameterError
        For a non-positive or non-finite aspect ratio, section slope or efficiency.
    """
    for name, v in (("aspect_ratio", aspect_ratio), ("a0", a0), ("e", e)):
        if not math.isfinite(v) or v <= 0:
            raise ParameterError(f"{name} = {v!r} must be positive and finite", parameter=name)
    return a0 / (1.0 + a0 / (math.pi * e * aspect_ratio))


@dataclass(frozen=True)
class StripCoefficients:
    """The aerodynamic coefficients of one lifting surface.

    Parameters
    ----------
    slope : float
        Attached-flow lift slope (per rad), from :func:`lifting_line_slope`.
    cd0 : float
        Profile drag coefficient.
    aspect_ratio, oswald : float
        For the induced drag ``C_L^2 / (pi e_o AR)``.
    stall_deg : float
        Incidence (deg) where the blend is half attached, half flat plate.
    """

    slope: float
    cd0: float
    aspect_ratio: float
    oswald: float = 0.9
    stall_deg: float = 14.0

    def __post_init__(self) -> None:
        for name in ("slope", "aspect_ratio", "oswald", "stall_deg"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise ParameterError(f"strip {name} = {v!r} must be positive",
                                     parameter=name)
        if not math.isfinite(self.cd0) or self.cd0 < 0:
            raise ParameterError(f"strip cd0 = {self.cd0!r} must be >= 0 (a passive strip)",
                                 parameter="cd0")
        if self.stall_deg >= 90:
            raise ParameterError(f"stall_deg = {self.stall_deg} must be below 90",
                                 parameter="stall_deg")


def _mul(a: str, b: str) -> str:
    """The product of two expressions, ``"0"`` when one of them is a literal zero."""
    if _is_zero(a) or _is_zero(b):
        return "0"
    return f"({a})*({b})"


def _is_zero(e: str) -> bool:
    try:
        return float(e) == 0.0
    except ValueError:
        return False


def cross(r: Sequence[str], n: Sequence[str]) -> tuple[str, str, str]:
    """``r x n`` of two vectors of expressions."""
    out = []
    for i, j in ((1, 2), (2, 0), (0, 1)):
        a, b = _mul(r[i], n[j]), _mul(r[j], n[i])
        if _is_zero(a) and _is_zero(b):
            out.append("0")
        elif _is_zero(b):
            out.append(a)
        elif _is_zero(a):
            out.append(f"-{b}")
        else:
            out.append(f"{a} - {b}")
    return out[0], out[1], out[2]


def add_strip(g: BondGraph, name: str, *, r: Sequence[str], n: Sequence[str],
              a: Sequence[str], area: str, chord: str, coeffs: StripCoefficients,
              wind_up: str, zb: Sequence[str] = ("zb_x", "zb_y", "zb_z"),
              delta: str = "0", lag: str | None = None, flap: Mapping[str, str] | None = None,
              area_factor: str = "1", rho: str = "rho") -> None:
    """Add one strip to ``g`` (which has the body's 1-junctions ``vx vy vz wx wy wz``).

    Parameters
    ----------
    g : BondGraph
    name : str
        Prefix of the strip's elements, signals and states.
    r, n, a : sequences of 3 expressions
        Position (m), unit normal and unit aft chordwise direction, in body axes.
    area, chord : str
        The strip's area (m^2) and chord (m), expressions.
    coeffs : StripCoefficients
    wind_up : str
        The world vertical wind at the strip (m/s), an expression (an input's name).
    zb : three expressions
        World up in body axes.
    delta : str
        Fixed incidence of the chord (rad): twist, wing incidence or elevator.
    lag : {None, "wagner", "kuessner"}
        Jones' two-state unsteady lag of the attached lift.
    flap : mapping, optional
        ``junction -> modulus`` of further velocities the strip's point moves with along
        ``n`` (``a`` is not moved by them), e.g. the flap hinge ``{"w": "s"}``.
    area_factor : str
        The share of the area that carries load (the feathers' vents).
    rho : str
        Air density (kg/m^3).
    """
    if lag is not None and lag not in LAGS:
        raise ParameterError(f"lag = {lag!r}: choose None or one of {', '.join(LAGS)}",
                             parameter="lag")
    jn, ja, rn, ra = f"{name}_n", f"{name}_a", f"{name}_Rn", f"{name}_Ra"
    for junction, axis in ((jn, n), (ja, a)):
        g.add(Zero(junction))
        up = " + ".join(_mul(axis[k], zb[k]) for k in range(3) if not _is_zero(axis[k]))
        g.add(MSf(f"{junction}_wind", f"({wind_up})*({up or '0'})"))
        g.connect(f"{junction}_wind", junction)
        rxn = cross(r, axis)
        for k, c in enumerate("xyz"):
            if not _is_zero(axis[k]):
                flow_into(g, f"{junction}_T_v{c}", f"-({axis[k]})", f"v{c}", junction)
            if not _is_zero(rxn[k]):
                flow_into(g, f"{junction}_T_w{c}", f"-({rxn[k]})", f"w{c}", junction)
        if axis is n and flap:
            for src, mod in flap.items():
                flow_into(g, f"{junction}_T_{src}", f"-({mod})", src, junction)
    wn, wa, v = f"{name}_wn", f"{name}_wa", f"{name}_V"
    g.signal(wn, f"{rn}.f")
    g.signal(wa, f"{ra}.f")
    g.signal(v, f"sqrt({wn}**2 + {wa}**2 + {EPS_SPEED**2:.3g})")
    cd, sd = f"cos({delta})", f"sin({delta})"
    if lag is None:
        wc = wn
    else:
        a1, a2, b1, b2 = LAGS[lag]
        for k, (ak, bk) in enumerate(((a1, b1), (a2, b2)), 1):
            g.integrator(f"{name}_lag{k}",
                         f"{bk!r}*2*{v}/({chord})*({ak!r}*{wn} - {name}_lag{k})")
        g.signal(f"{name}_wc", f"{1 - a1 - a2!r}*{wn} + {name}_lag1 + {name}_lag2")
        wc = f"{name}_wc"
    s, c, sc = f"{name}_s", f"{name}_c", f"{name}_sc"
    g.signal(s, f"({wn}*{cd} + {wa}*{sd})/{v}")
    g.signal(c, f"({wa}*{cd} - {wn}*{sd})/{v}")
    g.signal(sc, f"({wc}*{cd} + {wa}*{sd})/{v}")
    ss = math.sin(math.radians(coeffs.stall_deg)) ** 8
    g.signal(f"{name}_sig", f"{s}**8/({s}**8 + {ss:.12g})")
    sig = f"{name}_sig"
    g.signal(f"{name}_CLa", f"{coeffs.slope!r}*{sc}*{c}")
    cla = f"{name}_CLa"
    g.signal(f"{name}_CL", f"(1 - {sig})*{cla} + {sig}*2*{s}*{c}")
    k_ind = 1.0 / (math.pi * coeffs.oswald * coeffs.aspect_ratio)
    g.signal(f"{name}_CD", f"{coeffs.cd0!r} + (1 - {sig})*{k_ind!r}*{cla}**2 + {sig}*2*{s}**2")
    g.signal(f"{name}_k", f"0.5*({rho})*({area})*({area_factor})")
    kk, cl, cdr = f"{name}_k", f"{name}_CL", f"{name}_CD"
    g.add(R(rn, law=f"{kk}*{v}*({cdr}*f + {cl}*{wa})"))
    g.add(R(ra, law=f"{kk}*{v}*({cdr}*f - {cl}*{wn})"))
    g.connect(jn, rn)
    g.connect(ja, ra)
    g.signal(f"{name}_power", f"{rn}.e*{rn}.f + {ra}.e*{ra}.f")
    # the strip's aerodynamic moment about the body origin, r x (F_n n + F_a a)
    rxn, rxa = cross(r, n), cross(r, a)
    for k, c in enumerate("xyz"):
        g.signal(f"{name}_M{c}", f"({rxn[k]})*{rn}.e + ({rxa[k]})*{ra}.e")
