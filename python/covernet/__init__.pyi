from covernet import metrics as metrics, trajset as trajset

__all__ = ["metrics", "trajset"]
__version__: str
