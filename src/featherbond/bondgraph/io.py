"""Model files: bond graphs as TOML text (see :mod:`featherbond.bondgraph.modelfile`:
reading, writing and the schema, one module each). This module keeps the names it always
had."""

from .modelfile import FORMAT, dump_model, element_keys, load_model, loads, save_model

__all__ = ["FORMAT", "dump_model", "element_keys", "load_model", "loads", "save_model"]
