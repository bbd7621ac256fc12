"""covernet: CoverNet trajectory sets and the nuScenes prediction metrics from Python.

The C++ core (covernet::trajset, covernet::eval) behind numpy arrays; see docs/python.md.

- :mod:`covernet.trajset`: read sets, the greedy fixed cover, coverage, and the
  state-dependent sets (:class:`~covernet.trajset.DynamicSet`,
  :class:`~covernet.trajset.SpeedConditionedSet`) in the CLI's JSON format.
- :mod:`covernet.metrics`: the nuScenes devkit's metric functions, under its names and
  shapes (``min_ade_k``, ``min_fde_k``, ``miss_rate_top_k``, ...).

Bad input raises ``ValueError`` with the message the ``covernet`` CLI prints for it; a
missing file raises ``FileNotFoundError``.
"""

from covernet import metrics, trajset

__all__ = ["metrics", "trajset"]
__version__ = "0.1.0"
