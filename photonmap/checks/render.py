"""The checks of step 2A, the eye rays, each property on the one function that produces it:
2A.1 ``camera_frame`` looks at ``look_at`` with three orthonormal vectors, up the image's
up and right its right (the image is not mirrored); 2A.2 ``film_half_size`` spans the
field of view on the smaller image axis, with the image's aspect ratio; 2A.3
``pixel_samples`` puts every sample inside its pixel (row 0 at the top), uniformly
(chi-square); 2A.4 ``eye_rays`` sends unit rays from the eye, the ray through a pixel's
centre meets the scene where the pinhole projection maps that centre, and the rays
through the film's edges span the field of view; 2A.5 ``emitted_radiance`` shows an
emitter's L_e on the side it emits to and nothing behind it or on surfaces that do not
emit. Tolerances are float64 rounding, and chi-square tests at significance 1e-4.
"""

import numpy as np

from photonmap.scene import load_scene
from photonmap.support.camera import Camera
from photonmap.support.trace import RayTracer

from .grading import expect, expect_chi_square, expect_close, expect_shape, grades
from .scenes import lamp_and_wall


def camera(width, height, fov=40.0, position=(0.0, 0.0, 0.0), look_at=(0.0, 0.0, -1.0),
           up=(0.0, 1.0, 0.0)):
    return Camera(np.array(position, dtype=np.float64), np.array(look_at, dtype=np.float64),
                  np.array(up, dtype=np.float64), float(fov), width, height)


def random_cameras(count, seed):
    """Cameras in random places, looking at random points, with random up vectors."""
    rng = np.random.default_rng(seed)
    cameras = []
    for _ in range(count):
        position = rng.uniform(-5.0, 5.0, 3)
        look_at = position + rng.normal(size=3) * rng.uniform(0.5, 5.0)
        cameras.append(camera(int(rng.integers(1, 300)), int(rng.integers(1, 300)),
                              rng.uniform(10.0, 120.0), position, look_at, rng.normal(size=3)))
    return cameras


def frame_of(step, camera):
    result = step.camera_frame(camera)
    expect(isinstance(result, tuple) and len(result) == 3, "camera_frame returns (forward, "
           "right, up)")
    for vector, what in zip(result, ("forward", "right", "up")):
        expect_shape(vector, (3,), f"the frame's {what}")
    return tuple(np.asarray(vector, dtype=np.float64) for vector in result)


def pinhole_projection(camera, point):
    """Film coordinates (n, 2) [pixels] of points (n, 3), in this module's own words: in the
    frame forward = look_at - position, right = forward x up, up' = right x forward, a
    point at (x, y, z) of the frame is at ((1 + x / (z tan(fov_x / 2))) width / 2,
    (1 - y / (z tan(fov_y / 2))) height / 2), row 0 at the top."""
    forward = camera.look_at - camera.position
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, camera.up)
    right = right / np.linalg.norm(right)
    up = np.cross(right, forward)
    half = np.tan(np.radians(camera.fov) / 2.0)
    ratio = camera.width / camera.height
    local = point - camera.position
    depth = local @ forward
    x = (local @ right) / (depth * half * max(ratio, 1.0))
    y = (local @ up) / (depth * half / min(ratio, 1.0))
    return np.stack([(1.0 + x) * camera.width / 2.0, (1.0 - y) * camera.height / 2.0], axis=1)


# 2A.1 camera_frame

@grades("2A.1")
def check_the_frame_is_orthonormal(step):
    for each in random_cameras(50, seed=1):
        forward, right, up = frame_of(step, each)
        frame = np.stack([forward, right, up])
        expect_close(frame @ frame.T, np.eye(3), "forward, right and up's dot products "
                     f"(unit vectors at right angles) for a camera at "
                     f"{np.round(each.position, 3).tolist()}", atol=1e-12)


@grades("2A.1")
def check_forward_looks_at_the_target_and_the_image_is_upright(step):
    # The Cornell box's camera: at z = 3.9, looking at the origin, up +y. Forward is -z,
    # right +x (the red wall, at x = -1, is on the image's left), up +y
    forward, right, up = frame_of(step, load_scene("cornell").camera)
    expect_close(np.stack([forward, right, up]), [[0, 0, -1], [1, 0, 0], [0, 1, 0]],
                 "forward, right and up of the Cornell box's camera", atol=1e-12)
    for each in random_cameras(50, seed=2):
        forward, right, up = frame_of(step, each)
        towards = each.look_at - each.position
        where = f"a camera at {np.round(each.position, 3).tolist()}"
        expect_close(forward, towards / np.linalg.norm(towards), f"forward of {where}, "
                     "against the unit vector to look_at", atol=1e-12)
        expect(np.dot(up, each.up) > 0.0, f"the image's up of {where} points away from the "
               "camera's up: the image is upside down")
        expect_close(np.dot(np.cross(forward, each.up), up), 0.0, f"the image's up of {where}"
                     ", out of the plane of forward and the camera's up",
                     atol=1e-9 * np.linalg.norm(each.up))
        expect_close(right, np.cross(forward, up), f"right of {where}, against forward x up "
                     "(otherwise the image is mirrored)", atol=1e-12)


