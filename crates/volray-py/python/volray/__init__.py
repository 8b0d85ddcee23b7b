"""volray in Python: numpy arrays in, images out.

A volume is a 3D numpy array (read in place, without a copy) or a file volray reads; a scene is
volumes, a camera, lights and surfaces; ``Scene.render`` returns a ``(height, width, 4)`` float32
array of linear RGBA. Every setting has the name of its scene-file key (``docs/scene-format.md``),
and ``Scene.to_toml`` saves a scene that ``volray render`` turns into the same image.

    >>> import numpy as np, volray
    >>> z, y, x = np.mgrid[-1:1:64j, -1:1:64j, -1:1:64j]
    >>> blob = np.exp(-4 * (x * x + y * y + z * z)).astype(np.float32)
    >>> image = volray.show(blob)            # displays itself in Jupyter
    >>> pixels = volray.Scene([volray.Volume(blob)]).render(256, 256)
"""

from __future__ import annotations

import copy
import math
import os
import warnings as _warnings
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._errors import VolrayError, VolrayFileNotFoundError, VolrayValueError, VolrayWarning

__all__ = [
    "Camera",
    "Image",
    "Light",
    "Material",
    "Scene",
    "Surface",
    "TransferFunction",
    "Volume",
    "VolrayError",
    "VolrayWarning",
    "load",
    "orbit",
    "presets",
    "show",
    "to_srgb8",
    "write_orbit",
]

__version__ = _native.__version__

Vec3 = Tuple[float, float, float]

#: The scene-file keys of a ``[[volume]]`` that are volume settings: keyword arguments of
#: :class:`Volume` and attributes of the same names. Placement (``spacing``, ``origin``) and the
#: transfer function are arguments of their own.
SETTINGS = (
    "cell_step",
    "world_step",
    "density_scale",
    "shading",
    "mode",
    "iso",
    "iso_material",
    "iso_opacity",
    "iso_normal",
    "termination",
    "ambient",
    "diffuse",
    "specular",
    "shininess",
    "clip",
    "crop",
    "jitter",
    "preintegrated",
    "filter",
    "gradient_opacity",
    "cap",
    "clip_sphere",
    "absorption",
    "shadows",
    "shadow_grid",
    "albedo",
    "g",
    "emission",
    "flip",
    "transform",
)

#: numpy dtypes a volume reads in place; other dtypes are converted to float32 once.
VOXEL_DTYPES = ("uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64")


def presets() -> List[str]:
    """The names :meth:`TransferFunction.preset` takes: volray's own (``grey``, ``ct-bone``,
    ...), 3D Slicer's (``slicer:CT-Bone``) and ParaView's (``paraview:Viridis``)."""
    return list(_native.presets())


def _vec3(name: str, value: Any) -> Vec3:
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        raise VolrayValueError(f"{name}: expected three numbers, got {value!r}") from None
    return (x, y, z)


class TransferFunction:
    """Value -> colour and attenuation: the ``colormap`` of a volume.

    Build one with :meth:`from_points`, :meth:`preset` or :meth:`from_file`. Attenuation is per
    world unit; volray turns it into per-step opacity ``1 - exp(-attenuation * step)``.
    """

    def __init__(self, colormap: Any, opacity: Any = None, range: Any = None) -> None:
        self.colormap = colormap
        self.opacity = opacity
        self.range = range

    @classmethod
    def from_points(
        cls,
        points: Any = None,
        *,
        values: Any = None,
        colors: Any = None,
        attenuation: Any = None,
    ) -> "TransferFunction":
        """Control points ``(value, r, g, b, attenuation)``, values increasing, colours linear
        RGB; given as one ``(n, 5)`` sequence or as ``values`` (n), ``colors`` (n, 3) and
        ``attenuation`` (n). Between points colour and attenuation are interpolated linearly."""
        if points is None:
            if values is None or colors is None or attenuation is None:
                raise VolrayValueError(
                    "from_points: give points, or values, colors and attenuation"
                )
            v = np.asarray(values, dtype=np.float64).reshape(-1)
            c = np.asarray(colors, dtype=np.float64).reshape(-1, 3)
            a = np.asarray(attenuation, dtype=np.float64).reshape(-1)
            if not (len(v) == len(c) == len(a)):
                raise VolrayValueError(
                    f"from_points: {len(v)} values, {len(c)} colors and {len(a)} attenuations"
                )
            table = np.column_stack([v, c, a])
        else:
            table = np.asarray(points, dtype=np.float64)
            if table.ndim != 2 or table.shape[1] != 5:
                raise VolrayValueError(
                    f"from_points: points: expected rows of (value, r, g, b, attenuation), "
                    f"got shape {table.shape}"
                )
        if len(table) == 0:
            raise VolrayValueError("from_points: a transfer function needs at least one point")
        if not np.all(np.isfinite(table)):
            raise VolrayValueError("from_points: colormap: every number must be finite")
        if np.any(table[:, 1:] < 0):
            raise VolrayValueError("from_points: colormap: colour and attenuation must not be negative")
        steps = np.diff(table[:, 0])
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0)) + 1
            raise VolrayValueError(
                f"from_points: colormap: values must increase strictly: {table[i, 0]} after "
                f"{table[i - 1, 0]} (point {i})"
            )
        return cls([[float(x) for x in row] for row in table])

    @classmethod
    def preset(
        cls, name: str, range: Optional[Tuple[float, float]] = None, opacity: Any = None
    ) -> "TransferFunction":
        """A named preset (see :func:`presets`). volray's own span the data's value range;
        ``slicer:`` ones are in absolute values (Hounsfield units for CT); ``paraview:`` colour
        maps span ``range`` (default: the data's) with ``opacity`` points
        ``[(value, attenuation), ...]`` (default: a ramp)."""
        if not isinstance(name, str):
            raise VolrayValueError(f"preset: expected a name, got {name!r}")
        known = presets()
        if name not in known:
            raise VolrayValueError(
                f"preset: `{name}` is not a preset (volray.presets() lists {len(known)})"
            )
        return cls(name, opacity=opacity, range=range)

    @classmethod
    def from_file(cls, path: Union[str, os.PathLike]) -> "TransferFunction":
        """A colormap text file: one ``value r g b attenuation`` line per point."""
        path = os.path.abspath(os.fspath(path))
        if not os.path.exists(path):
            raise VolrayFileNotFoundError(f"{path}: colormap file not found")
        return cls(path)

    def _keys(self, relative_to: Optional[str] = None) -> Dict[str, Any]:
        colormap = self.colormap
        if relative_to is not None and isinstance(colormap, str) and os.path.isabs(colormap):
            colormap = _relative(colormap, relative_to)
        keys: Dict[str, Any] = {"colormap": colormap}
        if self.opacity is not None:
            keys["opacity"] = [[float(a), float(b)] for a, b in self.opacity]
        if self.range is not None:
            keys["range"] = [float(r) for r in self.range]
        return keys

    def __repr__(self) -> str:
        if isinstance(self.colormap, str):
            return f"TransferFunction({self.colormap!r})"
        return f"TransferFunction.from_points({len(self.colormap)} points)"


