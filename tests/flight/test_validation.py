"""Validation of the wing's aerodynamics against independent methods (issue 10): a
vortex-lattice method on the same planform, Glauert's Fourier-series lifting line, and
Garrick's thrust of a plunging airfoil. Each test is named after the case it checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import hankel2

import featherbond.bondgraph as fb
from featherbond.bondgraph import BondGraph, MSf, One
from featherbond.bondgraph.errors import ParameterError
from featherbond.flight import FlightGeometry, FlyingVehicle
from featherbond.flight.strips import (
    LAGS,
    StripCoefficients,
    add_strip,
    spanwise_lift_slopes,
    tail_downwash_gradient,
)
from featherbond.flight.trim import state_at
from featherbond.uav import VehicleParameters

#: AeroSandbox 4.2.10's vortex-lattice method on the same flat 2.2 m x 0.28 m planform
#: (full span, 40 x 8 panels, 5 m/s, sea-level air), printed by tests/flight/vlm_reference.py
#: (run in its own environment: see there). Moments about the vehicle's centre of mass,
#: which lies 2 cm behind the wing's quarter-chord line.
VLM_CL_ALPHA = 4.5996  # per rad, S = b c
VLM_ROLL_DAMPING = 2.3804  # N m s/rad at 5 m/s
VLM_CM_ALPHA_WING = 0.3640  # per rad, S = b c, c_ref = c, nose up positive
#: the same with the horizontal tail (0.5 m x 0.16 m, quarter chord 0.6 m behind the
#: centre of mass): the wing's downwash at the tail is in it
VLM_CM_ALPHA_WING_HTAIL = -0.2016

V = 5.0


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


def _wings(params: VehicleParameters, loading: str, strips: int = 8,
           with_tail: bool = False) -> FlyingVehicle:
    return FlyingVehicle.build(params, strips=strips, with_tail=with_tail,
                               geom=FlightGeometry(spanwise_loading=loading))


@pytest.fixture(scope="module")
def wings(params) -> FlyingVehicle:
    """The two wings with the default spanwise loading (Weissinger's lifting line)."""
    return _wings(params, "weissinger")


def _out(fv: FlyingVehicle, x: np.ndarray, name: str) -> float:
    return float(fv.model.output(x)[fv.system.outputs.index(name)])


def _qs(params: VehicleParameters) -> float:
    """Dynamic pressure times the VLM's reference area ``b c`` at 5 m/s."""
    return 0.5 * params["flight.air_density"] * V**2 * params["wing.span"] * params["wing.chord"]


def _lift_slope(fv: FlyingVehicle, params: VehicleParameters) -> float:
    """dF_z/d(alpha) / (q b c) at zero incidence."""
    da = 0.01
    fz = [_out(fv, state_at(fv, (V * math.cos(a), 0.0, -V * math.sin(a))), "aero_fz")
          for a in (-da, da)]
    return (fz[1] - fz[0]) / (2 * da) / _qs(params)


def _pitch_stiffness(fv: FlyingVehicle, params: VehicleParameters) -> float:
    """dC_m/d(alpha) about the centre of mass, nose up positive (body y points left, so
    nose up is -M_y), reference ``q b c c``."""
    da = 0.01
    my = [_out(fv, state_at(fv, (V * math.cos(a), 0.0, -V * math.sin(a))), "aero_My")
          for a in (-da, da)]
    return -(my[1] - my[0]) / (2 * da) / (_qs(params) * params["wing.chord"])


def _roll_damping(fv: FlyingVehicle) -> float:
    """-dL/dp (N m s/rad) at 5 m/s."""
    dp = 0.05
    mx = [_out(fv, state_at(fv, (V, 0.0, 0.0), (p, 0.0, 0.0)), "aero_Mx") for p in (-dp, dp)]
    return -(mx[1] - mx[0]) / (2 * dp)


# -- against the vortex-lattice method --------------------------------------------------


def test_lift_slope_is_within_15_percent_of_the_vortex_lattice(wings, params):
    """The two wings' dC_L/d(alpha) (4.56 per rad with the profile drag's share) against
    the VLM's 4.60."""
    assert abs(_lift_slope(wings, params) / VLM_CL_ALPHA - 1) < 0.15


def test_roll_damping_is_within_15_percent_of_the_vortex_lattice(wings):
    """L_p at 5 m/s with the spanwise loading per load case (2.34 N m s/rad) against the
    VLM's 2.38: strip theory's 3.81 was 60 % above it."""
    assert abs(_roll_damping(wings) / VLM_ROLL_DAMPING - 1) < 0.15


def test_pitch_stiffness_of_the_wing_is_within_15_percent_of_the_vortex_lattice(wings, params):
    """C_m_alpha of the two wings about the centre of mass (2 cm behind the quarter-chord
    line: destabilising, positive) against the VLM's 0.364 per rad. The strips put their
    load on the quarter-chord line; the VLM's aerodynamic centre lies 0.8 % of the chord
    ahead of it, which is most of the remaining gap."""
    cm = _pitch_stiffness(wings, params)
    assert cm > 0
    assert abs(cm / VLM_CM_ALPHA_WING - 1) < 0.15


def test_strip_theory_roll_damping_exceeds_the_vortex_lattice_by_more_than_15_percent(params):
    """The uncorrected case, kept visible: one lifting-line slope on every strip
    (``spanwise_loading="strip"``) gives 3.81 N m s/rad, 60 % above the VLM, because it
    ignores the stronger induced downwash of the rolling load and the tip's fall-off."""
    assert _roll_damping(_wings(params, "strip")) / VLM_ROLL_DAMPING > 1.15


def test_roll_damping_of_every_spanwise_loading_lies_below_the_strip_theory_bound(params):
    """The reference calls strip theory's L_p an upper bound: Prandtl's and Weissinger's
    lifting lines both give less, Weissinger's (which accounts for the chord) the least."""
    strip, prandtl, weissinger = (_roll_damping(_wings(params, m, strips=4))
                                  for m in ("strip", "prandtl", "weissinger"))
    assert weissinger < prandtl < strip


def test_tail_pitch_stiffness_in_the_wings_downwash_is_within_15_percent_of_the_vortex_lattice(
        params):
    """The horizontal tail's share of C_m_alpha (with tail minus without) against the VLM's
    (-0.2016 - 0.3640 = -0.566 per rad, the wing's downwash at the tail in it): the tail's
    own lifting-line slope and the downwash gradient of the wing's solution (0.37) give
    -0.560. Without the downwash (``"strip"``) the tail's share is nearly twice the VLM's."""
    vlm_tail = VLM_CM_ALPHA_WING_HTAIL - VLM_CM_ALPHA_WING
    tails = {}
    for loading in ("weissinger", "strip"):
        with_tail = _pitch_stiffness(_wings(params, loading, with_tail=True), params)
        tails[loading] = with_tail - _pitch_stiffness(_wings(params, loading), params)
    assert abs(tails["weissinger"] / vlm_tail - 1) < 0.15
    assert tails["strip"] / vlm_tail > 1.5


def test_far_downwash_is_twice_the_lifting_lines_induced_angle():
    """Behind the wing the trailing vortex sheet induces twice the downwash it induces on
    the lifting line itself (Trefftz plane): far behind the mid span, d(epsilon)/d(alpha)
    is twice Prandtl's induced angle there, ``1 - c_l(0) / a0`` per unit incidence."""
    span, chord = 2.2, 0.28
    far = tail_downwash_gradient(span, chord, 1e4 * span, 0.002 * span, "prandtl")
    sym, _ = spanwise_lift_slopes(span, chord, 0.0, 200, "prandtl", centre=False)
    induced = 1 - sym[0] / (2 * math.pi)
    assert far == pytest.approx(2 * induced, rel=0.01)
    assert tail_downwash_gradient(span, chord, 0.62, 0.5, "strip") == 0.0


# -- the spanwise solution against Glauert's Fourier series ----------------------------


def _glauert(aspect_ratio: float, load: str, terms: int = 40, a0: float = 2 * math.pi
             ) -> float:
    """Glauert's Fourier-series lifting line of a rectangular wing, ``Gamma = 2 b V sum
    A_n sin(n theta)``, ``y = -(b/2) cos(theta)``, by collocation at ``terms`` stations of
    the half span: the lift slope ``pi AR A_1`` (``load="alpha"``, odd ``n``) or the roll
    damping ``|dC_l/d(p b / 2V)| = pi AR |A_2| / 4`` (``load="roll"``, even ``n``,
    incidence ``(p/V) y = -(p b / 2V) cos(theta)``)."""
    mu = a0 / (4 * aspect_ratio)  # a0 c / (4 b)
    th = (np.arange(terms) + 0.5) * math.pi / (2 * terms)
    if load == "alpha":
        ns, rhs = 2 * np.arange(terms) + 1, mu * np.sin(th)
    else:
        ns, rhs = 2 * np.arange(1, terms + 1), -mu * np.sin(th) * np.cos(th)
    mat = np.sin(np.outer(th, ns)) * (mu * ns[None, :] + np.sin(th)[:, None])
    an = np.linalg.solve(mat, rhs)
    if load == "alpha":
        return float(math.pi * aspect_ratio * an[0])
    return float(math.pi * aspect_ratio * abs(an[0]) / 4)


def _solution_totals(aspect_ratio: float, method: str, strips: int = 8
                     ) -> tuple[float, float]:
    """Lift slope and ``-dC_l/d(p b/2V)`` of a rectangular wing of span 1 from the strips'
    slopes of :func:`spanwise_lift_slopes` (no root offset)."""
    sym, roll = spanwise_lift_slopes(1.0, 1.0 / aspect_ratio, 0.0, strips, method)
    w = 0.5 / strips
    y = (np.arange(strips) + 0.5) * w
    cla = 2 * float(np.sum(sym)) * w  # 2 sum a_j c w / (b c)
    # C_l = 2 sum a_p,j c w y_j (p / V) y_j / (b c b), and p / V = 2 (p b / 2V)
    clp = 4 * float(np.sum(np.array(roll) * y**2)) * w
    return cla, clp


@pytest.mark.parametrize("aspect_ratio", [4.0, 7.857, 12.0])
def test_prandtl_solution_matches_glauerts_fourier_series(aspect_ratio):
    """The discrete horseshoe solution (``"prandtl"``) of a rectangular wing against
    Glauert's Fourier-series solution of the same lifting-line equation: lift slope and
    roll damping within 0.5 % (the horseshoes' discretisation: 0.15 %)."""
    cla, clp = _solution_totals(aspect_ratio, "prandtl")
    assert cla == pytest.approx(_glauert(aspect_ratio, "alpha"), rel=5e-3)
    assert clp == pytest.approx(_glauert(aspect_ratio, "roll"), rel=5e-3)


def test_weissinger_solution_reaches_the_flat_plate_of_a_very_long_wing():
    """At aspect ratio 200 every strip away from the tips has the 2-D flat plate's slope
    2 pi (within 1 %): the 3/4-chord condition is thin-airfoil theory's. The rolling slopes
    keep each strip's rolling moment exact, so they are 2 pi times the ratio of the exact
    ``int y^2 dy`` over the strip to its midpoint value ``y_j^2 dy`` (4/3 on the first)."""
    sym, roll = spanwise_lift_slopes(1.0, 1.0 / 200, 0.0, 10, "weissinger", stations=400)
    assert np.allclose(sym[:6], 2 * math.pi, rtol=0.01)
    w = 0.05
    lo, hi = np.arange(6) * w, (np.arange(6) + 1) * w
    quadrature = (hi**3 - lo**3) / 3 / ((0.5 * (lo + hi)) ** 2 * w)
    assert np.allclose(roll[:6], 2 * math.pi * quadrature, rtol=0.02)


def test_spanwise_slopes_fall_toward_the_tip_and_are_lower_for_the_rolling_load(params):
    """Outside the innermost strip (which carries the centre section), each strip's slope
    falls toward the tip; the rolling load's slopes lie below the symmetric ones."""
    sym, roll = spanwise_lift_slopes(params["wing.span"], params["wing.chord"],
                                     params["body.root_offset"], 8, "weissinger")
    assert all(a > b for a, b in zip(sym[1:], sym[2:], strict=False))
    assert all(r < s for r, s in zip(roll, sym, strict=True))
    assert sym[-1] < 0.8 * sym[1]


@pytest.mark.parametrize("strips", [1, 3, 8, 16])
def test_wing_lift_and_roll_damping_do_not_depend_on_the_strip_count(params, strips):
    """The strips integrate one fixed solution, so the wing's lift slope is the same at any
    strip count (1e-9) and the roll damping within 3 % (the centre section's lever arm)."""
    b, c, yr = params["wing.span"], params["wing.chord"], params["body.root_offset"]
    ref_sym, ref_roll = spanwise_lift_slopes(b, c, yr, 32, "weissinger")
    sym, roll = spanwise_lift_slopes(b, c, yr, strips, "weissinger")
    assert sum(sym) / strips == pytest.approx(sum(ref_sym) / 32, rel=1e-9)

    def lp(r: tuple[float, ...]) -> float:
        m = len(r)
        y = yr + (np.arange(m) + 0.5) / m * (b / 2 - yr)
        return float(np.sum(np.array(r) * y**2)) / m

    assert lp(roll) == pytest.approx(lp(ref_roll), rel=0.03)


@pytest.mark.parametrize("kw, name", [({"span": -1.0}, "span"), ({"chord": 0.0}, "chord"),
                                      ({"root_offset": 1.2}, "root_offset"),
                                      ({"root_offset": -0.1}, "root_offset"),
                                      ({"strips": 0}, "strips"), ({"strips": 2.5}, "strips"),
                                      ({"stations": 4}, "stations"),
                                      ({"method": "vlm"}, "spanwise_loading")])
def test_nonphysical_planform_or_counts_get_a_named_error(kw, name):
    args = {"span": 2.2, "chord": 0.28, "root_offset": 0.05, "strips": 8, **kw}
    with pytest.raises(ParameterError) as err:
        spanwise_lift_slopes(**args)
    assert err.value.parameter == name


def test_unknown_spanwise_loading_gets_a_named_error():
    with pytest.raises(ParameterError) as err:
        FlightGeometry(spanwise_loading="vortex")
    assert err.value.parameter == "spanwise_loading"


@pytest.mark.parametrize("kw, name", [({"distance": 0.0}, "distance"),
                                      ({"tail_span": -0.5}, "tail_span"),
                                      ({"method": "vlm"}, "spanwise_loading"),
                                      ({"stations": 2}, "stations")])
def test_nonphysical_tail_downwash_geometry_gets_a_named_error(kw, name):
    args = {"span": 2.2, "chord": 0.28, "distance": 0.62, "tail_span": 0.5, **kw}
    with pytest.raises(ParameterError) as err:
        tail_downwash_gradient(**args)
    assert err.value.parameter == name


# -- Garrick's plunging airfoil -------------------------------------------------------


def _plunging_strip(lag: str | None) -> fb.CompiledModel:
    """One 2-D strip (slope 2 pi, no profile or induced drag, chord 0.28 m, unit span)
    moved forward at ``u`` and plunged at ``hdot`` by flow sources."""
    g = BondGraph("plunging_strip")
    for j in ("vx", "vz"):
        g.add(One(j))
    g.parameter("rho", 1.225, unit="kg/m^3")
    for c, v in zip("xyz", (0.0, 0.0, 1.0), strict=True):
        g.parameter(f"zb_{c}", v, unit="1")
    g.input("u", 0.0, unit="m/s")
    g.input("hdot", 0.0, unit="m/s")
    g.add(MSf("drive_x", "u"))
    g.connect("drive_x", "vx")
    g.add(MSf("drive_z", "hdot"))
    g.connect("drive_z", "vz")
    add_strip(g, "s", r=("0", "0", "0"), n=("0", "0", "1"), a=("-1", "0", "0"), area="0.28",
              chord="0.28", coeffs=StripCoefficients(2 * math.pi, 0.0, 1e9), wind_up="0",
              lag=lag)
    g.output("thrust", "-s_Ra.e")  # force along x: the aft chordwise force, reversed
    return fb.compile_model(fb.derive(g))


def _mean_thrust_ratio(lag: str | None, k: float) -> float:
    """Mean thrust of the plunging strip at reduced frequency ``k = omega c / 2V`` over
    Garrick's low-frequency limit ``pi q c (omega h0 / V)^2`` (plunge velocity amplitude
    0.02 V)."""
    c, rho = 0.28, 1.225
    w = 2 * k * V / c
    hdot = 0.02 * V
    period = 2 * math.pi / w
    m = _plunging_strip(lag)
    i = m.system.outputs.index("thrust")
    if m.system.n_states == 0:
        t = np.linspace(0.0, period, 2001)[:-1]
        th = [float(m.output(np.zeros(0), {"u": V, "hdot": hdot * math.cos(w * ti)})[i])
              for ti in t]
        mean = float(np.mean(th))
    else:  # the last of 8 periods (the lag's transient has died out)
        r = fb.simulate(m, (0.0, 8 * period), inputs={"u": V, "hdot": f"{hdot!r}*cos({w!r}*t)"},
                        n_out=8 * 2000 + 1, rtol=1e-10, atol=1e-12)
        assert r.success, r.message
        t, th = np.asarray(r.t), np.asarray(r["thrust"])
        sel = t >= 7 * period - 1e-9
        mean = float(np.trapezoid(th[sel], t[sel])) / period
    return mean / (math.pi * 0.5 * rho * V**2 * c * (hdot / V) ** 2)


def _theodorsen(k: float) -> complex:
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return complex(h1 / (h1 + 1j * h0))


def test_quasi_steady_plunging_strip_thrust_is_garricks_low_frequency_limit():
    """Garrick (1936): a plunging airfoil's mean thrust is
    ``pi rho b omega^2 h0^2 (F^2 + G^2)`` per span, ``F + iG`` Theodorsen's function; at
    low reduced frequency ``F -> 1, G -> 0``: ``pi q c (omega h0 / V)^2``. The quasi-steady
    strip (lift normal to the relative wind, no lag) reaches it within 0.1 % (the rest is
    the O(alpha^2) of sin and cos at 1.1 deg)."""
    assert _mean_thrust_ratio(None, 0.05) == pytest.approx(1.0, rel=1e-3)


def test_lagged_plunging_strip_thrust_tends_to_garrick_as_the_frequency_falls():
    """With Jones' Wagner lag the strip's thrust ratio is the in-phase part F of the lag's
    Theodorsen approximation, not Garrick's F^2 + G^2: within 3 % of Garrick at k = 0.01,
    above it by more than 10 % at k = 0.1 (the limit of a lagged strip model, documented)."""
    garrick_low, garrick_high = (abs(_theodorsen(k)) ** 2 for k in (0.01, 0.1))
    low, high = _mean_thrust_ratio("wagner", 0.01), _mean_thrust_ratio("wagner", 0.1)
    a1, a2, b1, b2 = LAGS["wagner"]
    jones_f = 1 - a1 * 0.1**2 / (0.1**2 + b1**2) - a2 * 0.1**2 / (0.1**2 + b2**2)
    assert high == pytest.approx(jones_f, rel=0.01)
    assert low == pytest.approx(garrick_low, rel=0.03)
    assert high / garrick_high > 1.10
    assert low < 1.0


def test_add_strip_rejects_a_nonpositive_roll_slope():
    g = BondGraph("bad")
    for j in ("vx", "vz", "wx"):
        g.add(One(j))
    with pytest.raises(ParameterError) as err:
        add_strip(g, "s", r=("0", "1", "0"), n=("0", "0", "1"), a=("-1", "0", "0"), area="1",
                  chord="1", coeffs=StripCoefficients(5.0, 0.0, 8.0), wind_up="0",
                  roll_slope=-1.0)
    assert err.value.parameter == "roll_slope"


# -- the twist schedule (SmartBird's active torsion) ------------------------------------


def _flapping_thrust(params: VehicleParameters, twist: float) -> tuple[float, float]:
    """Mean aerodynamic force of both wings along body x over the last 2 s of a 4 s flapping
    run from 9 m/s (M = 4, the orbit's gear, elevator -0.08 rad), and the run's least air
    power."""
    from featherbond.flight.orbit import GEAR_RATIO

    fv = FlyingVehicle.build(params, strips=4, mode="flap",
                             overrides={"motor.gear_ratio": GEAR_RATIO},
                             geom=FlightGeometry(twist_ratio=twist))
    r = fv.simulate(4.0, x0=state_at(fv, (9.0, 0.0, -0.6)), n_out=2001,
                    inputs={"tail.elevator": -0.08})
    assert r.success, r.message
    t = np.asarray(r.t)
    sel = t >= 2.0
    thrust = np.asarray(r["wing_l.thrust"]) + np.asarray(r["wing_r.thrust"])
    return float(np.mean(thrust[sel])), float(np.min(np.asarray(r["aero_power"])))


def test_twist_schedule_raises_the_cycle_mean_thrust_of_the_flapping_wing(params):
    """SmartBird's active torsion: turning each strip nose down on the downstroke (and up on
    the upstroke) by half its plunge angle at 9 m/s keeps the outer strips out of stall
    while their lift stays tilted forward; from the same start and drive, the wings' mean
    forward force over two flap periods rises by 10 % (0.98 N to 1.08 N at twist_ratio
    0.5). The strips stay passive with the twist."""
    plain, p_min = _flapping_thrust(params, 0.0)
    twisted, t_min = _flapping_thrust(params, 0.5)
    assert twisted > 1.05 * plain > 0
    assert min(p_min, t_min) >= -1e-12


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_nonphysical_twist_ratio_gets_a_named_error(value):
    with pytest.raises(ParameterError) as err:
        FlightGeometry(twist_ratio=value)
    assert err.value.parameter == "twist_ratio"
