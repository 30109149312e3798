"""Model files: bond graphs as TOML text, with nested component definitions.

A model file describes one :class:`~featherbond.bondgraph.graph.BondGraph` (the *root*)
and the component definitions it instantiates. The format is documented in
``docs/model-files.md``; in short::

    format = "featherbond-model/1"

    [model]
    name = "rc"

    [parameters]
    R = { value = 1000.0, unit = "ohm" }
    Cap = 1e-3

    [elements.C]
    type = "C"
    capacitance = "Cap"
    initial = 1e-3

    [[bonds]]
    from = "J"
    to = "C"

    [instances.left]
    component = "wheel"          # a definition in [components.*] (or file = "wheel.toml")
    parameters = { m = 2.0 }

    [components.wheel]           # the same tables as the top level, recursively
    ...

User text is data: expressions stay strings, are checked by
:func:`featherbond.bondgraph.expr.parse` at load time and are never evaluated here.

Every problem in a file raises :class:`~featherbond.bondgraph.errors.ModelFileError`
with the file's ``path`` and the ``line`` of the offending table or key. The graph is built
into fresh objects and only returned once the whole file has been checked, so a failed
load leaves nothing half-built behind.

Saving writes each component definition once under ``[components]``, however many times
it is instantiated; two different definitions with the same name get distinct keys
(``wheel``, ``wheel_2``) and keep their name in their ``[model]`` table.
``dump_model(load_model(dump_model(g))) == dump_model(g)`` for every graph ``g``.
"""

from .reading import load_model, loads
from .schema import FORMAT, element_keys
from .writing import dump_model, save_model

__all__ = ["FORMAT", "dump_model", "element_keys", "load_model", "loads", "save_model"]