def _transfer(value: Any) -> TransferFunction:
    if value is None:
        return TransferFunction("grey")
    if isinstance(value, TransferFunction):
        return value
    if isinstance(value, (str, os.PathLike)):
        name = os.fspath(value)
        if name in presets():
            return TransferFunction.preset(name)
        if not any(c in name for c in "/.\\"):
            raise VolrayValueError(
                f"transfer: `{name}` is neither a preset (volray.presets()) nor a file name"
            )
        return TransferFunction.from_file(name)
    return TransferFunction.from_points(value)


def _check_volume_keys(
    settings: Dict[str, Any], transfer: TransferFunction, procedural: Optional[Dict[str, Any]] = None
) -> None:
    """Builds a tiny scene with these settings so that a bad one raises now, naming its key,
    rather than at the first render: over a 2^3 array, or for a hypertexture (`procedural`, its
    density and box keys) its expression baked at 2^3."""
    unknown = sorted(set(settings) - set(SETTINGS))
    if unknown:
        raise VolrayValueError(
            f"Volume: unknown setting `{unknown[0]}` (settings: {', '.join(SETTINGS)})"
        )
    materials = settings.get("iso_material")
    if materials is not None and (
        not isinstance(materials, (list, tuple)) or not all(isinstance(m, str) for m in materials)
    ):
        raise VolrayValueError("Volume: iso_material: expected a list of material names")
    # Materials are the scene's: their names are checked when the scene is built.
    keys = {k: v for k, v in settings.items() if k != "iso_material" and v is not None}
    keys.update(transfer._keys())
    if procedural is None:
        keys["data"] = "check.npy"
    else:
        keys.update(procedural)
        keys["resolution"] = [2, 2, 2]
    text = _native.dumps_toml(
        {
            "image": {"width": 1, "height": 1},
            "camera": {"kind": "perspective", "eye": [0.0, 0.0, 3.0], "lookat": [0.0, 0.0, 0.0]},
            "volume": [keys],
        }
    )
    probe = np.zeros((2, 2, 2), dtype=np.float32)
    probe[1] = 1.0
    try:
        _native.build(text, "Volume", {"check.npy": (probe, None)})
    except VolrayError as e:
        raise type(e)(_located(str(e), text)) from None


def _located(message: str, text: str) -> str:
    """A message about the probe scene, as about the argument: `Volume: shading: ...`."""
    message = _key_of_line(message, "Volume", text)
    prefix = "Volume: volume[0]."
    return "Volume: " + message[len(prefix) :] if message.startswith(prefix) else message


def _key_of_line(message: str, label: str, text: str) -> str:
    """A parse error `label:LINE: ...` about generated scene text, with the line replaced by
    the key it holds (`light[0].kind`), which is what the caller wrote."""
    head, _, rest = message.partition(": ")
    number = head[len(label) + 1 :] if head.startswith(label + ":") else ""
    if not number.isdigit():
        return message
    lines = text.splitlines()
    line = int(number)
    if not 0 < line <= len(lines):
        return message
    key = lines[line - 1].split("=")[0].strip()
    counts: Dict[str, int] = {}
    table = ""
    for raw in lines[:line]:
        stripped = raw.strip()
        if stripped.startswith("[["):
            table = stripped.strip("[]")
            counts[table] = counts.get(table, 0) + 1
            table = f"{table}[{counts[table] - 1}]"
        elif stripped.startswith("["):
            table = stripped.strip("[]")
    return f"{label}: {table + '.' if table else ''}{key}: {rest}"


