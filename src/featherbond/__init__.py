"""featherbond: bond-graph modelling and simulation, and a gust-mitigating flapping-wing UAV.

Layers (each imports only the layers below it; ``lint-imports`` enforces this):

``featherbond.bondgraph``  the generic engine: elements, graphs, causality, equations,
                           compile, simulate, linearize, model files, drawing.
``featherbond.fmi``        FMU export (FMI 3.0 / 2.0) of any compiled model.
``featherbond.gusts``      gust and turbulence signals.
``featherbond.uav``        the vehicle library built with the engine.
``featherbond.studies``    experiments, parameter sweeps on Dask.
``featherbond.report``     figures and HTML reports (the only layer that plots).
``featherbond.cli``        the command line.
"""

__version__ = "0.1.0"
