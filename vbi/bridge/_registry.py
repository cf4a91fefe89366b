"""The bridge types (:data:`BRIDGES`, the public modules of :mod:`vbi.bridge`) and the bridge of a
run configuration (:func:`build_bridge`)."""
from __future__ import annotations

from ..bounds import budget_of, memory_budget, out_of_memory
from ..registry import Registry
from ..validate import Node
from ._model import BridgeModel

# the package, not this module: its public modules are the bridge types
BRIDGES = Registry("bridge type", "bridge", __package__, ("build",), default="beam")


def build_bridge(cfg: dict, f_max: float | None = None) -> BridgeModel:
    """The validated bridge of a plain run configuration (``cfg["bridge"]``), resolved up to
    ``f_max`` [Hz] (``None``: a coarse model for the first frequencies)."""
    node = Node(cfg.get("bridge"), "bridge")
    # the builders estimate their dense matrices against the run's budget (a solver key)
    with memory_budget(budget_of(cfg)):
        try:
            return BRIDGES.select(node).build(node, f_max)
        except MemoryError:
            raise out_of_memory("building the bridge model") from None
