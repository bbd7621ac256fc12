import os
from typing import Any, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
import torch.utils.data

from covernet.nuscenes import Dataroot
from covernet.raster import Rasterizer

def rgb_to_chw(rgb: npt.ArrayLike, out: Optional[npt.NDArray[np.float32]] = ...) -> npt.NDArray[np.float32]: ...

class AgentDataset(torch.utils.data.Dataset):
    horizon: int
    matching: str
    split: Optional[str]
    skipped_short: int
    tokens: List[str]
    futures: npt.NDArray[np.float32]
    states: npt.NDArray[np.float32]
    closest: Optional[npt.NDArray[np.int64]]
    def __init__(self, dataroot: Union[Dataroot, str, os.PathLike[str]], split_or_tokens: Union[str, Sequence[str]],
                 *, version: str = ..., horizon: int = ..., trajectory_set: Any = ..., matching: str = ...,
                 **raster_options: Any) -> None: ...
    @property
    def rasterizer(self) -> Rasterizer: ...
    @property
    def image_shape(self) -> tuple: ...
    def __len__(self) -> int: ...
    def __getitem__(self, index: int) -> Dict[str, Any]: ...

class RasterBatchLoader:
    dataset: AgentDataset
    batch_size: int
    shuffle: bool
    seed: int
    drop_last: bool
    threads: int
    prefetch: int
    image: str
    pin_memory: bool
    epoch: int
    stats: Dict[str, float]
    def __init__(self, dataset: AgentDataset, batch_size: int = ..., *, shuffle: bool = ..., seed: int = ...,
                 drop_last: bool = ..., threads: int = ..., prefetch: int = ..., image: str = ...,
                 pin_memory: Optional[bool] = ...) -> None: ...
    def __len__(self) -> int: ...
    def batches(self, epoch: int) -> List[npt.NDArray[np.int64]]: ...
    def __iter__(self) -> Iterator[Dict[str, Any]]: ...
    def close(self) -> None: ...
