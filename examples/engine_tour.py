"""A short tour of featherbond's bond-graph engine, driven by model files.

Run it from anywhere::

    python examples/engine_tour.py

It loads the model files in ``examples/models``, derives and prints the state
equations, simulates, linearizes, saves a model back to TOML, and draws the graphs to SVG
when Graphviz's ``dot`` is installed. It only prints; nothing is plotted.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from featherbond.bondgraph import compile_model, derive, linearize, simulate
from featherbond.bondgraph.draw import dot_available, draw_svg, to_graphviz
from featherbond.bondgraph.io import dump_model, load_model, loads

MODELS = Path(__file__).resolve().parent / "models"


def section(title: str) -> None:
    print(f"\n== {title} " + "=" * max(0, 70 - len(title)))


def rc() -> None:
    section("RC discharge (models/rc.toml)")
    g = load_model(MODELS / "rc.toml")
    system = derive(g)
    print(system)
    model = compile_model(system)
    res = simulate(model, (0.0, 3.0), t_eval=np.linspace(0.0, 3.0, 7))
    tau = model.param("R") * model.param("Cap")
    for t, v in zip(res.t, res["v"], strict=True):
        print(f"  t = {t:4.1f} s   v = {v:.5f} V   exact {np.exp(-t / tau):.5f} V")


def dc_motor() -> None:
    section("DC motor (models/dc_motor.toml)")
    g = load_model(MODELS / "dc_motor.toml")
    system = derive(g)
    print(system)
    model = compile_model(system)
    res = simulate(model, (0.0, 0.5))
    res.raise_for_status()
    v, r, k, b = (model.param(n) for n in ("V.effort", "Ra.resistance", "K.ratio",
                                           "B.resistance"))
    print(f"  speed after 0.5 s: {res['speed'][-1]:.3f} rad/s "
          f"(steady state k v / (k^2 + r b) = {k * v / (k * k + r * b):.3f})")
    print(f"  current after 0.5 s: {res['current'][-1]:.4f} A")
    lin = linearize(model)
    print("  poles of the linearization:", np.array2string(np.sort_complex(lin.poles()),
                                                             precision=2))


def rc_ladder() -> None:
    section("Nested components (models/rc_ladder.toml)")
    g = load_model(MODELS / "rc_ladder.toml")
    l1, l2 = g.instances["L1"].definition, g.instances["L2"].definition
    print(f"  {g!r}; L1 and L2 share one definition: {l1 is l2}")
    system = derive(g)
    print("  states:", ", ".join(system.states))
    res = simulate(compile_model(system), (0.0, 2.0))
    print(f"  after 2 s: v_out = {res['v_out'][-1]:.4f} V, "
          f"energy into the load = {res['x_energy'][-1] * 1e3:.4f} mJ")
    text = dump_model(g)
    print(f"  saved back: {len(text.splitlines())} lines, "
          f"[components.cell] written {text.count('[components.cell]')} time(s), "
          f"round trip stable: {dump_model(loads(text)) == text}")


def drawings() -> None:
    section("Drawings")
    g = load_model(MODELS / "dc_motor.toml")
    src = to_graphviz(g).source
    print(f"  DOT source of dc_motor: {len(src.splitlines())} lines "
          f"(to_graphviz needs no Graphviz install)")
    if not dot_available():
        print("  Graphviz's `dot` is not installed: skipping SVG (apt-get install graphviz)")
        return
    out = Path(tempfile.gettempdir()) / "featherbond_tour"
    out.mkdir(exist_ok=True)
    for name, flat in (("dc_motor", False), ("rc_ladder", False), ("rc_ladder", True)):
        graph = load_model(MODELS / f"{name}.toml")
        path = out / f"{name}{'_flat' if flat else ''}.svg"
        svg = draw_svg(graph, path, flatten_components=flat)
        print(f"  wrote {path} ({len(svg)} characters)")


def main() -> None:
    rc()
    dc_motor()
    rc_ladder()
    drawings()


if __name__ == "__main__":
    main()
