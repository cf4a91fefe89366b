"""vbi: a workbench for vehicle–bridge interaction dynamics.

>>> import vbi
>>> ds = vbi.simulate(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200"]))
"""
__version__ = "0.3.0"

from .config import compose  # noqa: E402
from .simulate import simulate  # noqa: E402
from .validate import ConfigError  # noqa: E402


def open_study(path):
    """Open a study's ``study.zarr`` (see :func:`vbi.study.open_study`)."""
    from .study import open_study as _open

    return _open(path)


__all__ = ["ConfigError", "compose", "open_study", "simulate", "__version__"]
