"""An example vbi plug-in: a two-axle freight wagon (``vehicle=two_axle_wagon``)."""
