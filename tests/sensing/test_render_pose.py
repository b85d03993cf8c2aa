import numpy as np
import pytest

from sensing.cameras import CAMERAS
from sensing.edges import refine_edges
from sensing.pose import MarkerTracker, PoseEstimator
from sensing.render import (
    MarkerPlacement,
    RenderOptions,
    defocus_diameter_px,
    expose,
    facing_pose,
    project_corners,
    render_marker,
    render_radiance,
)
from swarical.errors import UserError


def _placement(distance_m, side_m=0.02, marker_id=3, **turn):
    rotation, translation = facing_pose(distance_m, **turn)
    return MarkerPlacement(marker_id, side_m, rotation, translation)


def _polygon_centroid_area(quad: np.ndarray) -> tuple[np.ndarray, float]:
    x, y = quad[:, 0], quad[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * area), abs(area)


@pytest.mark.parametrize("camera", ["regular", "wide"])
def test_round_trip_20mm_marker_at_100mm_is_within_half_a_percent_and_half_a_degree(camera):
    cam = CAMERAS[camera].undistorted()
    estimator = PoseEstimator(cam, 0.02)
    rng = np.random.default_rng(20)
    for _ in range(4):
        roll, pitch = rng.uniform(-3, 3, 2)
        yaw = rng.uniform(-180, 180)
        placement = _placement(0.10, roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw, offset_m=tuple(rng.uniform(-5e-3,
                                                                                                        5e-3, 2)))
        (pose,) = estimator.detect(render_marker(cam, placement, RenderOptions(), rng))
        true = np.linalg.norm(placement.translation)
        assert abs(pose.distance_m / true - 1) < 0.005
        rel = placement.rotation.T @ pose.rotation
        in_plane = np.degrees(np.arctan2(rel[1, 0], rel[0, 0]))
        assert abs(in_plane) < 0.5
        assert pose.marker_id == 3


def test_paper_square_centroid_and_area_match_its_projection():
    cam = CAMERAS["wide"].undistorted()
    flat = RenderOptions(white=0.8, black=0.8, background=0.2, psf_sigma_px=0.0, noise=False, paper_margin_cells=1)
    placement = _placement(0.07, side_m=0.01, roll_deg=25, pitch_deg=-15, yaw_deg=33, offset_m=(0.004, -0.003))
    radiance = render_radiance(cam, placement, flat).astype(float) - 0.2
    half = 0.01 / 6 * 8 / 2  # 6 cells + one margin cell on each side
    paper = MarkerPlacement(0, 2 * half, placement.rotation, placement.translation)
    centroid, area = _polygon_centroid_area(project_corners(cam, paper))
    yy, xx = np.mgrid[: radiance.shape[0], : radiance.shape[1]]
    mass = radiance.sum()
    measured = np.array([(xx * radiance).sum(), (yy * radiance).sum()]) / mass
    assert np.abs(measured - centroid).max() < 0.01
    assert mass / 0.6 == pytest.approx(area, rel=1e-3)


def test_detected_corners_sit_on_the_projected_corners():
    # the residual is the detector's own corner bias (a few tenths of a pixel, inward), not the renderer's
    cam = CAMERAS["regular"].undistorted()
    placement = _placement(0.12, yaw_deg=17, roll_deg=8)
    image = render_marker(cam, placement, RenderOptions(noise=False))
    (pose,) = PoseEstimator(cam, 0.02).detect(image)
    (raw,) = PoseEstimator(cam, 0.02, refinement="none").detect(image)
    truth = project_corners(cam, placement)
    assert np.abs(pose.corners_px - truth).max() < 0.3
    assert np.abs(pose.corners_px - truth).mean() < np.abs(raw.corners_px - truth).mean()


def test_pose_reports_both_planar_solutions_sorted():
    cam = CAMERAS["wide"].undistorted()
    (pose,) = PoseEstimator(cam, 0.0047).detect(render_marker(cam, _placement(0.07, 0.0047), RenderOptions(),
                                                              np.random.default_rng(1)))
    assert pose.alt_reprojection_px >= pose.reprojection_px
    assert 0.0 <= pose.ambiguity <= 1.0
    assert not np.allclose(pose.rvec, pose.alt_rvec)
    record = pose.to_json()
    assert set(record) >= {"id", "distance_mm", "position_mm", "rpy_deg", "reprojection_px"}
    assert record["distance_mm"] == pytest.approx(70, rel=0.02)


