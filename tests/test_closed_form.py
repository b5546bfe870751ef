"""The exact answers themselves, checked against brute force and first principles.

closed_form.py is what the renderers are measured against, so its formulas are checked
here independently: Lambert's polygon formula against direct numerical integration, the
point light's irradiance against energy conservation, the furnace against the energy
balance, the ball lens's focus against Snell's law traced through the scene's own
tessellated sphere.
"""

import numpy as np
import pytest
from scipy import integrate

from photonmap import load_scene

from photonmap.measure import closed_form
from photonmap.specular import refract
from photonmap.support.sampling import dot
from photonmap.support.trace import RayTracer

SQUARE = np.array([[-0.5, 1.0, -0.5], [0.5, 1.0, -0.5], [0.5, 1.0, 0.5], [-0.5, 1.0, 0.5]])


def brute_force_square_irradiance(point, normal, radiance=1.0):
    """E = int L cos(theta_x) cos(theta_y) / r^2 dA over the square of SQUARE (normal -y),
    by adaptive quadrature."""
    light_normal = np.array([0.0, -1.0, 0.0])

    def integrand(z, x):
        y = np.array([x, 1.0, z]) - point
        r2 = y @ y
        cos_x = max(normal @ y, 0.0) / np.sqrt(r2)
        cos_y = max(-(light_normal @ y), 0.0) / np.sqrt(r2)
        return radiance * cos_x * cos_y / r2

    value, _ = integrate.dblquad(integrand, -0.5, 0.5, -0.5, 0.5, epsabs=1e-11,
                                 epsrel=1e-10)
    return value


def test_the_square_constant_is_0_75227():
    # The constant: side 1 at height 1, under the centre. The corner formula
    # 4 A / sqrt(1 + A^2) atan(A / sqrt(1 + A^2)) with A = 1/2 gives 0.7522747.
    assert closed_form.square_under_centre(1.0, 1.0) == pytest.approx(0.75227, abs=5e-6)
    at_centre = closed_form.polygon_irradiance(np.zeros((1, 3)), np.array([[0.0, 1, 0]]),
                                               SQUARE, np.ones(3))
    assert at_centre[0] == pytest.approx(np.full(3, 0.7522747), abs=1e-7)


@pytest.mark.parametrize("point, normal", [
    ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ([0.7, 0.0, 0.3], [0.0, 1.0, 0.0]),
    ([2.0, 0.0, -1.5], [0.0, 1.0, 0.0]),
    ([0.2, 0.3, -0.1], [0.3, 0.9, 0.2]),       # tilted, the square still above it
])
def test_lambert_polygon_formula_matches_numerical_integration(point, normal):
    point = np.array(point)
    normal = np.array(normal) / np.linalg.norm(normal)
    exact = closed_form.polygon_irradiance(point[None], normal[None], SQUARE, np.ones(3))
    # dblquad is asked for 1e-10; the formula is exact: agreement to 1e-8 relative
    assert exact[0, 0] == pytest.approx(brute_force_square_irradiance(point, normal),
                                        rel=1e-8)


def test_polygon_formula_adds_up_over_triangles():
    # The scene's light is two triangles; their irradiances must add up to the square's
    scene = load_scene("plane-square")
    points = np.array([[0.0, 0, 0], [1.3, 0, -0.4], [-3.0, 0, 2.0]])
    normals = np.broadcast_to([0.0, 1.0, 0.0], points.shape)
    light = scene.area_lights[0]
    by_triangles = sum(closed_form.polygon_irradiance(points, normals, t, light.radiance)
                       for t in light.triangles)
    whole = closed_form.polygon_irradiance(points, normals, SQUARE, light.radiance)
    np.testing.assert_allclose(by_triangles, whole, rtol=1e-12)


def test_point_light_irradiance_integrates_to_half_the_power():
    # A point light of intensity I over an infinite plane: half of its 4 pi I reaches it,
    # int_0^inf E(rho) 2 pi rho d rho = 2 pi I, whatever the height.
    intensity, height = 1.7, 0.6
    light = np.array([0.0, height, 0.0])

    def ring(rho):
        e = closed_form.point_light_irradiance(np.array([[rho, 0.0, 0.0]]),
                                               np.array([[0.0, 1.0, 0.0]]), light,
                                               np.full(3, intensity))
        return 2.0 * np.pi * rho * e[0, 0]

    total, _ = integrate.quad(ring, 0.0, np.inf, epsabs=1e-12, epsrel=1e-10, limit=200)
    assert total == pytest.approx(2.0 * np.pi * intensity, rel=1e-8)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.8, 0.95])
