from covernet import (metrics as metrics, nuscenes as nuscenes, physics as physics, raster as raster,
                      trajset as trajset)

__all__ = ["metrics", "nuscenes", "physics", "raster", "trajset"]
__version__: str