def test_authors_fixed_window_pulls_small_markers_far_away_subpix_less_and_edges_least():
    cam = CAMERAS["wide"].undistorted()
    rng = np.random.default_rng(4)
    placement = _placement(0.15, 0.0047, marker_id=0, yaw_deg=90)
    image = render_marker(cam, placement, RenderOptions(defocus_scale=4.5), rng)
    (authors,) = PoseEstimator(cam, 0.0047, refinement="authors").detect(image)
    (subpix,) = PoseEstimator(cam, 0.0047, refinement="subpix").detect(image)
    (edges,) = PoseEstimator(cam, 0.0047, refinement="edges").detect(image)
    assert authors.distance_m / 0.15 - 1 > 0.05
    assert abs(subpix.distance_m / 0.15 - 1) < 0.02
    true = np.linalg.norm(placement.translation)
    assert abs(edges.distance_m / true - 1) < 0.5 * abs(subpix.distance_m / true - 1)  # sweep: -0.27 vs +1.27 %
    # cells under 1.5 px: the edge fit cannot measure, so it leaves the corners alone
    np.testing.assert_array_equal(refine_edges(image, subpix.corners_px, cells=30), subpix.corners_px)


def test_thin_lens_defocus_hides_a_marker_nearer_than_the_regular_lens_can_focus():
    cam = CAMERAS["regular"].undistorted()
    assert defocus_diameter_px(cam, 0.07, 0.10) > 10
    assert defocus_diameter_px(cam, 0.10, 0.10) == 0.0
    estimator = PoseEstimator(cam, 0.0047)
    rng = np.random.default_rng(2)
    near, far = (_placement(d, 0.0047, marker_id=0, yaw_deg=90) for d in (0.06, 0.12))  # the authors' marker
    assert all(estimator.detect(render_marker(cam, far, RenderOptions(), rng)) for _ in range(3))
    assert not any(estimator.detect(render_marker(cam, near, RenderOptions(), rng)) for _ in range(3))


def test_motion_blur_spreads_edges_but_keeps_the_light():
    cam = CAMERAS["wide"].undistorted()
    placement = _placement(0.1, 0.01)
    still = render_radiance(cam, placement, RenderOptions())
    moving = render_radiance(cam, placement, RenderOptions(motion_px=(12.0, 0.0)))
    assert moving.sum() == pytest.approx(still.sum(), rel=1e-4)
    row = int(project_corners(cam, placement)[:, 1].mean() + 0.5)
    assert np.abs(np.diff(moving[row])).max() < 0.5 * np.abs(np.diff(still[row])).max()


def test_exposure_and_noise_follow_the_sensor_model():
    options = RenderOptions(full_well_e=4000.0, read_noise_e=5.0)
    flat = np.full((200, 200), 0.5, dtype=np.float32)
    image = expose(flat, options, np.random.default_rng(0)).astype(float)
    electrons = 0.5 * 4000
    assert image.mean() == pytest.approx(0.5 * 255, abs=0.2)
    assert image.std() == pytest.approx(np.sqrt(electrons + 25) * 255 / 4000, rel=0.05)
    dark = expose(flat, RenderOptions(exposure=0.25, noise=False), None)
    assert int(dark[0, 0]) == round(0.125 * 255)


def test_region_detection_matches_full_frame_and_tracker_stays_in_region():
    cam = CAMERAS["wide"].undistorted()
    estimator = PoseEstimator(cam, 0.0047)
    rng = np.random.default_rng(9)
    tracker = MarkerTracker(estimator)
    for step in range(6):
        image = render_marker(cam, _placement(0.07, 0.0047, offset_m=(0.001 * step, -0.0005 * step)), RenderOptions(),
                              rng)
        tracked = tracker.update(image)
        full = estimator.detect(image)
        assert len(tracked) == 1 and np.allclose(tracked[0].corners_px, full[0].corners_px, atol=0.05)
    assert tracker.full_frames == 1


def test_bad_renders_and_estimators_are_refused():
    cam = CAMERAS["wide"]
    with pytest.raises(ValueError, match="in front"):
        render_marker(cam, _placement(-0.05))
    with pytest.raises(ValueError, match="marker id"):
        render_marker(cam, _placement(0.05, marker_id=50))
    with pytest.raises(UserError, match="refinement"):
        PoseEstimator(cam, 0.0047, refinement="apriltag")
    with pytest.raises(UserError, match="dictionary"):
        PoseEstimator(cam, 0.0047, dictionary="DICT_9X9")
