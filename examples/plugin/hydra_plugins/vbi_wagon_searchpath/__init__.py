"""Puts the wagon's presets on Hydra's search path, so ``vehicle=two_axle_wagon`` composes."""
from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin


class VbiWagonSearchPath(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        search_path.append(provider="vbi-wagon", path="pkg://vbi_wagon.conf")
