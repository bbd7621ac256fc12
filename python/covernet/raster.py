"""The CoverNet input raster from Python: ``covernet raster`` as an object.

A :class:`Rasterizer` over a loaded :class:`covernet.nuscenes.Dataroot` draws the
bird's-eye RGB image of an agent token: the map layers of the devkit's
StaticLayerRasterizer and the agents with faded history of its
AgentBoxesWithFadedHistory, the target agent at the centre-bottom heading up (500 x 500
at 0.1 m/px, agent at row 400, column 250, with the defaults). Two paths: the fast one
(the training default) and ``devkit_parity=True``, which repeats the devkit's steps and
gives its pixels exactly. History fades by ``"saturation"`` (the paper, the default) or
``"value"`` (the devkit).

Images are uint8 [H, W, 3], RGB, C order: what ``covernet raster --format npy`` writes,
byte for byte. Maps (``DIR/maps/expansion/<map>.json``) are loaded and indexed the first
time a token on them is drawn. Every call releases the GIL; :meth:`Rasterizer.render_batch`
draws on C++ threads straight into one array.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

from covernet import _covernet
from covernet.nuscenes import Dataroot

__all__ = ["Rasterizer"]


class Rasterizer:
    """``Rasterizer(dataroot, resolution_m=0.1, meters_ahead=40, meters_behind=10,
    meters_left=25, meters_right=25, history_s=1.0, fade="saturation", devkit_parity=False)``:
    the options of ``covernet raster`` (``--resolution-m``, ``--meters-ahead``, ...,
    ``--history-s``, ``--fade``, ``--devkit-parity``) and of the devkit's rasterizers
    (``StaticLayerRasterizer(resolution, meters_ahead, ...)``,
    ``AgentBoxesWithFadedHistory(seconds_of_history)``).

    The image has ``int((meters_ahead + meters_behind) / resolution_m)`` rows and
    ``int((meters_left + meters_right) / resolution_m)`` columns, as the devkit sizes it.
    ValueError names the option at fault. The rasterizer keeps ``dataroot``'s tables alive.
    """

    __slots__ = ("_impl", "_dataroot")

    def __init__(
        self,
        dataroot: Dataroot,
        *,
        resolution_m: float = 0.1,
        meters_ahead: float = 40.0,
        meters_behind: float = 10.0,
        meters_left: float = 25.0,
        meters_right: float = 25.0,
        history_s: float = 1.0,
        fade: str = "saturation",
        devkit_parity: bool = False,
    ) -> None:
        if not isinstance(dataroot, Dataroot):
            raise TypeError(f"dataroot: expected a covernet.nuscenes.Dataroot, got {type(dataroot).__name__}")
        self._dataroot = dataroot
        self._impl = _covernet.Rasterizer(
            dataroot._impl,
            float(resolution_m),
            float(meters_ahead),
            float(meters_behind),
            float(meters_left),
            float(meters_right),
            float(history_s),
            str(fade),
            bool(devkit_parity),
        )

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        return f"Rasterizer({self._dataroot!r}, {args})"

    @property
    def dataroot(self) -> Dataroot:
        return self._dataroot

    @property
    def options(self) -> dict:
        """The options it draws with, under the constructor's names."""
        return self._impl.options

    @property
    def shape(self) -> Tuple[int, int, int]:
        """(rows, cols, 3): the shape of one raster."""
        return (self._impl.rows, self._impl.cols, 3)

    def render(self, token: str) -> np.ndarray:
        """The raster of agent token ``"<instance>_<sample>"``: uint8 [rows, cols, 3], RGB,
        owning the C++ buffer (no copy). ValueError naming the token when it is unknown."""
        return self._impl.render(str(token))

    def render_batch(self, tokens: Sequence[str], *, threads: int = 0, out: Optional[np.ndarray] = None) -> np.ndarray:
        """The rasters of ``tokens``, in order, drawn on ``threads`` C++ threads (0: every
        core, at most one per token) straight into one array: ``out`` when given (uint8
        [N, rows, cols, 3], C-contiguous, writeable; e.g. a slice of a preallocated
        training buffer or an ``np.lib.format.open_memmap``), else a new one. Returns it.

        ``out[i]`` equals ``render(tokens[i])``, and the whole equals the rasters.npy that
        ``covernet raster --format npy`` writes for the same tokens. The first failing
        token stops the batch with its ValueError; ``out`` is then partly written.
        """
        tokens = [str(t) for t in tokens]
        if out is None:
            out = np.empty((len(tokens),) + self.shape, dtype=np.uint8)
        self._impl.render_batch(tokens, out, int(threads))
        return out

    def render_batch_chw(self, tokens: Sequence[str], *, threads: int = 0,
                         out: Optional[np.ndarray] = None) -> np.ndarray:
        """The rasters of ``tokens`` as a model takes them: float32 [N, 3, rows, cols], each
        byte / 255 (in float32), channels first: the C++ trainer's input layout
        (train/loader.cpp ``rgb_to_chw``). Drawn and converted on ``threads`` C++ threads
        straight into ``out`` (float32, C-contiguous, writeable) or a new array, as
        :meth:`render_batch`; ``out[i]`` equals ``render(tokens[i]).transpose(2, 0, 1) /
        np.float32(255)``."""
        tokens = [str(t) for t in tokens]
        rows, cols, _ = self.shape
        if out is None:
            out = np.empty((len(tokens), 3, rows, cols), dtype=np.float32)
        self._impl.render_batch_chw(tokens, out, int(threads))
        return out

    def load_maps(self, tokens: Sequence[str]) -> int:
        """Loads and indexes now the maps that ``tokens`` are on (otherwise the first
        render on each map does), so that later renders time only drawing. Returns the
        number of maps."""
        return self._impl.load_maps([str(t) for t in tokens])
