"""Type stubs of the volray package (see __init__.py for the documentation of each item)."""

import os
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._errors import VolrayError as VolrayError
from ._errors import VolrayFileNotFoundError as VolrayFileNotFoundError
from ._errors import VolrayValueError as VolrayValueError
from ._errors import VolrayWarning as VolrayWarning

__version__: str
Vec3 = Tuple[float, float, float]
PathLike = Union[str, os.PathLike[str]]
TransferLike = Union["TransferFunction", str, os.PathLike[str], Sequence[Sequence[float]], None]
SETTINGS: Tuple[str, ...]
VOXEL_DTYPES: Tuple[str, ...]

def presets() -> List[str]: ...

class TransferFunction:
    colormap: Union[str, List[List[float]]]
    opacity: Optional[Sequence[Tuple[float, float]]]
    range: Optional[Tuple[float, float]]
    def __init__(self, colormap: Any, opacity: Any = ..., range: Any = ...) -> None: ...
    @classmethod
    def from_points(
        cls,
        points: Optional[npt.ArrayLike] = ...,
        *,
        values: Optional[npt.ArrayLike] = ...,
        colors: Optional[npt.ArrayLike] = ...,
        attenuation: Optional[npt.ArrayLike] = ...,
    ) -> TransferFunction: ...
    @classmethod
    def preset(
        cls,
        name: str,
        range: Optional[Tuple[float, float]] = ...,
        opacity: Optional[Sequence[Tuple[float, float]]] = ...,
    ) -> TransferFunction: ...
    @classmethod
    def from_file(cls, path: PathLike) -> TransferFunction: ...

class Volume:
    # Settings: the scene-file keys of a [[volume]] (docs/scene-format.md).
    cell_step: Optional[float]
    world_step: Optional[float]
    density_scale: Optional[float]
    shading: Optional[str]
    mode: Optional[str]
    iso: Optional[Sequence[float]]
    iso_material: Optional[Sequence[str]]
    iso_opacity: Optional[Sequence[float]]
    iso_normal: Optional[str]
    termination: Optional[float]
    ambient: Optional[float]
    diffuse: Optional[float]
    specular: Optional[float]
    shininess: Optional[float]
    clip: Optional[Sequence[Sequence[float]]]
    crop: Optional[Dict[str, Any]]
    jitter: Optional[bool]
    preintegrated: Optional[bool]
    filter: Optional[str]
    gradient_opacity: Optional[Sequence[Sequence[float]]]
    cap: Optional[bool]
    clip_sphere: Optional[Sequence[float]]
    absorption: Optional[Sequence[float]]
    shadows: Optional[str]
    shadow_grid: Optional[Sequence[int]]
    albedo: Optional[Union[float, str]]
    g: Optional[float]
    emission: Optional[float]
    flip: Optional[Sequence[bool]]
    transform: Optional[Dict[str, Any]]
    def __init__(
        self,
        array: npt.ArrayLike,
        spacing: Sequence[float] = ...,
        origin: Optional[Sequence[float]] = ...,
        order: str = ...,
        transfer: TransferLike = ...,
        *,
        center: Optional[Sequence[float]] = ...,
        size: Optional[float] = ...,
        scale: Optional[float] = ...,
        **settings: Any,
    ) -> None: ...
    @classmethod
    def hypertexture(
        cls,
        density: str,
        min: Sequence[float] = ...,
        max: Sequence[float] = ...,
        resolution: Optional[Sequence[int]] = ...,
        seed: Optional[int] = ...,
        transfer: TransferLike = ...,
        **settings: Any,
    ) -> Volume: ...
    @property
    def transfer(self) -> TransferFunction: ...
    @transfer.setter
    def transfer(self, value: TransferLike) -> None: ...
    @property
    def array(self) -> Optional[np.ndarray]: ...
    @property
    def data_address(self) -> Optional[int]: ...
    @property
    def shape_xyz(self) -> Optional[Tuple[int, int, int]]: ...
    @property
    def bounds(self) -> Tuple[Vec3, Vec3]: ...
    def modified(self) -> None: ...

def load(
    path: PathLike,
    transfer: TransferLike = ...,
    *,
    array: Optional[str] = ...,
    series: Optional[str] = ...,
    dims: Optional[Sequence[int]] = ...,
    type: Optional[str] = ...,
    endian: Optional[str] = ...,
    offset: Optional[int] = ...,
    **settings: Any,
) -> Volume: ...

class Camera:
    kind: str
    eye: Vec3
    lookat: Vec3
    up: Vec3
    fov: float
    height: Optional[float]
    def __init__(
        self,
        eye: Sequence[float],
        lookat: Sequence[float] = ...,
        up: Sequence[float] = ...,
        fov: float = ...,
        kind: str = ...,
        height: Optional[float] = ...,
    ) -> None: ...
    @classmethod
    def orthographic(
        cls, eye: Sequence[float], lookat: Sequence[float], height: float, up: Sequence[float] = ...
    ) -> Camera: ...
    @classmethod
    def frame(
        cls,
        bounds: Tuple[Sequence[float], Sequence[float]],
        direction: Sequence[float] = ...,
        up: Sequence[float] = ...,
        fov: float = ...,
        margin: float = ...,
    ) -> Camera: ...