# 2A.2 film_half_size

def half_size(step, camera):
    result = step.film_half_size(camera)
    expect(len(result) == 2, "film_half_size returns (half_width, half_height)")
    return np.array([float(result[0]), float(result[1])])


@grades("2A.2")
def check_the_field_of_view_spans_the_smaller_axis(step):
    for width, height, fov in ((64, 64, 90.0), (200, 100, 40.0), (100, 200, 40.0),
                               (256, 256, 39.3077)):
        smaller = half_size(step, camera(width, height, fov))[0 if width < height else 1]
        expect_close(smaller, np.tan(np.radians(fov) / 2.0), f"half the film's "
                     f"{'width' if width < height else 'height'} at distance 1 for a "
                     f"{width} x {height} image with fov = {fov} degrees, against "
                     "tan(fov / 2) (fov in degrees, on the smaller axis)", rtol=1e-12)


@grades("2A.2")
def check_the_film_has_the_images_aspect_ratio(step):
    for width, height in ((200, 100), (100, 200), (7, 5), (1, 300), (64, 64)):
        half_x, half_y = half_size(step, camera(width, height, 50.0))
        expect_close(half_x / half_y, width / height, f"the film's width over its height "
                     f"for a {width} x {height} image (square pixels)", rtol=1e-12)


# 2A.3 pixel_samples

def samples(step, camera, pixel, jitter):
    film = step.pixel_samples(camera, pixel, jitter)
    expect_shape(film, (len(pixel), 2), "film points of the samples")
    return np.asarray(film, dtype=np.float64)