class Volume:
    """A volume: voxels on a box-bounded lattice, a transfer function and settings.

    ``Volume(array, spacing, origin, order, transfer, **settings)``: ``array`` is 3D. With
    ``order="zyx"`` (numpy's, napari's and scikit-image's; the default) its last axis is x; with
    ``order="xyz"`` (nibabel's) its first. A C-contiguous ``zyx`` array (or Fortran-contiguous
    ``xyz`` one) of a dtype in :data:`VOXEL_DTYPES`, aligned and in native byte order, is read in
    place, no copy: the volume keeps the array alive; after changing it in place call
    :meth:`modified`. Any other array is copied once (to float32 if its dtype is not a voxel
    type). Do not write to the array while a render runs.

    ``spacing`` and ``origin`` are per array axis, in the array's order (napari's ``scale`` and
    ``translate``): voxel ``index`` is at world ``origin + index * spacing`` (spacing in the
    units the transfer function's attenuation is per). Or, as a scene file places a volume,
    ``center`` with ``size`` (the longest side; default 1) or ``scale`` (times the physical
    size): the box keeps the aspect of ``(shape - 1) * spacing``. ``transfer`` is a
    :class:`TransferFunction`, a preset name, a colormap file or ``(value, r, g, b, attenuation)``
    rows; the default is the ``grey`` ramp over the data's range. ``settings`` are the scene-file
    keys of ``docs/scene-format.md`` (``shading="phong"``, ``mode="mip"``, ``clip=[...]``), also
    readable and settable as attributes.
    """

    def __init__(
        self,
        array: Any,
        spacing: Sequence[float] = (1.0, 1.0, 1.0),
        origin: Optional[Sequence[float]] = None,
        order: str = "zyx",
        transfer: Any = None,
        *,
        center: Optional[Sequence[float]] = None,
        size: Optional[float] = None,
        scale: Optional[float] = None,
        **settings: Any,
    ) -> None:
        if order not in ("zyx", "xyz"):
            raise VolrayValueError(f"order: `{order}` is neither 'zyx' nor 'xyz'")
        if not hasattr(array, "__array__") and not isinstance(array, (list, tuple)):
            raise VolrayValueError(f"array: expected a 3D numpy array, got {type(array).__name__}")
        source = np.asarray(array)
        if source.ndim != 3:
            raise VolrayValueError(f"array: {source.ndim} axes; a volume has 3 (shape {source.shape})")
        if min(source.shape) < 2:
            raise VolrayValueError(f"array: shape {source.shape}: every axis needs at least 2 voxels")
        spacing = _vec3("spacing", spacing)
        fitted = center is not None or size is not None or scale is not None
        if fitted and origin is not None:
            raise VolrayValueError("origin: give origin, or center with size or scale, not both")
        if size is not None and scale is not None:
            raise VolrayValueError("scale: give size or scale, not both")
        for name, value in (("size", size), ("scale", scale)):
            if value is not None and not (isinstance(value, (int, float)) and value > 0 and math.isfinite(value)):
                raise VolrayValueError(f"{name}: must be a positive number, got {value!r}")
        origin = _vec3("origin", (0.0, 0.0, 0.0) if origin is None else origin)
        if min(spacing) <= 0 or not all(math.isfinite(s) for s in spacing):
            raise VolrayValueError(f"spacing: must be positive and finite, got {spacing}")
        if not all(math.isfinite(o) for o in origin):
            raise VolrayValueError(f"origin: must be finite, got {origin}")
        voxels = source if order == "zyx" else source.transpose(2, 1, 0)
        # The lattice reads memory with x fastest: C order of (z, y, x).
        if voxels.dtype.name not in VOXEL_DTYPES:
            voxels = voxels.astype(np.float32)
        if not (voxels.flags.c_contiguous and voxels.flags.aligned and voxels.dtype.isnative):
            voxels = np.ascontiguousarray(voxels, dtype=voxels.dtype.newbyteorder("="))
        if order == "zyx":
            spacing, origin = spacing[::-1], origin[::-1]
        object.__setattr__(self, "_array", source)
        object.__setattr__(self, "_voxels", voxels)
        object.__setattr__(self, "_spacing", spacing)  # x, y, z
        object.__setattr__(self, "_origin", origin)  # x, y, z
        object.__setattr__(self, "_file", None)
        object.__setattr__(self, "_meta", None)
        extra: Dict[str, Any] = {}
        if fitted:
            # The scene file's fitted placement: centred on `center`, the longest side `size`
            # (default 1) or every side `scale` times its physical length.
            extra["center"] = list(_vec3("center", (0.0, 0.0, 0.0) if center is None else center))
            if size is not None:
                extra["size"] = float(size)
            if scale is not None:
                extra["scale"] = float(scale)
        object.__setattr__(self, "_extra", extra)
        object.__setattr__(self, "_generation", 0)
        self._init_settings(transfer, settings)

    def _init_settings(self, transfer: Any, settings: Dict[str, Any]) -> None:
        transfer = _transfer(transfer)
        _check_volume_keys(settings, transfer)
        object.__setattr__(self, "_transfer", transfer)
        object.__setattr__(self, "_settings", dict(settings))

    @classmethod
    def _from_file(
        cls, path: Union[str, os.PathLike], transfer: Any, read: Dict[str, Any], settings: Dict[str, Any]
    ) -> "Volume":
        path = os.path.abspath(os.fspath(path))
        raw = {k: read.get(k) for k in ("dims", "type", "endian", "offset")}
        array, meta = _native.read_volume(
            path,
            array=read.get("array"),
            series=read.get("series"),
            dims=raw["dims"],
            voxel_type=raw["type"],
            endian=raw["endian"],
            offset=raw["offset"],
        )
        self = cls.__new__(cls)
        object.__setattr__(self, "_array", array)
        object.__setattr__(self, "_voxels", array)
        object.__setattr__(self, "_spacing", tuple(meta.spacing or (1.0, 1.0, 1.0)))
        object.__setattr__(self, "_origin", tuple(meta.origin or (0.0, 0.0, 0.0)))
        object.__setattr__(self, "_file", path)
        object.__setattr__(self, "_meta", meta)
        extra = {k: v for k, v in read.items() if v is not None}
        extra["placement"] = "file"
        object.__setattr__(self, "_extra", extra)
        object.__setattr__(self, "_generation", 0)
        self._init_settings(transfer, settings)
        return self

    @classmethod
    def hypertexture(
        cls,
        density: str,
        min: Sequence[float] = (-1.0, -1.0, -1.0),
        max: Sequence[float] = (1.0, 1.0, 1.0),
        resolution: Optional[Sequence[int]] = None,
        seed: Optional[int] = None,
        transfer: Any = None,
        **settings: Any,
    ) -> "Volume":
        """A procedural volume: the ``density`` expression of ``docs/hypertexture.md`` baked at
        ``resolution`` (default 128 per axis) over the box ``min`` .. ``max``."""
        self = cls.__new__(cls)
        for name in ("_array", "_voxels", "_file", "_meta"):
            object.__setattr__(self, name, None)
        mn, mx = _vec3("min", min), _vec3("max", max)
        object.__setattr__(self, "_spacing", None)
        object.__setattr__(self, "_origin", mn)
        extra: Dict[str, Any] = {"density": density, "min": list(mn), "max": list(mx)}
        if resolution is not None:
            extra["resolution"] = [int(r) for r in resolution]
        if seed is not None:
            extra["seed"] = int(seed)
        object.__setattr__(self, "_extra", extra)
        object.__setattr__(self, "_generation", 0)
        transfer = _transfer(transfer)
        _check_volume_keys(settings, transfer, extra)
        object.__setattr__(self, "_transfer", transfer)
        object.__setattr__(self, "_settings", dict(settings))
        return self

    # Settings as attributes -------------------------------------------------------------

    def __getattr__(self, name: str) -> Any:
        if name in SETTINGS:
            return self.__dict__["_settings"].get(name)
        raise AttributeError(f"'Volume' has no attribute '{name}'")

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "transfer":
            transfer = _transfer(value)
            _check_volume_keys(self._settings, transfer, self._procedural())
            object.__setattr__(self, "_transfer", transfer)
            return
        if name not in SETTINGS:
            raise AttributeError(
                f"Volume: unknown setting `{name}` (settings: {', '.join(SETTINGS)})"
            )
        settings = dict(self._settings)
        if value is None:
            settings.pop(name, None)
        else:
            settings[name] = value
        _check_volume_keys(settings, self._transfer, self._procedural())
        object.__setattr__(self, "_settings", settings)

    def _procedural(self) -> Optional[Dict[str, Any]]:
        """A hypertexture's density and box keys, `None` for voxels."""
        return self._extra if self._voxels is None and self._file is None else None

    @property
    def transfer(self) -> TransferFunction:
        """The transfer function (settable: a :class:`TransferFunction`, preset name, file or
        points)."""
        return self._transfer

    @property
    def array(self) -> Optional[np.ndarray]:
        """The array the volume was made from (for a file, the voxels read, shape (nz, ny, nx));
        ``None`` for a hypertexture."""
        return self._array

    @property
    def data_address(self) -> Optional[int]:
        """The address of the voxel memory the renderer reads: the array's own when no copy
        was made (``array.ctypes.data``)."""
        return None if self._voxels is None else int(_native.data_address(self._voxels))

    @property
    def shape_xyz(self) -> Optional[Tuple[int, int, int]]:
        """Voxels per world axis ``(nx, ny, nz)``."""
        return None if self._voxels is None else tuple(self._voxels.shape[::-1])

    @property
    def bounds(self) -> Tuple[Vec3, Vec3]:
        """The world box ``(min, max)`` before any ``transform``."""
        if self._meta is not None:
            lo, hi = self._meta.bounds
            return tuple(lo), tuple(hi)
        if self._voxels is None:
            return tuple(self._extra["min"]), tuple(self._extra["max"])
        n = self.shape_xyz
        physical = [(k - 1) * s for k, s in zip(n, self._spacing)]
        if "center" in self._extra:
            factor = self._extra.get("scale") or self._extra.get("size", 1.0) / max(physical)
            c = self._extra["center"]
            lo = tuple(ci - 0.5 * p * factor for ci, p in zip(c, physical))
            hi = tuple(ci + 0.5 * p * factor for ci, p in zip(c, physical))
            return lo, hi
        lo = self._origin
        hi = tuple(o + p for o, p in zip(self._origin, physical))
        return lo, hi

    def modified(self) -> None:
        """Says the array changed in place (as VTK's ``Modified()``): the next render
        rebuilds what volray derives from the voxels (value range, empty-space skipping).
        Renders read the array's memory itself, so without this call they see the new values
        through stale derived structures, which may skip what became visible."""
        object.__setattr__(self, "_generation", self._generation + 1)

    # Scene-file form ----------------------------------------------------------------

    def _keys(self, name: str, relative_to: Optional[str] = None) -> Dict[str, Any]:
        keys: Dict[str, Any] = {}
        if self._file is not None:
            path = self._file
            if relative_to is not None:
                path = _relative(path, relative_to)
            keys["data"] = path
        elif self._voxels is not None:
            keys["data"] = name
            keys["spacing"] = list(self._spacing)
            if "center" not in self._extra:
                lo, hi = self.bounds
                keys["min"] = list(lo)
                keys["max"] = list(hi)
        keys.update(self._extra)
        keys.update(self._transfer._keys(relative_to))
        keys.update({k: v for k, v in self._settings.items() if v is not None})
        return keys

    def _input(self) -> Optional[Tuple[np.ndarray, Any]]:
        if self._voxels is None:
            return None
        return (self._voxels, self._meta)

    def __repr__(self) -> str:
        what = self._file or (f"array {self._voxels.shape} {self._voxels.dtype}" if self._voxels is not None else self._extra.get("density"))
        return f"Volume({what}, transfer={self._transfer!r}, {self._settings})"