class Light:
    kind: str
    keys: Dict[str, Any]
    def __init__(self, kind: str, **keys: Any) -> None: ...
    @classmethod
    def point(cls, position: Sequence[float], color: Sequence[float] = ...) -> Light: ...
    @classmethod
    def directional(cls, direction: Sequence[float], color: Sequence[float] = ...) -> Light: ...
    @classmethod
    def headlight(cls, color: Sequence[float] = ...) -> Light: ...

class Material:
    name: str
    kind: str
    keys: Dict[str, Any]
    def __init__(self, name: str, kind: str = ..., **keys: Any) -> None: ...

class Surface:
    kind: str
    keys: Dict[str, Any]
    def __init__(self, kind: str, material: Optional[str] = ..., **keys: Any) -> None: ...
    @classmethod
    def sphere(cls, center: Sequence[float], radius: float, material: Optional[str] = ...) -> Surface: ...
    @classmethod
    def plane(cls, point: Sequence[float], normal: Sequence[float], material: Optional[str] = ...) -> Surface: ...
    @classmethod
    def box(cls, min: Sequence[float], max: Sequence[float], material: Optional[str] = ...) -> Surface: ...
    @classmethod
    def mesh(cls, file: PathLike, material: Optional[str] = ..., **keys: Any) -> Surface: ...

ProgressFn = Callable[[float], Any]

class Scene:
    volumes: List[Volume]
    camera: Optional[Camera]
    lights: List[Light]
    surfaces: List[Surface]
    materials: List[Material]
    size: Tuple[int, int]
    background: Optional[Sequence[float]]
    ambient: Optional[Sequence[float]]
    max_depth: Optional[int]
    environment: Optional[Dict[str, Any]]
    path: Optional[Dict[str, Any]]
    srgb: bool
    alpha: bool
    def __init__(
        self,
        volumes: Sequence[Volume] = ...,
        camera: Optional[Camera] = ...,
        lights: Optional[Sequence[Light]] = ...,
        surfaces: Sequence[Surface] = ...,
        materials: Sequence[Material] = ...,
        size: Tuple[int, int] = ...,
        background: Optional[Sequence[float]] = ...,
        ambient: Optional[Sequence[float]] = ...,
        max_depth: Optional[int] = ...,
        environment: Optional[Dict[str, Any]] = ...,
        path: Optional[Dict[str, Any]] = ...,
        srgb: bool = ...,
        alpha: bool = ...,
    ) -> None: ...
    @classmethod
    def load(cls, path: PathLike) -> Scene: ...
    def to_dict(self, relative_to: Optional[str] = ..., camera: Optional[Camera] = ...) -> Dict[str, Any]: ...
    def to_toml(self, path: Optional[PathLike] = ...) -> str: ...
    def build(self) -> Any: ...
    def framed_camera(self) -> Camera: ...
    @property
    def warnings(self) -> List[str]: ...
    def render(
        self,
        width: Optional[int] = ...,
        height: Optional[int] = ...,
        spp: Optional[int] = ...,
        threads: Optional[int] = ...,
        progress: Optional[ProgressFn] = ...,
    ) -> npt.NDArray[np.float32]: ...

def to_srgb8(image: npt.ArrayLike) -> npt.NDArray[np.uint8]: ...

class Image:
    pixels: npt.NDArray[np.float32]
    def __init__(self, pixels: npt.NDArray[np.float32]) -> None: ...
    def to_srgb8(self) -> npt.NDArray[np.uint8]: ...
    def png(self) -> bytes: ...
    def _repr_png_(self) -> bytes: ...
    def save(self, path: PathLike) -> None: ...
    def __array__(self, dtype: Any = ..., copy: Any = ...) -> np.ndarray: ...
    @property
    def shape(self) -> Tuple[int, ...]: ...

def show(
    data: Union[npt.ArrayLike, PathLike, Volume],
    transfer: TransferLike = ...,
    *,
    preset: Optional[str] = ...,
    mode: Optional[str] = ...,
    shading: Optional[str] = ...,
    size: Tuple[int, int] = ...,
    spacing: Sequence[float] = ...,
    order: str = ...,
    camera: Optional[Camera] = ...,
    **settings: Any,
) -> Image: ...
def orbit(
    scene: Scene,
    n: int,
    width: Optional[int] = ...,
    height: Optional[int] = ...,
    spp: Optional[int] = ...,
    threads: Optional[int] = ...,
) -> Iterator[npt.NDArray[np.float32]]: ...
def write_orbit(scene: Scene, path: PathLike, n: int = ..., fps: int = ..., **render: Any) -> None: ...
