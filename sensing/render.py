"""A synthetic camera image of one printed ArUco marker at a known pose, for calibration sweeps and tests.

Recipe (SENSING.md): the marker printed on a white paper square is a piecewise-constant texture; one homography maps it
into a supersampled region of interest (`warpPerspective`, bilinear, so that each edge is a one-texel ramp centred on
the true edge and integrates to the exact edge position); `INTER_AREA` box-filters the subpixels down (pixel
integration); then a Gaussian optical PSF, a thin-lens defocus disk for a marker nearer than the camera can focus,
optional linear motion blur, exposure, shot and read noise, and 8-bit quantisation.

The camera is a pinhole: lens distortion is not rendered, so estimate poses from these images with
`camera.undistorted()`. Pixel centres are at integer coordinates (OpenCV's convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from sensing.cameras import Camera
from sensing.markers import DEFAULT_DICTIONARY, cells_across, get_dictionary


@dataclass(frozen=True)
class MarkerPlacement:
    """Which marker, how large, and where: `rotation` (3, 3) and `translation` (3,) metres take marker-frame points
    into the camera frame (OpenCV: x right, y down, z forward), as `solvePnP` returns them."""

    marker_id: int
    side_m: float
    rotation: np.ndarray
    translation: np.ndarray
    dictionary: str = DEFAULT_DICTIONARY


def facing_pose(distance_m: float, roll_deg: float = 0.0, pitch_deg: float = 0.0, yaw_deg: float = 0.0,
                offset_m: tuple[float, float] = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, translation) of a marker `distance_m` in front of the camera, facing it (upright in the image), then
    tilted by roll/pitch about its own x/y axes and turned by yaw about its normal; `offset_m` moves it across."""
    facing = np.diag([1.0, -1.0, -1.0])  # marker y up ↔ image y down, marker z toward the camera
    turn = Rotation.from_euler("xyz", [roll_deg, pitch_deg, yaw_deg], degrees=True).as_matrix()
    return facing @ turn, np.array([offset_m[0], offset_m[1], distance_m], dtype=float)


@dataclass(frozen=True)
class RenderOptions:
    """Optics and sensor. Radiances are fractions of the sensor's full scale at exposure 1; `defocus_scale`
    multiplies the thin-lens blur (the real wide lens needs 4–5×, SENSING.md); `motion_px` is the image motion during
    the exposure; `focus_m` None is autofocus (on the marker, but not nearer than the camera's minimum focus)."""

    white: float = 0.85
    black: float = 0.06
    background: float = 0.45
    paper_margin_cells: int = 12
    exposure: float = 1.0
    psf_sigma_px: float = 0.6
    defocus_scale: float = 1.0
    focus_m: float | None = None
    motion_px: tuple[float, float] = (0.0, 0.0)
    full_well_e: float = 6000.0
    read_noise_e: float = 4.0
    noise: bool = True
    min_cell_subpx: float = 8.0
    max_supersample: int = 16


def render_marker(camera: Camera, placement: MarkerPlacement, options: RenderOptions = RenderOptions(),
                  rng: np.random.Generator | None = None) -> np.ndarray:
    """(height, width) uint8 image of the marker on its paper, over a uniform background."""
    radiance = render_radiance(camera, placement, options)
    return expose(radiance, options, rng)