def _relative(path: str, folder: str) -> str:
    try:
        return os.path.relpath(path, folder)
    except ValueError:
        return path


def load(
    path: Union[str, os.PathLike],
    transfer: Any = None,
    *,
    array: Optional[str] = None,
    series: Optional[str] = None,
    dims: Optional[Sequence[int]] = None,
    type: Optional[str] = None,
    endian: Optional[str] = None,
    offset: Optional[int] = None,
    **settings: Any,
) -> Volume:
    """Reads a volume file with volray's readers (NRRD, NIfTI, MetaImage, VTK ``.vti`` and
    ``.vtk``, ``.npy``, NanoVDB, a DICOM folder, or raw with ``dims`` and ``type``), placed
    where its header says. ``array`` picks a VTK point array, ``series`` a DICOM series. The
    voxels become ``volume.array`` (shape (nz, ny, nx), the file's own type) without a copy.
    ``settings`` as for :class:`Volume`."""
    read = {
        "array": array,
        "series": series,
        "dims": list(dims) if dims is not None else None,
        "type": type,
        "endian": endian,
        "offset": offset,
    }
    return Volume._from_file(path, transfer, read, settings)


class Camera:
    """A camera: ``Camera(eye, lookat, up=(0, 1, 0), fov=40)`` is perspective (vertical field of
    view in degrees); :meth:`orthographic` sees ``height`` world units top to bottom;
    :meth:`frame` points one at a box."""

    def __init__(
        self,
        eye: Sequence[float],
        lookat: Sequence[float] = (0.0, 0.0, 0.0),
        up: Sequence[float] = (0.0, 1.0, 0.0),
        fov: float = 40.0,
        kind: str = "perspective",
        height: Optional[float] = None,
    ) -> None:
        if kind not in ("perspective", "orthographic"):
            raise VolrayValueError(f"camera.kind: `{kind}` is neither perspective nor orthographic")
        self.kind = kind
        self.eye = _vec3("camera.eye", eye)
        self.lookat = _vec3("camera.lookat", lookat)
        self.up = _vec3("camera.up", up)
        self.fov = float(fov)
        self.height = None if height is None else float(height)
        if kind == "orthographic" and self.height is None:
            raise VolrayValueError("camera.height: is required for an orthographic camera")

    @classmethod
    def orthographic(
        cls, eye: Sequence[float], lookat: Sequence[float], height: float, up: Sequence[float] = (0.0, 1.0, 0.0)
    ) -> "Camera":
        """An orthographic camera seeing ``height`` world units top to bottom."""
        return cls(eye, lookat, up, kind="orthographic", height=height)

    @classmethod
    def frame(
        cls,
        bounds: Tuple[Sequence[float], Sequence[float]],
        direction: Sequence[float] = (0.3, -1.0, 0.35),
        up: Sequence[float] = (0.0, 0.0, 1.0),
        fov: float = 30.0,
        margin: float = 1.05,
    ) -> "Camera":
        """A perspective camera looking at the centre of the box ``bounds = (min, max)`` from
        ``direction`` (from the centre towards the eye), far enough that the box's bounding
        sphere fills the view with ``margin`` to spare. The default views from the front (-y),
        a little right and above, z up: as a CT or MR stack in (z, y, x) order stands."""
        lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
        center = 0.5 * (lo + hi)
        radius = 0.5 * float(np.linalg.norm(hi - lo))
        d = np.asarray(direction, float)
        d = d / np.linalg.norm(d)
        distance = margin * radius / math.sin(math.radians(fov) / 2.0)
        return cls(tuple(center + d * distance), tuple(center), up, fov=fov)

    def _keys(self) -> Dict[str, Any]:
        keys: Dict[str, Any] = {
            "kind": self.kind,
            "eye": list(self.eye),
            "lookat": list(self.lookat),
            "up": list(self.up),
        }
        if self.kind == "perspective":
            keys["fov"] = self.fov
        else:
            keys["height"] = self.height
        return keys

    def __repr__(self) -> str:
        return f"Camera(eye={self.eye}, lookat={self.lookat}, up={self.up}, fov={self.fov})"


