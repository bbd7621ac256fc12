"""covernet: CoverNet trajectory sets, nuScenes data, input rasters and the prediction
metrics from Python.

The C++ core (covernet::trajset, eval, data, raster) behind numpy arrays; see docs/python.md.

- :mod:`covernet.trajset`: read sets, the greedy fixed cover, coverage, and the
  state-dependent sets (:class:`~covernet.trajset.DynamicSet`,
  :class:`~covernet.trajset.SpeedConditionedSet`) in the CLI's JSON format.
- :mod:`covernet.metrics`: the nuScenes devkit's metric functions, under its names and
  shapes (``min_ade_k``, ``min_fde_k``, ``miss_rate_top_k``, ...), and
  :func:`~covernet.metrics.evaluate`: a whole submission scored as ``covernet evaluate``
  scores it.
- :mod:`covernet.physics`: the physics baselines (constant velocity and heading, the
  physics oracle) as ``covernet predict`` computes them.
- :mod:`covernet.nuscenes`: a loaded dataroot (:class:`~covernet.nuscenes.Dataroot`), the
  prediction splits, agent samples with the devkit's NaN rules, split futures.
- :mod:`covernet.raster`: the CoverNet input raster
  (:class:`~covernet.raster.Rasterizer`), one token or a batch on C++ threads.
- :mod:`covernet.devkit` (imported on its own): the devkit's ``NuScenes``,
  ``PredictHelper``, ``InputRepresentation``, physics models and metrics module under
  their names.
- :mod:`covernet.torch` (imported on its own, when torch imports): a
  ``torch.utils.data.Dataset`` of training inputs and a batch loader fed by C++ threads.

Bad input raises ``ValueError`` with the message the ``covernet`` CLI prints for it; a
missing file raises ``FileNotFoundError``.
"""

from covernet import metrics, nuscenes, physics, raster, trajset

__all__ = ["metrics", "nuscenes", "physics", "raster", "trajset"]
__version__ = "0.1.0"
