from covernet import metrics as metrics, nuscenes as nuscenes, raster as raster, trajset as trajset

__all__ = ["metrics", "nuscenes", "raster", "trajset"]
__version__: str