class Light:
    """A light: :meth:`point`, :meth:`directional` or :meth:`headlight` (at the eye)."""

    def __init__(self, kind: str, **keys: Any) -> None:
        self.kind = kind
        self.keys = {k: v for k, v in keys.items() if v is not None}

    @classmethod
    def point(cls, position: Sequence[float], color: Sequence[float] = (1.0, 1.0, 1.0)) -> "Light":
        """A point light at ``position`` of linear RGB ``color`` (intensity)."""
        return cls("point", position=list(_vec3("light.position", position)), color=list(_vec3("light.color", color)))

    @classmethod
    def directional(cls, direction: Sequence[float], color: Sequence[float] = (1.0, 1.0, 1.0)) -> "Light":
        """A light from infinitely far, shining along ``direction``."""
        return cls("directional", direction=list(_vec3("light.direction", direction)), color=list(_vec3("light.color", color)))

    @classmethod
    def headlight(cls, color: Sequence[float] = (1.0, 1.0, 1.0)) -> "Light":
        """A point light at the camera's eye."""
        return cls("headlight", color=list(_vec3("light.color", color)))

    def _keys(self) -> Dict[str, Any]:
        return {"kind": self.kind, **self.keys}

    def __repr__(self) -> str:
        return f"Light({self.kind!r}, {self.keys})"


