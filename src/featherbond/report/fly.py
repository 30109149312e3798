"""The ``featherbond fly`` page: trim and modes (or the orbit and its Floquet
multipliers) and the gust response with and without the GMS, from one flight case's
``flight.json`` data and its time series (see :mod:`featherbond.flight.case`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .kit import Badge, Cell, FigureCard, Page, Provenance, Rich, Table, nav, num, render_page
from .plotkit import Series, draw, new_figure, save_figure, series_table


@dataclass
class FlyPage(Page):
    """Data of the fly page."""

    summary: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[FigureCard] = field(default_factory=list)


def _status_cell(status: str) -> Cell:
    level = "ok" if status in ("converged", "ok") else "bad"
    return Cell(status, badges=[Badge(status, level)])


def _tables(data: dict[str, Any]) -> list[Table]:
    out = []
    tr = data.get("trim")
    if tr:
        out.append(Table(["status", "speed (m/s)", "gamma (rad)", "pitch (rad)", "alpha (rad)",
                          "elevator (rad)", "residual", "iterations"],
                         [[_status_cell(tr["status"]), num(tr["speed_m_s"], 4),
                           num(tr["gamma_rad"], 4), num(tr["theta_rad"], 4),
                           num(tr["alpha_rad"], 4), num(tr["elevator_rad"], 4),
                           f"{tr['residual']:.2e}", str(tr["iterations"])]],
                         heading="Gliding trim"))
    if data.get("modes"):
        rows: list[list[Cell | str]] = []
        for m in data["modes"]:
            ev = m["eigenvalues"][0]
            rows.append([m["name"], f"{ev[0]:.4g} ± {abs(ev[1]):.4g}j",
                         num(m["period_s"]) if m["period_s"] else "—",
                         num(m["damping_ratio"]), num(m["time_constant_s"]), m["group"]])
        out.append(Table(["mode", "eigenvalue (1/s)", "period (s)", "damping ratio",
                          "time constant (s)", "states"], rows, heading="Modes at the trim"))
    orb = data.get("orbit")
    if orb:
        bare = orb.get("feathers_per_wing") == 0 and (data.get("case") or {}).get(
            "feathers_per_wing", 0) > 0
        out.append(Table(["status", "period (s)", "voltage (V)", "elevator (rad)",
                          "speed (m/s)", "climb rate (m/s)", "residual", "max |multiplier|"],
                         [[_status_cell(orb["status"]), num(orb["period_s"], 4),
                           num(orb["voltage_V"], 4), num(orb["elevator_rad"], 4),
                           num(orb["speed_m_s"], 4), num(orb["climb_rate_m_s"], 3),
                           f"{orb['residual']:.2e}", num(data["floquet_max_abs"], 4)]],
                         heading="Flapping orbit" + (" (the vehicle without feathers)"
                                                     if bare else "")))
        mult = data.get("floquet_multipliers") or []
        groups = orb.get("floquet_groups") or [""] * len(mult)
        out.append(Table(["multiplier", "modulus", "states"],
                         [[f"{z[0]:.4f} {z[1]:+.4f}j", num(abs(complex(*z)), 4), g]
                          for z, g in zip(mult, groups, strict=False)],
                         heading="Floquet multipliers"))
    start = data.get("flap_start")
    if start:
        out.append(Table(["start", "periods flown", "status"],
                         [[start["note"], str(start["periods"]),
                           _status_cell(start["status"])]], heading="Flapping start"))
    gust = data.get("gust")
    if gust and "with_gms" in gust:
        keys = [("deviation_z_m", "z deviation (m)"), ("deviation_y_m", "lateral deviation (m)"),
                ("roll_rad", "roll (rad)"), ("load_factor_peak", "peak load factor"),
                ("load_factor_increment_peak", "peak load factor increment"),
                ("root_moment_peak_Nm", "peak root moment (N m)")]
        mit = gust.get("mitigation") or {}
        w, wo = gust["with_gms"], gust["without_gms"]
        grows: list[list[Cell | str]] = [
            ["status", _status_cell(w.get("status", "")), _status_cell(wo.get("status", "")),
             ""]]
        grows += [[label, num(w.get(k)), num(wo.get(k)),
                   "—" if mit.get(k) is None else f"{100 * mit[k]:.1f} %"] for k, label in keys]
        heading = "Gust response"
        if gust.get("statistic"):
            heading += f" ({gust['statistic']})"
        out.append(Table(["quantity", "with GMS", "without GMS", "mitigation"], grows,
                         heading=heading))
        samples = gust.get("samples") or []
        if len(samples) > 1:
            srows: list[list[Cell | str]] = []
            for seed, smp in zip(gust.get("seeds") or [], samples, strict=False):
                sm = smp.get("mitigation") or {}
                row: list[Cell | str] = [str(seed)]
                srows.append(row + [
                    num(smp[tag].get(k)) for k in ("deviation_z_m", "roll_rad",
                                                   "load_factor_increment_peak")
                    for tag in ("with_gms", "without_gms")]
                    + ["—" if sm.get("deviation_z_m") is None
                       else f"{100 * sm['deviation_z_m']:.1f} %"])
            out.append(Table(["seed", "z with (m)", "z without (m)", "roll with (rad)",
                              "roll without (rad)", "dn with", "dn without",
                              "z mitigation"], srows, heading="Gust response, each seed"))
    elif gust:
        out.append(Table(["gust", "status"], [[gust.get("field", ""),
                                              _status_cell(gust.get("status", ""))]],
                         heading="Gust response"))
    return out


def _figures(series: dict[str, Any], out: Path, gust_name: str = "") -> list[FigureCard]:
    cards = []
    if "orbit_t" in series:
        s = Series("forward velocity", "u_m_s", series["orbit_t"], series["orbit_u"], "#1f5fa8")
        fig, ax = new_figure()
        draw(ax[0, 0], s)
        ax[0, 0].set_xlabel("time in the period (s)")
        ax[0, 0].set_ylabel("forward velocity (m/s)")
        card = save_figure(fig, out, "orbit_u", {"orbit_u": series_table([s])},
                           title="Forward velocity over one flapping period")
        card.caption = Rich("**Forward velocity** of the torso over one period of the "
                            "periodic orbit (the paper's Fig. 16).")
        cards.append(card)
    if "gust_t" in series:
        t = series["gust_t"]
        for key, ylabel, title, caption in (
                ("dz", "z - z undisturbed (m)", "Deviation from the undisturbed flight path",
                 "**Height deviation** of the centre of mass from the undisturbed flight"),
                ("roll", "roll - roll undisturbed (rad)", "Roll in the gust",
                 "**Roll** relative to the undisturbed flight (a symmetric field rolls "
                 "nothing; a swept front or a one-sided gust does)"),
                ("load_factor", "load factor (-)", "Load factor in the gust",
                 "**Load factor**, the aerodynamic force along body z over the weight")):
            if f"{key}_with_gms" not in series:
                continue
            unit = {"dz": "_m", "roll": "_rad", "load_factor": ""}[key]
            with_, without = (Series("with GMS", f"{key}_with_gms{unit}", t,
                                     series[f"{key}_with_gms"], "#1f5fa8"),
                              Series("without GMS", f"{key}_without_gms{unit}", t,
                                     series[f"{key}_without_gms"], "#c0392b", linestyle="--"))
            fig, ax = new_figure()
            draw(ax[0, 0], with_)
            draw(ax[0, 0], without)
            ax[0, 0].set_xlabel("time (s)")
            ax[0, 0].set_ylabel(ylabel)
            ax[0, 0].legend()
            name = f"gust_{key}"
            card = save_figure(fig, out, name, {name: series_table([with_, without])},
                               title=title)
            card.caption = Rich(f"{caption}, in the field *{gust_name}*, with and without "
                                f"the GMS.")
            cards.append(card)
    return cards


def write_fly_report(data: dict[str, Any], series: dict[str, Any], out: str | Path,
                     command: str = "") -> Path:
    """Write ``index.html`` (and its figures) for one flight case into ``out``.

    Parameters
    ----------
    data : dict
        The case's ``flight.json`` dictionary (:func:`featherbond.flight.case.run_case`).
    series : dict
        Its time series (the orbit's forward velocity; the gust responses' z deviation,
        roll and load factor with and without the GMS).
    out : str or Path
        The output directory.
    command : str
        The command line, for the provenance.

    Returns
    -------
    Path
        The page written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case = data.get("case", {})
    summary = [f"Mode {case.get('mode')}, {case.get('feathers_per_wing')} feathers per wing, "
               f"{case.get('strips')} strips per wing, lag {case.get('lag')}."]
    gust = data.get("gust") or {}
    if gust.get("field"):
        summary.append(f"Gust: {gust['field']}"
                       + (f" ({gust['statistic']})." if gust.get("statistic") else "."))
    if data.get("phugoid_lanchester_ratio") is not None:
        summary.append(f"Phugoid period over Lanchester's pi sqrt(2) V / g: "
                       f"{data['phugoid_lanchester_ratio']:.3f} (a light bird: see "
                       f"docs/flight.md).")
    page = FlyPage(title="featherbond fly", heading="Flight",
                   nav=nav(("summary", "summary"), ("tables", "tables"),
                           ("figures", "figures")),
                   provenance=Provenance.now(command=command), summary=summary,
                   tables=_tables(data),
                   figures=_figures(series, out, gust.get("field", "")),
                   files=["flight.json"])
    # the template is flight.html (tests/report use "fly.html" as the unknown template)
    return render_page("flight.html", page, out / "index.html")