@grades("2A.3")
def check_each_sample_lies_inside_its_pixel(step):
    # Every pixel of a 7 x 5 image (pixel = row * 7 + column, row 0 at the top), with
    # the jitter's extremes and 96 random values
    extremes = np.array([[0.0, 0.0], [1.0 - 1e-9, 1.0 - 1e-9], [0.5, 0.5], [0.0, 1.0 - 1e-9]])
    jitter = np.concatenate([extremes, np.random.default_rng(3).random((96, 2))])
    pixel = np.repeat(np.arange(35), 100)
    jitter = np.tile(jitter, (35, 1))
    film = samples(step, camera(7, 5), pixel, jitter)
    own = np.stack([pixel % 7, pixel // 7], axis=1)
    outside = np.flatnonzero(np.any(np.floor(film) != own, axis=1))
    k = outside[0] if len(outside) else 0
    expect(len(outside) == 0, f"{len(outside)} of {len(pixel)} samples lie outside their "
           f"pixel; the first: pixel {pixel[k]} of a 7 x 5 image (column {own[k, 0]}, row "
           f"{own[k, 1]}, row 0 at the top), jitter ({jitter[k, 0]:.3g}, {jitter[k, 1]:.3g}), "
           f"has its sample at ({film[k, 0]:.3g}, {film[k, 1]:.3g}), outside [{own[k, 0]}, "
           f"{own[k, 0] + 1}) x [{own[k, 1]}, {own[k, 1] + 1})")


@grades("2A.3")
def check_samples_are_uniform_over_the_pixel(step):
    # 40,000 samples of pixel 17 (column 3, row 2) from uniform jitter, in 5 x 5 cells
    film = samples(step, camera(7, 5), np.full(40_000, 17),
                   np.random.default_rng(4).random((40_000, 2)))
    cell = np.clip(np.floor((film - [3.0, 2.0]) * 5.0), 0, 4).astype(np.int64)
    expect_chi_square(np.bincount(cell[:, 1] * 5 + cell[:, 0], minlength=25), None,
                      "samples of one pixel counted in a 5 x 5 grid of cells (uniform "
                      "jitter gives a sample uniform over its pixel)")


# 2A.4 eye_rays

def rays(step, camera, pixel, jitter):
    result = step.eye_rays(camera, pixel, jitter)
    expect(isinstance(result, tuple) and len(result) == 2, "eye_rays returns (origin, "
           "direction)")
    expect_shape(result[0], (len(pixel), 3), "the eye rays' origins")
    expect_shape(result[1], (len(pixel), 3), "the eye rays' directions")
    return np.asarray(result[0], dtype=np.float64), np.asarray(result[1], dtype=np.float64)


@grades("2A.4")
def check_eye_rays_leave_the_eye_as_unit_vectors(step):
    rng = np.random.default_rng(5)
    for each in random_cameras(10, seed=6):
        pixel = rng.integers(0, each.width * each.height, 200)
        origin, direction = rays(step, each, pixel, rng.random((200, 2)))
        where = f"a camera at {np.round(each.position, 3).tolist()}"
        expect_close(origin, np.broadcast_to(each.position, origin.shape), f"the origins of "
                     f"{where}'s rays (a pinhole camera's rays leave the eye)", atol=1e-12)
        expect_close(np.linalg.norm(direction, axis=1), 1.0, f"the lengths of {where}'s ray "
                     "directions", atol=1e-12)


@grades("2A.4")
def check_a_ray_through_a_pixel_centre_meets_what_projects_there(step):
    # The Cornell box with its spheres at 16 x 12: where the ray through a pixel's centre
    # first meets the scene, the pinhole projection maps back to that centre (the rays
    # through the corners leave by the open front)
    scene = load_scene("cornell-spheres")
    view = scene.camera.resized(16, 12)
    pixel = np.arange(16 * 12)
    origin, direction = rays(step, view, pixel, np.full((len(pixel), 2), 0.5))
    hits = RayTracer(scene, workers=1).intersect(origin, direction)
    expect(hits.hit.sum() >= len(pixel) // 2, f"{np.sum(~hits.hit)} of the {len(pixel)} rays "
           "through the pixel centres of the Cornell box's image leave the scene: they point "
           "away from it")
    centre = np.stack([pixel % 16 + 0.5, pixel // 16 + 0.5], axis=1)
    # Embree's float32 distances put the hits about 1e-6 pixels off the ray
    expect_close(pinhole_projection(view, hits.position[hits.hit]), centre[hits.hit],
                 "the film point [pixels] where the pinhole projection maps each first hit, "
                 "against the centre of the pixel whose ray met it", atol=1e-4)


@grades("2A.4")
def check_the_rays_through_the_film_edges_span_the_field_of_view(step):
    # The rays through the middles of opposite edges are fov apart on the smaller axis,
    # 2 atan(aspect tan(fov / 2)) apart on the larger
    for width, height in ((64, 64), (96, 48), (48, 96)):
        view = camera(width, height, 40.0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0))
        film = np.array([[0.0, height / 2], [width - 1e-9, height / 2], [width / 2, 0.0],
                         [width / 2, height - 1e-9]])
        cell = np.floor(film)
        _, direction = rays(step, view, (cell[:, 1] * width + cell[:, 0]).astype(np.int64),
                            film - cell)
        angle = np.degrees(np.arccos(np.clip([direction[0] @ direction[1],
                                              direction[2] @ direction[3]], -1.0, 1.0)))
        half = np.tan(np.radians(20.0))
        ratio = width / height
        expect_close(angle, 2 * np.degrees(np.arctan([half * max(ratio, 1.0),
                                                      half / min(ratio, 1.0)])),
                     f"angles [deg] between the rays through the middles of the left and "
                     f"right, and of the top and bottom edges of a {width} x {height} image "
                     "with fov = 40 degrees", atol=1e-6)
        expect((direction[2] - direction[3]) @ view.up > 0.0, f"a {width} x {height} image: "
               "the ray through the top edge points lower than the one through the bottom "
               "edge (row 0 is the top of the image)")


# 2A.5 emitted_radiance

def seen(step, origin, direction):
    scene = lamp_and_wall()
    hits = RayTracer(scene, workers=1).intersect(origin, direction)
    expect(np.all(hits.hit), "the check's rays meet the scene")
    radiance = step.emitted_radiance(scene, hits, direction)
    expect_shape(radiance, (len(origin), 3), "the emitted radiance seen")
    return np.asarray(radiance, dtype=np.float64)


@grades("2A.5")
def check_an_emitter_shows_its_radiance_on_its_emitting_side(step):
    rng = np.random.default_rng(8)
    origin = np.column_stack([rng.uniform(-0.3, 0.3, (200, 2)), np.full(200, 2.0)])
    target = np.column_stack([rng.uniform(-0.4, 0.4, (200, 2)), np.zeros(200)])
    direction = (target - origin) / np.linalg.norm(target - origin, axis=1, keepdims=True)
    expect_close(seen(step, origin, direction), np.tile([1.0, 2.0, 3.0], (200, 1)),
                 "the radiance of a lamp of L_e = (1, 2, 3) seen from its emitting side at "
                 "200 angles (the same from every direction it emits to)", rtol=1e-12)


@grades("2A.5")
def check_nothing_is_seen_behind_an_emitter_or_on_a_surface_that_does_not_emit(step):
    # From between the lamp (emitting to +z) and the wall: up at the lamp's back, down at
    # the wall, which emits nothing
    origin = np.column_stack([np.random.default_rng(9).uniform(-0.2, 0.2, (200, 2)),
                              np.full(200, -0.5)])
    up = np.tile([0.0, 0.0, 1.0], (200, 1))
    expect_close(seen(step, origin, up), 0.0, "the radiance of a lamp seen from behind "
                 "(it emits towards +z only)")
    expect_close(seen(step, origin, -up), 0.0, "the emitted radiance of a grey wall, which "
                 "emits nothing (its light is the diffuse estimate's)")