class Material:
    """A surface material ``Material(name, kind="lambert" | "phong", diffuse=, specular=,
    shininess=, reflect=)``, named by surfaces and isosurfaces (``iso_material``)."""

    def __init__(self, name: str, kind: str = "lambert", **keys: Any) -> None:
        self.name = name
        self.kind = kind
        self.keys = {k: v for k, v in keys.items() if v is not None}

    def _keys(self) -> Dict[str, Any]:
        return {"name": self.name, "kind": self.kind, **self.keys}


class Surface:
    """A surface object: ``Surface.sphere(center, radius)``, ``.plane(point, normal)``,
    ``.box(min, max)``, ``.mesh(file)`` (OBJ, PLY), or ``Surface(kind, **keys)`` with the
    keys of a scene file's ``[[object]]``; ``material`` names a :class:`Material`."""

    def __init__(self, kind: str, material: Optional[str] = None, **keys: Any) -> None:
        self.kind = kind
        self.keys = {k: v for k, v in keys.items() if v is not None}
        if material is not None:
            self.keys["material"] = material

    @classmethod
    def sphere(cls, center: Sequence[float], radius: float, material: Optional[str] = None) -> "Surface":
        """A sphere."""
        return cls("sphere", material, center=list(_vec3("center", center)), radius=float(radius))

    @classmethod
    def plane(cls, point: Sequence[float], normal: Sequence[float], material: Optional[str] = None) -> "Surface":
        """An infinite plane through ``point``."""
        return cls("plane", material, point=list(_vec3("point", point)), normal=list(_vec3("normal", normal)))

    @classmethod
    def box(cls, min: Sequence[float], max: Sequence[float], material: Optional[str] = None) -> "Surface":
        """An axis-aligned box."""
        return cls("box", material, min=list(_vec3("min", min)), max=list(_vec3("max", max)))

    @classmethod
    def mesh(cls, file: Union[str, os.PathLike], material: Optional[str] = None, **keys: Any) -> "Surface":
        """A triangle mesh file (OBJ, PLY), with ``coordinates`` and ``transform`` keys."""
        return cls("mesh", material, file=os.path.abspath(os.fspath(file)), **keys)

    def _keys(self, relative_to: Optional[str] = None) -> Dict[str, Any]:
        keys = {"kind": self.kind, **self.keys}
        if relative_to is not None and "file" in keys:
            keys["file"] = _relative(keys["file"], relative_to)
        return keys


ProgressFn = Callable[[float], Any]


