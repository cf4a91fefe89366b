"""vbi: a workbench for vehicle–bridge interaction dynamics.

>>> import vbi
>>> ds = vbi.simulate(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200"]))
"""
__version__ = "0.1.0"

from .config import ConfigError, compose  # noqa: E402
from .simulate import simulate  # noqa: E402

__all__ = ["ConfigError", "compose", "simulate", "__version__"]
