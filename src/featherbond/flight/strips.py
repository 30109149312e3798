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

``a`` is the strip's attached lift slope: on a tail the lifting-line slope
``a0 / (1 + a0 / (pi e AR))`` of its aspect ratio; on a wing, by default, the local slope
of a spanwise lifting-line solution of the planform (``spanwise_lift_slopes``), which
falls toward the tip. The flat plate's normal force is Hoerner's ``C_N = 2 sin(alpha)``.
``C_D >= 0`` everywhere, so every strip is passive.

Spanwise loading per load case (``roll_slope``): a rolling (antisymmetric) load has a
stronger induced downwash than a symmetric one, so its local slope ``a_p`` is lower. The
part of ``w_n`` that the body's roll rate makes, ``w_p = -(r x n)_x p``, enters the
attached lift with the ratio ``a_p / a``: the attached part sees
``w_n - (1 - a_p / a) w_p``. Only the lift's size changes, never its direction, so the
strip stays passive.

Unsteady lag (optional, Jones' two-state form, ``s = 2 V t / c``): the attached
(circulatory) part sees a lagged normal velocity
``w_c = (1 - A1 - A2) w_n + x1 + x2``, ``x_k' = b_k (2 V / c) (A_k w_n - x_k)``
(Wagner: ``A = (0.165, 0.335)``, ``b = (0.0455, 0.3)``; Kuessner: ``A = (0.5, 0.5)``,
``b = (0.13, 1.0)``), ``s_c = (w_c cos delta + w_a sin delta) / V`` (``w_n`` here is the
roll-corrected one). The lag moves the
lift's size, never its direction: the strip stays passive.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..bondgraph import BondGraph, MSf, R, Zero
from ..bondgraph.errors import ParameterError
from ..uav.multibody import flow_into
from .geometry import SPANWISE_LOADINGS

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


def _check_positive(**values: float) -> None:
    for name, v in values.items():
        if not math.isfinite(v) or v <= 0:
            raise ParameterError(f"{name} = {v!r} must be positive and finite", parameter=name)


def _downwash(edges: np.ndarray, px: np.ndarray | float, py: np.ndarray) -> np.ndarray:
    """Downwash (positive down, per unit circulation) at the points ``(px, py)`` (``px``
    aft of the bound vortices on ``x = 0``, in their plane) of the horseshoes whose bound
    vortices span ``[edges[k], edges[k+1]]`` and whose trailing legs run to ``+inf``."""
    px = np.broadcast_to(np.asarray(px, dtype=float), py.shape)[:, None]
    d = np.zeros((py.size, edges.size - 1))
    for sign, ye in ((1.0, edges[:-1]), (-1.0, edges[1:])):
        dy = py[:, None] - ye[None, :]
        d += sign * (1.0 + px / np.hypot(dy, px)) / (4 * math.pi * dy)
    ahead = px > 0
    if np.any(ahead):
        xs = np.where(ahead, px, 1.0)
        ya, yb = edges[None, :-1] - py[:, None], edges[None, 1:] - py[:, None]
        bound = (yb / np.hypot(yb, xs) - ya / np.hypot(ya, xs)) / (4 * math.pi * xs)
        d += np.where(ahead, bound, 0.0)
    return d


@functools.lru_cache(maxsize=32)
def _loading(span: float, chord: float, stations: int, method: str, a0: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Station edges and midpoints and the section lift coefficients per unit ``alpha``
    (symmetric) and per unit ``p / V`` (rolling) of the lifting-line solution."""
    n = 2 * stations
    edges = -0.5 * span * np.cos(np.linspace(0.0, math.pi, n + 1))
    y = 0.5 * (edges[1:] + edges[:-1])
    rhs = np.stack([np.ones(n), y], axis=1)  # alpha = 1 and alpha = y (per unit p / V)
    if method == "weissinger":  # tangency at 3/4 chord: alpha = d Gamma / V
        d = _downwash(edges, 0.5 * chord, y)
        cl = np.linalg.solve(0.5 * chord * d, rhs)  # c_l = 2 Gamma / (V c)
    else:  # Prandtl: c_l = a0 (alpha - d Gamma / V), d on the lifting line
        d = _downwash(edges, 0.0, y)
        cl = np.linalg.solve(np.eye(n) + 0.5 * a0 * chord * d, a0 * rhs)
    for a in (edges, y, cl):
        a.setflags(write=False)  # cached: shared by every caller
    return edges, y, cl[:, 0], cl[:, 1]


def tail_downwash_gradient(span: float, chord: float, distance: float, tail_span: float,
                           method: str = "weissinger", stations: int = 200,
                           a0: float = 2 * math.pi) -> float:
    """``d(epsilon)/d(alpha)`` of the wing's symmetric loading at a tail in its plane.

    The wing's lifting-line solution (``spanwise_lift_slopes``, ``method``) per unit
    incidence, its horseshoes' downwash ``w / V`` (bound and trailing vortices) averaged
    over the tail's span at ``distance`` behind the wing's quarter-chord line. ``"strip"``
    returns 0 (classic strip theory has no downwash at the tail).

    Parameters
    ----------
    span, chord : float
        The wing's full span and chord (m).
    distance : float
        From the wing's quarter-chord line to the tail's (m).
    tail_span : float
        The tail's span (m).
    method : {"weissinger", "prandtl", "strip"}
    stations : int
        Horseshoes per half span (>= 8).
    a0 : float
        Section lift slope of ``"prandtl"`` (per rad).

    Returns
    -------
    float
        The downwash angle per unit wing incidence at the tail.

    Raises
    ------
    ParameterError
        For a non-positive span, chord, distance or tail span, or an unknown method.
    """
    _check_positive(span=span, chord=chord, distance=distance, tail_span=tail_span, a0=a0)
    if method not in SPANWISE_LOADINGS:
        raise ParameterError(f"spanwise_loading = {method!r}: choose one of "
                             f"{', '.join(SPANWISE_LOADINGS)}", parameter="spanwise_loading")
    if isinstance(stations, bool) or int(stations) != stations or stations < 8:
        raise ParameterError(f"stations = {stations!r} must be a whole number >= 8",
                             parameter="stations")
    if method == "strip":
        return 0.0
    edges, _, cl_sym, _ = _loading(span, chord, int(stations), method, a0)
    pts = (np.arange(40) + 0.5) / 40 * tail_span - 0.5 * tail_span
    w = _downwash(edges, distance, pts) @ (0.5 * chord * cl_sym)  # Gamma / V = c c_l / 2
    return float(np.mean(w))


def spanwise_lift_slopes(span: float, chord: float, root_offset: float, strips: int,
                         method: str = "weissinger", stations: int = 200,
                         a0: float = 2 * math.pi, centre: bool = True
                         ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Per-strip lift slopes of a flat rectangular wing from a spanwise lifting-line
    solution, computed once from the planform.

    The full span ``b`` (the torso's gap included: it carries lift) is cut into
    ``2 * stations`` cosine-spaced horseshoe vortices (bound vortex on the quarter-chord
    line, trailing legs to infinity aft) and solved for two load cases, a uniform
    incidence ``alpha`` (symmetric) and a roll rate ``p`` (incidence ``p y / V``,
    antisymmetric):

    ``"weissinger"``
        Weissinger's extended lifting line (the 3/4-chord method): flow tangency at the
        three-quarter-chord point of each station, bound vortices included. It accounts for
        the chord, so it holds at moderate aspect ratio; its 2-D limit is the flat plate's
        ``2 pi``.
    ``"prandtl"``
        Prandtl's lifting line: ``c_l = a0 (alpha - alpha_i)`` with the induced angle of the
        trailing vortices on the lifting line.
    ``"strip"``
        No spanwise solution: every strip gets ``lifting_line_slope(b / c)`` in both cases
        (classic strip theory, the upper bound of the roll damping).

    One wing's ``strips`` strips cover ``[root_offset, b/2]`` evenly with midpoints
    ``y_j``; the solution is integrated over each strip: ``a_j = int c_l dy / (alpha dy_j)``
    and ``a_p,j = int c_l y dy / ((p / V) y_j^2 dy_j)``, so that the strips' lift and
    rolling moment are those of the solution at any strip count. With ``centre`` the
    innermost strip's integral starts at ``y = 0``: it carries the centre section's
    (the torso's) share of the load, which has no element of its own.

    Parameters
    ----------
    span, chord, root_offset : float
        Full span ``b``, chord ``c`` and the strips' root offset ``y_r`` (m).
    strips : int
        Strips per wing (>= 1).
    method : {"weissinger", "prandtl", "strip"}
    stations : int
        Horseshoe vortices per half span of the solution (>= 8).
    a0 : float
        Section lift slope (per rad) of ``"prandtl"`` and ``"strip"``.
    centre : bool
        Put the centre section's load ``[0, y_r]`` on the innermost strip.

    Returns
    -------
    symmetric, roll : tuple of float
        The strips' slopes (per rad), root to tip, for the symmetric and the rolling load.

    Raises
    ------
    ParameterError
        For a non-physical planform (non-positive span or chord, a root offset outside
        ``[0, b/2)``), a strip or station count that is not a whole number >= 1 (>= 8),
        or an unknown method.
    """
    _check_positive(span=span, chord=chord, a0=a0)
    if not math.isfinite(root_offset) or not 0 <= root_offset < span / 2:
        raise ParameterError(f"root_offset = {root_offset!r} must lie in [0, span/2)",
                             parameter="root_offset")
    if isinstance(strips, bool) or int(strips) != strips or strips < 1:
        raise ParameterError(f"strips = {strips!r} must be a whole number >= 1",
                             parameter="strips")
    if isinstance(stations, bool) or int(stations) != stations or stations < 8:
        raise ParameterError(f"stations = {stations!r} must be a whole number >= 8",
                             parameter="stations")
    if method not in SPANWISE_LOADINGS:
        raise ParameterError(f"spanwise_loading = {method!r}: choose one of "
                             f"{', '.join(SPANWISE_LOADINGS)}", parameter="spanwise_loading")
    m = int(strips)
    if method == "strip":
        a = lifting_line_slope(span / chord, a0=a0)
        return (a,) * m, (a,) * m
    edges, y, cl_sym, cl_roll = _loading(span, chord, int(stations), method, a0)
    width = (0.5 * span - root_offset) / m
    sym, roll = [], []
    for j in range(m):
        a, b_ = root_offset + j * width, root_offset + (j + 1) * width
        yj = 0.5 * (a + b_)  # the strip's midpoint, where the model puts its load
        if j == 0 and centre:
            a = 0.0  # the centre section's load, on the innermost strip
        ov = np.clip(np.minimum(edges[1:], b_) - np.maximum(edges[:-1], a), 0.0, None)
        sym.append(float(np.sum(cl_sym * ov)) / width)
        roll.append(float(np.sum(cl_roll * y * ov)) / (yj**2 * width))
    return tuple(sym), tuple(roll)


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
              area_factor: str = "1", rho: str = "rho", roll_slope: float | None = None,
              downwash: str | None = None) -> None:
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
    roll_slope : float, optional
        The strip's attached lift slope (per rad) for the part of its incidence that the
        body's roll rate makes (an antisymmetric load, ``spanwise_lift_slopes``);
        ``None``: ``coeffs.slope`` for it too.
    downwash : str, optional
        The air's velocity along ``-n`` at the strip that another surface induces (m/s), an
        expression (the wing's downwash at a tail): a further flow source on ``w_n``, like
        the wind.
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
        if axis is n and downwash is not None:
            g.add(MSf(f"{junction}_downwash", f"-({downwash})"))
            g.connect(f"{junction}_downwash", junction)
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
    roll_x = cross(r, n)[0]
    if roll_slope is not None and not _is_zero(roll_x):
        if not math.isfinite(roll_slope) or roll_slope <= 0:
            raise ParameterError(f"roll_slope = {roll_slope!r} must be positive",
                                 parameter="roll_slope")
        kappa = 1.0 - roll_slope / coeffs.slope
        g.signal(f"{name}_wp", f"-({roll_x})*wx.f")
        g.signal(f"{name}_we", f"{wn} - {kappa!r}*{name}_wp")
        wn_att = f"{name}_we"
    else:
        wn_att = wn
    if lag is None:
        wc = wn_att
    else:
        a1, a2, b1, b2 = LAGS[lag]
        for k, (ak, bk) in enumerate(((a1, b1), (a2, b2)), 1):
            g.integrator(f"{name}_lag{k}",
                         f"{bk!r}*2*{v}/({chord})*({ak!r}*{wn_att} - {name}_lag{k})")
        g.signal(f"{name}_wc", f"{1 - a1 - a2!r}*{wn_att} + {name}_lag1 + {name}_lag2")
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