def test_furnace_radiance_balances_the_light(rho):
    # All of the light's 4 pi I is absorbed by the wall: (1 - rho) E 4 pi R^2 = 4 pi I,
    # and the radiance leaving a diffuse wall is rho E / pi.
    intensity, radius = 2.5, 1.3
    radiance = closed_form.furnace_radiance(rho, intensity, radius)
    if rho == 0:
        assert radiance == 0.0
        return
    irradiance = np.pi * radiance / rho
    absorbed = (1.0 - rho) * irradiance * 4.0 * np.pi * radius**2
    assert absorbed == pytest.approx(4.0 * np.pi * intensity, rel=1e-12)


def test_furnace_bounds_hold_the_sphere_and_shrink_with_tessellation():
    scene = load_scene("furnace")
    low, high = closed_form.furnace_bounds(scene)
    sphere = closed_form.furnace_radiance(0.5, 1.0, 1.0)
    assert np.all(low <= sphere) and np.all(sphere <= high)
    # 6 subdivisions: the polyhedron's answer is within 2e-4 of the sphere's
    assert np.all((high - low) / sphere < 2e-4)
    coarse = load_scene_with_subdivisions(scene, 3)
    low3, high3 = closed_form.furnace_bounds(coarse)
    assert np.all(high3 - low3 > 8 * (high - low))


def load_scene_with_subdivisions(scene, subdivisions):
    import tomllib

    from photonmap.scene import scene_from_dict

    with open(scene.path, "rb") as file:
        data = tomllib.load(file)
    data["shapes"][0]["subdivisions"] = subdivisions
    return scene_from_dict(data, path=scene.path)


def test_ball_lens_focus_matches_snell_through_the_scene_sphere():
    # Parallel rays at height h above the axis, traced through the ball-lens scene's own
    # glass sphere (the tessellated mesh, smooth normals, specular.refract), cross the axis
    # at z(h) = f + a h^2 + ...: the paraxial limit is f = n R / (2 (n - 1)) = 1.5 R.
    scene = load_scene("ball-lens")
    tracer = RayTracer(scene, workers=1)
    ball = next(s for s in scene.shapes if s.name == "ball")
    centre = np.array([0.0, 1.5, 0.0])
    n = scene.materials[ball.material].ior
    heights = np.linspace(0.02, 0.12, 11)
    origin = np.stack([heights, np.full_like(heights, 3.0), np.zeros_like(heights)], axis=1)
    direction = np.broadcast_to([0.0, -1.0, 0.0], origin.shape).copy()

    for eta in (n, 1.0 / n):                          # into the glass, then out of it
        hits = tracer.intersect(origin, direction)
        assert np.all(hits.material == ball.material)
        normal = np.where((dot(direction, hits.shading_normal) < 0)[:, None],
                          hits.shading_normal, -hits.shading_normal)
        direction, total_internal = refract(direction, normal, eta)
        assert not np.any(total_internal)
        origin = tracer.leave(hits, direction)

    # Where each outgoing ray crosses the axis x = 0, as a distance below the centre
    t = -origin[:, 0] / direction[:, 0]
    focus = centre[1] - (origin[:, 1] + t * direction[:, 1])
    fit = np.polyfit(heights**2, focus, 1)             # focus = f + a h^2
    f = closed_form.ball_lens_focus(n, 1.0)
    assert f == pytest.approx(1.5)
    # The mesh's facets lie within 7e-5 R of the sphere; the fit's residual is ~1e-4
    assert fit[1] == pytest.approx(f, abs=2e-3)
    assert fit[0] < 0                                   # marginal rays focus nearer


@pytest.mark.parametrize("name", ["plane-point", "plane-square"])
def test_plane_images_pixel_means_have_converged(name):
    # The pixel means are a midpoint rule; its error falls as 1/q^2, so the difference
    # between q = 8 and q = 16 bounds the error at 16 by a third of it.
    scene = load_scene(name)
    fine = closed_form.plane_image(scene, 16, 16, quadrature=16)
    coarse = closed_form.plane_image(scene, 16, 16, quadrature=8)
    assert np.max(np.abs(fine - coarse) / fine) < 1e-3
    centre = closed_form.plane_image(scene, 257, 257, quadrature=2)[128, 128]
    rho = 0.8
    point = np.zeros((1, 3))
    up = np.array([[0.0, 1.0, 0.0]])
    if name == "plane-point":
        expected = rho / np.pi * closed_form.point_light_irradiance(
            point, up, np.array([0.0, 1, 0]), np.ones(3))[0]
    else:
        expected = rho / np.pi * closed_form.square_under_centre(1.0, 1.0) * np.ones(3)
    # The centre pixel is about 1 cm across around the point under the light, where
    # E = E_0 (1 - 1.5 rho^2 / h^2 + ...): its mean is within 1.4e-4 of E_0
    np.testing.assert_allclose(centre, expected, rtol=2e-4)


def test_exact_image_is_none_without_a_closed_form():
    assert closed_form.exact_image(load_scene("cornell")) is None
    assert closed_form.exact_image(load_scene("furnace")).shape == (32, 32, 3)