class Scene:
    """Volumes, surfaces, lights and a camera, rendered with :meth:`render`.

    ``camera=None`` frames every volume (:meth:`Camera.frame`); ``lights=None`` is one
    headlight (``[]`` for none). ``size`` is the image size a render takes by default and the
    scene file's ``[image]``. ``background``, ``ambient``, ``max_depth``, ``environment`` (a dict:
    ``{"kind": "sky"}``) and ``path`` (path tracing: ``{"spp": 64, "max_depth": 8}``) are the
    scene file's keys. ``srgb`` and ``alpha`` are ``[image]`` keys: ``alpha=True`` keeps the
    coverage in the fourth channel and leaves the background out of the colour.
    """

    def __init__(
        self,
        volumes: Sequence[Volume] = (),
        camera: Optional[Camera] = None,
        lights: Optional[Sequence[Light]] = None,
        surfaces: Sequence[Surface] = (),
        materials: Sequence[Material] = (),
        size: Tuple[int, int] = (512, 512),
        background: Optional[Sequence[float]] = None,
        ambient: Optional[Sequence[float]] = None,
        max_depth: Optional[int] = None,
        environment: Optional[Dict[str, Any]] = None,
        path: Optional[Dict[str, Any]] = None,
        srgb: bool = True,
        alpha: bool = False,
    ) -> None:
        if isinstance(volumes, Volume):
            volumes = [volumes]
        for i, v in enumerate(volumes):
            if not isinstance(v, Volume):
                raise VolrayValueError(f"volumes[{i}]: expected a volray.Volume, got {type(v).__name__}")
        if camera is not None and not isinstance(camera, Camera):
            raise VolrayValueError(f"camera: expected a volray.Camera, got {type(camera).__name__}")
        self.volumes = list(volumes)
        self.camera = camera
        self.lights = [Light.headlight()] if lights is None else list(lights)
        self.surfaces = list(surfaces)
        self.materials = list(materials)
        self.size = (int(size[0]), int(size[1]))
        self.background = background
        self.ambient = ambient
        self.max_depth = max_depth
        self.environment = environment
        self.path = path
        self.srgb = srgb
        self.alpha = alpha
        self._built: Optional[Tuple[Any, Any]] = None
        self._base = os.getcwd()

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Scene":
        """Reads a scene file. Its volumes' files are read at the first render; everything it
        says stays as written (``to_toml`` gives the same scene back)."""
        path = os.path.abspath(os.fspath(path))
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except FileNotFoundError:
            raise VolrayFileNotFoundError(f"{path}: scene file not found") from None
        table = _native.loads_toml(text, path)
        scene = cls.__new__(cls)
        scene._table = table
        scene._path = path
        scene._base = os.path.dirname(path)
        scene._built = None
        scene._loaded = True
        scene.volumes = []
        image = table.get("image", {})
        scene.size = (image.get("width", 512), image.get("height", 512))
        scene.camera = _camera_from_keys(table.get("camera"))
        scene.build()  # checks the whole file now, with the CLI's messages
        return scene

    # The scene-file form ---------------------------------------------------------------

    def _is_file(self) -> bool:
        return getattr(self, "_loaded", False)

    def to_dict(self, relative_to: Optional[str] = None, camera: Optional[Camera] = None) -> Dict[str, Any]:
        """The scene as the tables of a scene file."""
        if self._is_file():
            table = copy.deepcopy(self._table)
            if camera is not None:
                table["camera"] = camera._keys()
            return table
        image: Dict[str, Any] = {"width": self.size[0], "height": self.size[1]}
        if self.background is not None:
            image["background"] = list(_vec3("background", self.background))
        if not self.srgb:
            image["srgb"] = False
        if self.alpha:
            image["alpha"] = True
        camera = camera or self.framed_camera()
        table: Dict[str, Any] = {
            "image": image,
            "camera": camera._keys(),
            "light": [light._keys() for light in self.lights],
            "material": [m._keys() for m in self.materials],
            "object": [s._keys(relative_to) for s in self.surfaces],
            "volume": [v._keys(f"volume{i}.npy", relative_to) for i, v in enumerate(self.volumes)],
        }
        if self.ambient is not None:
            table["ambient"] = list(_vec3("ambient", self.ambient))
        if self.max_depth is not None:
            table["max_depth"] = int(self.max_depth)
        if self.environment is not None:
            table["environment"] = dict(self.environment)
        if self.path is not None:
            table["path"] = dict(self.path)
        return {k: v for k, v in table.items() if v != []}

    def _inputs(self) -> Dict[str, Tuple[np.ndarray, Any]]:
        inputs = {}
        for i, v in enumerate(self.volumes):
            entry = v._input()
            if entry is not None:
                inputs[v._file or f"volume{i}.npy"] = entry
        return inputs

    def build(self) -> Any:
        """Builds the scene (reads files, classifies, builds acceleration structures), kept
        until the scene's settings or a volume's :meth:`Volume.modified` change it. Renders
        build as needed; call this to pay the cost up front."""
        if self._is_file():
            text = _native.dumps_toml(self.to_dict(camera=self.camera))
            path = self._path
        else:
            text = _native.dumps_toml(self.to_dict())
            # Files are named by absolute paths and arrays by their input names, so the path
            # only names the scene in errors.
            path = "Scene"
        key = (text, tuple((id(v._voxels), v._generation) for v in self.volumes))
        if self._built is not None and self._built[0] == key:
            return self._built[1]
        try:
            built = _native.build(text, path, self._inputs())
        except VolrayError as e:
            if self._is_file():
                raise
            raise type(e)(_key_of_line(str(e), "Scene", text)) from None
        for message in built.warnings:
            _warnings.warn(message, VolrayWarning, stacklevel=3)
        self._built = (key, built)
        return built

    def framed_camera(self) -> Camera:
        """The camera a render uses: the scene's, or one framing every volume's box (before
        any ``transform``)."""
        if self.camera is not None:
            return self.camera
        if not self.volumes:
            return Camera((0.0, -4.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        boxes = [v.bounds for v in self.volumes]
        lo = np.min([b[0] for b in boxes], axis=0)
        hi = np.max([b[1] for b in boxes], axis=0)
        return Camera.frame((tuple(lo), tuple(hi)))

    @property
    def warnings(self) -> List[str]:
        """What the scene asks for that will not show as its author likely meant."""
        return list(self.build().warnings)

    def to_toml(self, path: Union[str, os.PathLike, None] = None) -> str:
        """The scene file's text. With ``path``, also writes it there, and each in-memory
        volume beside it as ``<stem>.volume<i>.npy``, so that ``volray render path`` renders the
        same image as :meth:`render`."""
        if path is None:
            return _native.dumps_toml(self.to_dict())
        path = os.path.abspath(os.fspath(path))
        folder = os.path.dirname(path)
        stem = os.path.splitext(os.path.basename(path))[0]
        if self._is_file():
            table = self.to_dict(camera=self.camera)
            parts = table.get("volume", []) + table.get("object", [])
            for part in parts:
                for k in ("data", "colormap", "file"):
                    name = part.get(k)
                    if isinstance(name, str) and os.path.exists(os.path.join(self._base, name)):
                        part[k] = _relative(os.path.join(self._base, name), folder)
            text = _native.dumps_toml(table)
            _write_text(path, text)
            return text
        table = self.to_dict(relative_to=folder)
        for i, v in enumerate(self.volumes):
            if v._file is None and v._voxels is not None:
                name = f"{stem}.volume{i}.npy"
                table["volume"][i]["data"] = name
                _save_npy(os.path.join(folder, name), v._voxels)
        text = _native.dumps_toml(table)
        _write_text(path, text)
        return text

    # Rendering ----------------------------------------------------------------------

    def render(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        spp: Optional[int] = None,
        threads: Optional[int] = None,
        progress: Optional[ProgressFn] = None,
    ) -> np.ndarray:
        """Renders to a ``(height, width, 4)`` float32 array of linear RGB and alpha (alpha is
        1 unless the scene keeps coverage, ``alpha=True``). ``width`` and ``height`` default to
        ``size``; ``spp`` sets samples per pixel (path tracing's too); ``threads`` defaults to
        every core. The GIL is released meanwhile; Ctrl-C stops the render within a fraction of
        a second (``KeyboardInterrupt``); ``progress(fraction)`` is called as it goes."""
        return self._render(width, height, spp, threads, progress, 0.0)

    def _render(self, width, height, spp, threads, progress, orbit) -> np.ndarray:  # type: ignore[no-untyped-def]
        width = self.size[0] if width is None else width
        height = self.size[1] if height is None else height
        for name, value in (("width", width), ("height", height), ("spp", spp), ("threads", threads)):
            if value is not None and (not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1):
                raise VolrayValueError(f"{name}: expected a positive integer, got {value!r}")
        if progress is not None and not callable(progress):
            raise VolrayValueError(f"progress: expected a callable, got {type(progress).__name__}")
        return self.build().render(
            int(width), int(height), spp=spp, threads=threads, progress=progress, orbit=float(orbit)
        )

    def __repr__(self) -> str:
        return f"Scene({len(self.volumes)} volumes, camera={self.camera!r})"


def _camera_from_keys(keys: Optional[Dict[str, Any]]) -> Optional[Camera]:
    if keys is None:
        return None
    kind = keys.get("kind", "perspective")
    return Camera(
        keys["eye"], keys["lookat"], keys.get("up", (0.0, 1.0, 0.0)),
        fov=keys.get("fov", 40.0), kind=kind, height=keys.get("height"),
    )


def _write_text(path: str, text: str) -> None:
    """Writes through a temporary file renamed into place: never a half-written scene."""
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _save_npy(path: str, voxels: np.ndarray) -> None:
    tmp = f"{path}.tmp-{os.getpid()}.npy"
    try:
        np.save(tmp, voxels)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def to_srgb8(image: Any) -> np.ndarray:
    """A ``(h, w, 4)`` float32 render as 8-bit sRGB RGBA with straight alpha: the pixels of the
    PNG ``volray render`` writes."""
    array = np.ascontiguousarray(image, dtype=np.float32)
    if array.ndim != 3 or array.shape[2] != 4:
        raise VolrayValueError(f"image: expected shape (height, width, 4), got {array.shape}")
    return _native.to_srgb8(array)


class Image:
    """A rendered picture that shows itself in Jupyter (``_repr_png_``). ``pixels`` is the
    ``(h, w, 4)`` float32 linear render; ``np.asarray(image)`` gives it too."""

    def __init__(self, pixels: np.ndarray) -> None:
        self.pixels = pixels

    def to_srgb8(self) -> np.ndarray:
        """8-bit sRGB RGBA (see :func:`to_srgb8`)."""
        return to_srgb8(self.pixels)

    def png(self) -> bytes:
        """The picture as the bytes of a PNG file."""
        return bytes(_native.encode_png(self.to_srgb8()))

    def _repr_png_(self) -> bytes:
        return self.png()

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Writes a PNG file (any other extension: ``.npy`` of the float pixels)."""
        path = os.fspath(path)
        if path.lower().endswith(".npy"):
            _save_npy(path, self.pixels)
            return
        tmp = f"{path}.tmp-{os.getpid()}"
        try:
            with open(tmp, "wb") as f:
                f.write(self.png())
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self.pixels if dtype is None else self.pixels.astype(dtype)

    @property
    def shape(self) -> Tuple[int, ...]:
        """``(height, width, 4)``."""
        return self.pixels.shape

    def __repr__(self) -> str:
        h, w, _ = self.pixels.shape
        return f"<volray.Image {w}x{h}>"


def show(
    data: Any,
    transfer: Any = None,
    *,
    preset: Optional[str] = None,
    mode: Optional[str] = None,
    shading: Optional[str] = None,
    size: Tuple[int, int] = (512, 512),
    spacing: Sequence[float] = (1.0, 1.0, 1.0),
    order: str = "zyx",
    camera: Optional[Camera] = None,
    **settings: Any,
) -> Image:
    """A quick look: renders a 3D array, a volume file or a :class:`Volume` with a framed
    camera and a headlight, returning an :class:`Image` that displays itself in Jupyter.
    ``preset`` names a transfer-function preset (``"ct-bone"``, ``"slicer:CT-Bone"``), ``mode``
    a projection (``"mip"``, ``"minip"``, ``"average"``, ``"isosurface"``...)."""
    if preset is not None:
        if transfer is not None:
            raise VolrayValueError("show: give transfer or preset, not both")
        transfer = TransferFunction.preset(preset)
    for key, value in (("mode", mode), ("shading", shading)):
        if value is not None:
            settings[key] = value
    if isinstance(data, Volume):
        volume = data
        for k, v in settings.items():
            setattr(volume, k, v)
        if transfer is not None:
            volume.transfer = transfer
    elif isinstance(data, (str, os.PathLike)):
        volume = load(data, transfer, **settings)
    else:
        volume = Volume(data, spacing=spacing, order=order, transfer=transfer, **settings)
    scene = Scene([volume], camera=camera, size=size)
    return Image(scene.render())


def orbit(
    scene: Scene,
    n: int,
    width: Optional[int] = None,
    height: Optional[int] = None,
    spp: Optional[int] = None,
    threads: Optional[int] = None,
) -> Iterator[np.ndarray]:
    """Yields ``n`` frames of a turntable: the camera turned about its up direction by
    ``360 * i / n`` degrees for frame ``i``, as ``volray render --orbit n``. The scene is built
    once for all frames."""
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise VolrayValueError(f"n: expected a positive number of frames, got {n!r}")
    for i in range(n):
        yield scene._render(width, height, spp, threads, None, 360.0 * i / n)


def write_orbit(scene: Scene, path: Union[str, os.PathLike], n: int = 36, fps: int = 12, **render: Any) -> None:
    """Writes a turntable of ``n`` frames to ``path`` (a GIF or, with imageio-ffmpeg, an MP4)
    with imageio, which must be installed (``pip install imageio``)."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise VolrayError("write_orbit needs imageio: pip install imageio") from None
    frames = [to_srgb8(f) for f in orbit(scene, n, **render)]
    imageio.mimsave(os.fspath(path), frames, duration=1.0 / fps)