def render_radiance(camera: Camera, placement: MarkerPlacement, options: RenderOptions = RenderOptions()) -> np.ndarray:
    """(height, width) float32 noise-free radiance, blurred (everything but the sensor)."""
    dictionary = get_dictionary(placement.dictionary)
    cells = cells_across(dictionary)
    n_ids = dictionary.bytesList.shape[0]
    if not 0 <= placement.marker_id < n_ids:
        raise ValueError(f"marker id {placement.marker_id} not in {placement.dictionary} (0..{n_ids - 1})")
    rotation = np.asarray(placement.rotation, dtype=float)
    translation = np.asarray(placement.translation, dtype=float)
    paper_cells = cells + 2 * options.paper_margin_cells
    cell_m = placement.side_m / cells
    paper = _plane_corners(paper_cells * cell_m / 2.0)
    cam_points = paper @ rotation.T + translation
    if np.any(cam_points[:, 2] <= 1e-6):
        raise ValueError("the marker's paper must lie entirely in front of the camera")
    image = np.full((camera.height, camera.width), options.background, dtype=np.float32)
    projected = _project(camera, cam_points)
    blur = _blur_kernels(camera, translation[2], options)
    margin = 2 + sum(max(k.shape) for k in blur) + 3 * options.psf_sigma_px
    x0, y0 = np.floor(projected.min(axis=0) - margin).astype(int)
    x1, y1 = np.ceil(projected.max(axis=0) + margin).astype(int)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, camera.width), min(y1, camera.height)
    if x0 >= x1 or y0 >= y1:
        return image
    cell_px = _min_edge_px(projected) / paper_cells
    k = int(min(options.max_supersample, max(2, math.ceil(options.min_cell_subpx / max(cell_px, 1e-9)))))
    texels = int(min(max(1, math.ceil(cell_px * k)), max(1, 4096 // (paper_cells + 2))))
    texture = _paper_texture(dictionary, placement.marker_id, options, texels)
    h = _texture_homography(camera, rotation, translation, cell_m / texels, texture.shape[0], (x0, y0), k)
    sub = cv2.warpPerspective(texture, h, ((x1 - x0) * k, (y1 - y0) * k), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=float(options.background))
    roi = cv2.resize(sub, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    if options.psf_sigma_px > 0:
        roi = cv2.GaussianBlur(roi, (0, 0), options.psf_sigma_px, borderType=cv2.BORDER_REPLICATE)
    for kernel in blur:
        roi = cv2.filter2D(roi, -1, kernel, borderType=cv2.BORDER_REPLICATE)
    image[y0:y1, x0:x1] = roi
    return image


def expose(radiance: np.ndarray, options: RenderOptions, rng: np.random.Generator | None) -> np.ndarray:
    """Exposure, shot and read noise, 8-bit quantisation (no noise when `options.noise` is off or rng is None).

    Shot noise is drawn in its Gaussian form, N(0, sqrt(electrons)), which matches Poisson closely at the hundreds to
    thousands of electrons a pixel collects here and costs a third of the time on a full frame."""
    electrons = (np.clip(radiance * options.exposure, 0.0, None) * options.full_well_e).astype(np.float32)
    if options.noise and rng is not None:
        sd = np.sqrt(electrons + np.float32(options.read_noise_e**2))
        electrons += sd * rng.standard_normal(electrons.shape, dtype=np.float32)
    return np.clip(np.rint(electrons * (255.0 / options.full_well_e)), 0, 255).astype(np.uint8)


def project_corners(camera: Camera, placement: MarkerPlacement) -> np.ndarray:
    """(4, 2) the black square's corners in the image (ArUco order), where a perfect detector would put them."""
    points = _plane_corners(placement.side_m / 2.0)
    return _project(camera, points @ np.asarray(placement.rotation).T + np.asarray(placement.translation))


def _plane_corners(half: float) -> np.ndarray:
    return np.array([[-half, half, 0.0], [half, half, 0.0], [half, -half, 0.0], [-half, -half, 0.0]])


def _project(camera: Camera, cam_points: np.ndarray) -> np.ndarray:
    uvw = cam_points @ camera.matrix.T
    return uvw[:, :2] / uvw[:, 2:3]


def _min_edge_px(quad: np.ndarray) -> float:
    return float(np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1).min())


def _paper_texture(dictionary: cv2.aruco.Dictionary, marker_id: int, options: RenderOptions,
                   texels: int) -> np.ndarray:
    """The marker (`texels` per cell) on white paper, framed by one cell of background so that the paper's edge is
    interpolated like the marker's."""
    cells = cells_across(dictionary)
    bits = cv2.aruco.generateImageMarker(dictionary, marker_id, cells * texels, borderBits=1) > 127
    marker = np.where(bits, options.white, options.black).astype(np.float32)
    pad = options.paper_margin_cells * texels
    paper = np.pad(marker, pad, constant_values=options.white)
    return np.pad(paper, texels, constant_values=options.background)


def _texture_homography(camera: Camera, rotation: np.ndarray, translation: np.ndarray, texel_m: float, size: int,
                        origin: tuple[int, int], k: int) -> np.ndarray:
    """Texture pixel (u, v) → supersampled ROI pixel. Texel centres are at integers and the texture's centre at
    (size − 1)/2 is the marker's centre; marker y is up, texture v is down."""
    c = (size - 1) / 2.0
    to_plane = np.array([[texel_m, 0.0, -c * texel_m], [0.0, -texel_m, c * texel_m], [0.0, 0.0, 1.0]])
    plane_to_image = camera.matrix @ np.column_stack([rotation[:, 0], rotation[:, 1], translation])
    x0, y0 = origin
    to_sub = np.array([[k, 0.0, (0.5 - x0) * k - 0.5], [0.0, k, (0.5 - y0) * k - 0.5], [0.0, 0.0, 1.0]])
    return to_sub @ plane_to_image @ to_plane


def defocus_diameter_px(camera: Camera, depth_m: float, focus_m: float) -> float:
    """Thin-lens blur-circle diameter in pixels for an object at depth_m with the lens focused at focus_m."""
    if camera.focal_m <= 0 or camera.f_number <= 0 or depth_m <= 0 or focus_m <= camera.focal_m:
        return 0.0
    aperture = camera.focal_m / camera.f_number
    blur_m = aperture * abs(focus_m - depth_m) / depth_m * camera.focal_m / (focus_m - camera.focal_m)
    return blur_m * camera.fx / camera.focal_m  # sensor metres → pixels (pixel pitch = focal / fx)


def _blur_kernels(camera: Camera, depth_m: float, options: RenderOptions) -> list[np.ndarray]:
    focus = options.focus_m if options.focus_m is not None else max(depth_m, camera.min_focus_m)
    kernels = []
    diameter = defocus_diameter_px(camera, depth_m, focus) * options.defocus_scale
    if diameter > 0.5:
        kernels.append(_disk_kernel(diameter))
    if math.hypot(*options.motion_px) > 0.5:
        kernels.append(_line_kernel(*options.motion_px))
    return kernels


_KERNEL_SUBPX = 8


def _disk_kernel(diameter_px: float) -> np.ndarray:
    """A uniform disk, area-sampled (drawn 8× larger, then box-filtered), normalised to sum 1."""
    size = 2 * math.ceil(diameter_px / 2) + 1
    big = np.zeros((size * _KERNEL_SUBPX, size * _KERNEL_SUBPX), dtype=np.float32)
    centre = (size * _KERNEL_SUBPX - 1) / 2
    yy, xx = np.mgrid[: big.shape[0], : big.shape[1]]
    big[(xx - centre) ** 2 + (yy - centre) ** 2 <= (diameter_px * _KERNEL_SUBPX / 2) ** 2] = 1.0
    kernel = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return kernel / kernel.sum()


def _line_kernel(dx: float, dy: float) -> np.ndarray:
    """A uniform segment from −(dx, dy)/2 to +(dx, dy)/2, area-sampled, normalised to sum 1."""
    size = 2 * math.ceil(max(abs(dx), abs(dy)) / 2) + 1
    n = max(2, math.ceil(math.hypot(dx, dy) * _KERNEL_SUBPX))
    t = np.linspace(-0.5, 0.5, n)
    c = (size - 1) / 2
    kernel = np.zeros((size, size), dtype=np.float32)
    # bilinear splat of points along the segment: the kernel's centroid stays at its centre
    xs, ys = c + t * dx, c + t * dy
    ix, iy = np.floor(xs).astype(int), np.floor(ys).astype(int)
    fx, fy = xs - ix, ys - iy
    for ox, oy, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        np.add.at(kernel, (np.clip(iy + oy, 0, size - 1), np.clip(ix + ox, 0, size - 1)), w)
    return kernel / kernel.sum()
