# Types of the cefm package (see help(cefm) and each function's docstring).
from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike
from typing import Any, Literal, Optional, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, bytes, PathLike[str], PathLike[bytes]]
_Positions = npt.ArrayLike
_Triangles = npt.ArrayLike
_Labels = npt.ArrayLike
_Params = Mapping[str, Any]
_Scores = dict[str, Optional[float]]

class Segmentation:
    labels: npt.NDArray[np.int32]
    face_labels: npt.NDArray[np.int32]
    parts: int
    initial_parts: int
    clusters: int
    objects: int
    objects_at_scale: int
    rays: int
    stage: Literal["full", "initial"]
    input: str
    faces: int
    triangles: int
    part_info: list[dict[str, float]]
    seconds: dict[str, float]
    heuristic: dict[str, int]
    sdf_raw: npt.NDArray[np.float64]
    sdf_normalized: npt.NDArray[np.float64]
    warnings: list[str]
    params: dict[str, Union[int, float, bool]]
    premerge_labels: npt.NDArray[np.int32]
    premerge_parts: int
    merges: list[dict[str, Union[int, float, str]]]
    threshold_merges: int
    def at_parts(self, n: int, *, faces: bool = ...) -> npt.NDArray[np.int32]: ...
    @property
    def mesh(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...
    def to_json(self, indent: Optional[int] = ...) -> str: ...

class SdfValues(tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], int, list[str]]):
    @property
    def raw(self) -> npt.NDArray[np.float64]: ...
    @property
    def normalized(self) -> npt.NDArray[np.float64]: ...
    @property
    def faces_without_hits(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...

def read_mesh(path: _Path) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...
def segment(
    V: _Positions,
    F: _Triangles,
    *,
    stage: Literal["full", "initial"] = ...,
    clusters: Union[Literal["auto"], int] = ...,
    threads: Optional[int] = ...,
    params: Optional[_Params] = ...,
    progress: Optional[Callable[[str, float], object]] = ...,
    name: str = ...,
    parts: Optional[int] = ...,
    min_parts: Optional[int] = ...,
    max_parts: Optional[int] = ...,
    cancel: Optional[Any] = ...,
) -> Segmentation: ...
def segment_file(
    path: _Path,
    outputs: Union[_Path, Iterable[_Path]] = ...,
    *,
    stage: Literal["full", "initial"] = ...,
    clusters: Union[Literal["auto"], int] = ...,
    threads: Optional[int] = ...,
    params: Optional[_Params] = ...,
    progress: Optional[Callable[[str, float], object]] = ...,
    color_parts: bool = ...,
    primitive_per_part: bool = ...,
    node_per_part: bool = ...,
    parts: Optional[int] = ...,
    min_parts: Optional[int] = ...,
    max_parts: Optional[int] = ...,
) -> Segmentation: ...
def sdf(
    V: _Positions,
    F: _Triangles,
    *,
    threads: Optional[int] = ...,
    params: Optional[_Params] = ...,
    progress: Optional[Callable[[str, float], object]] = ...,
    name: str = ...,
) -> SdfValues: ...
def evaluate(
    labels: Union[Segmentation, _Labels],
    references: Union[_Labels, Segmentation, Sequence[Union[_Labels, Segmentation]]],
    *,
    mesh: Union[tuple[_Positions, _Triangles], Segmentation, None] = ...,
) -> dict[str, Any]: ...
@overload
def write(
    path: _Path, segmentation: Segmentation, /, *, color_parts: bool = ...,
    primitive_per_part: bool = ..., node_per_part: bool = ...
) -> None: ...
@overload
def write(
    path: _Path,
    V: _Positions,
    F: _Triangles,
    labels: Union[_Labels, Segmentation],
    /,
    *,
    color_parts: bool = ...,
    primitive_per_part: bool = ...,
    node_per_part: bool = ...,
) -> None: ...
def batch(
    paths: Union[_Path, Iterable[_Path]],
    out_dir: _Path,
    formats: Union[str, Iterable[str]] = ...,
    threads: Optional[int] = ...,
    *,
    manifest: Optional[_Path] = ...,
    stage: Literal["full", "initial"] = ...,
    params: Optional[_Params] = ...,
    shard: tuple[int, int] = ...,
    skip_existing: bool = ...,
    report: Optional[_Path] = ...,
    max_in_flight: int = ...,
    color_parts: bool = ...,
    primitive_per_part: bool = ...,
    node_per_part: bool = ...,
    progress: Optional[Callable[[dict[str, Any], int, int], object]] = ...,
    executor: Optional[Any] = ...,
    task_size: int = ...,
) -> list[dict[str, Any]]: ...
def collect_inputs(
    paths: Union[_Path, Iterable[_Path]], manifest: Optional[_Path] = ...
) -> list[str]: ...
def read_labels(path: _Path, count: Optional[int] = ...) -> npt.NDArray[np.int32]: ...
def inspect(V: _Positions, F: _Triangles) -> dict[str, Any]: ...
def default_params() -> dict[str, Union[int, float, bool]]: ...
def param_names() -> list[str]: ...
def part_colors(count: int) -> npt.NDArray[np.uint8]: ...
