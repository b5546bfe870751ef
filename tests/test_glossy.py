"""The glossy lobe (photonmap/glossy.py): its closed forms, its sampler, its pdf.

- The microfacet distribution and masking hold to the "weak white furnace" (Heitz 2014):
  int D(m) (n.m) dm = 1 and int D(m) G1(w_o) max(0, w_o.m) dm = n.w_o, by quadrature.
- The sampler is tested by chi-square against its pdf, as tests/test_sampling.py tests
  the others: cells over the sphere of directions (and one for those reflected below the
  surface), their expected counts integrated from ``ggx_pdf``, rejected at significance
  1e-4; a negative control (normals drawn from D(m)(n.m) instead of the visible ones)
  is rejected by the same test.
- The weight a sample carries, G1(w_i), is f cos / pdf, and its mean is the lobe's
  directional albedo int f_GGX (n.w_i) dw_i, integrated by quadrature from ``evaluate_ggx``.
"""

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import interpolate, stats

from photonmap import glossy, glossy_passes, load_scene
from photonmap.direct import direct_light
from photonmap.measure.reference import path_trace
from photonmap.render import render
from photonmap.emit import Photons
from photonmap.scatter import trace_photons
from photonmap.scene import scene_from_dict
from photonmap.scene.mtl import roughness_from_shininess
from photonmap.support.image import relative_mse
from photonmap.support.sampling import normalize
from photonmap.support.trace import RayTracer

from mitsuba_checks import check_settings, reference_blocks

DATA = Path(__file__).parent / "data"

ALPHA = 1e-4
ROUGHNESSES = (0.05, 0.1, 0.3, 0.7, 1.0)


def polar_grid(theta_cells, phi_cells, theta_max=np.pi / 2):
    """Midpoints of a (theta, phi) grid over a cap of the sphere: directions (k, 3) and
    each one's solid angle (k,)."""
    theta = (np.arange(theta_cells) + 0.5) * theta_max / theta_cells
    phi = (np.arange(phi_cells) + 0.5) * 2 * np.pi / phi_cells
    t, p = np.meshgrid(theta, phi, indexing="ij")
    direction = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)],
                         axis=-1).reshape(-1, 3)
    solid_angle = (np.sin(t) * (theta_max / theta_cells) * (2 * np.pi / phi_cells)).ravel()
    return direction, solid_angle


def outgoing_at(cos_o):
    return np.array([np.sqrt(1 - cos_o**2), 0.0, cos_o])


@pytest.mark.parametrize("alpha", ROUGHNESSES)
def test_microfacet_area_projects_onto_the_surface(alpha):
    # int D(m) (n.m) dm = 1 over the hemisphere; the midpoint rule in theta, which holds
    # the peak of width ~alpha, to 1e-6
    theta = (np.arange(400_000) + 0.5) * (np.pi / 2) / 400_000
    integrand = glossy.ggx_distribution(np.cos(theta), alpha) * np.cos(theta) * np.sin(theta)
    assert np.sum(integrand) * (np.pi / 2) / 400_000 * 2 * np.pi == pytest.approx(1, abs=1e-6)


@pytest.mark.parametrize("alpha", ROUGHNESSES)
@pytest.mark.parametrize("cos_o", [1.0, 0.8, 0.3, 0.05])
def test_weak_white_furnace(alpha, cos_o):
    # int D(m) G1(w_o) max(0, w_o.m) dm = n.w_o: the microfacets w_o sees project onto the
    # surface as w_o sees it (Heitz 2014, eq. 18); quadrature good to 1e-5 of it
    m, solid_angle = polar_grid(3000, 400)
    w_o = outgoing_at(cos_o)
    integrand = (glossy.ggx_distribution(m[:, 2], alpha) * glossy.smith_g1(cos_o, alpha)
                 * np.maximum(m @ w_o, 0.0))
    assert np.sum(integrand * solid_angle) == pytest.approx(cos_o, rel=1e-5)


def test_masking_is_walter_et_als_form():
    # G1 = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta)) (Walter et al. 2007, eq. 34), written
    # without the tangent; and f_GGX = D G1 G1 / (4 cos cos), written without the cosines
    rng = np.random.default_rng(1)
    cos_i, cos_o, cos_h = rng.uniform(0.01, 1.0, (3, 1000))
    alpha = rng.uniform(0.01, 1.0, 1000)
    tan2 = lambda c: (1 - c * c) / (c * c)                      # noqa: E731
    walter = lambda c: 2 / (1 + np.sqrt(1 + alpha**2 * tan2(c)))  # noqa: E731
    np.testing.assert_allclose(glossy.smith_g1(cos_i, alpha), walter(cos_i), rtol=1e-12)
    textbook = (glossy.ggx_distribution(cos_h, alpha) * walter(cos_i) * walter(cos_o)
                / (4 * cos_i * cos_o))
    np.testing.assert_allclose(glossy.evaluate_ggx(cos_i, cos_o, cos_h, alpha), textbook,
                               rtol=1e-12)


def test_lobe_is_reciprocal_and_zero_below():
    rng = np.random.default_rng(2)
    normal = np.tile([0.0, 0.0, 1.0], (1000, 1))
    a = normalize(rng.normal(size=(1000, 3)))
    b = normalize(rng.normal(size=(1000, 3)))
    f_ab, _ = glossy.glossy_reflectance(a, b, normal, 0.3)
    f_ba, _ = glossy.glossy_reflectance(b, a, normal, 0.3)
    np.testing.assert_allclose(f_ab, f_ba, rtol=1e-12)
    below = (a[:, 2] <= 0) | (b[:, 2] <= 0)
    assert np.all(f_ab[below] == 0) and np.all(f_ab[~below] > 0)


def test_shininess_to_roughness():
    np.testing.assert_allclose(roughness_from_shininess([0, 10, 200, 1e6]),
                               [1.0, np.sqrt(2 / 12), np.sqrt(2 / 202), np.sqrt(2 / 1000002)])


# The sampler against its pdf

def sphere_cells(direction, theta_cells, phi_cells):
    """Cell labels on a (theta, phi) grid of the upper hemisphere; the label
    theta_cells * phi_cells for directions on or below the horizon."""
    theta = np.arccos(np.clip(direction[:, 2], -1, 1))
    phi = np.mod(np.arctan2(direction[:, 1], direction[:, 0]), 2 * np.pi)
    it = np.minimum((theta / (np.pi / 2) * theta_cells).astype(int), theta_cells - 1)
    ip = np.minimum((phi / (2 * np.pi) * phi_cells).astype(int), phi_cells - 1)
    return np.where(direction[:, 2] > 0, it * phi_cells + ip, theta_cells * phi_cells)


def expected_cell_probability(w_o, alpha, theta_cells, phi_cells, sub=24):
    """Each cell's probability under ggx_pdf (sub x sub midpoints a cell), and the rest
    (the directions below the surface) as the last cell's."""
    direction, solid_angle = polar_grid(theta_cells * sub, phi_cells * sub)
    pdf = glossy.ggx_pdf(np.full(len(direction), w_o[2]),
                         glossy.half_vector_cosine(np.tile(w_o, (len(direction), 1)),
                                                   direction,
                                                   np.tile([0.0, 0.0, 1.0],
                                                           (len(direction), 1))), alpha)
    cells = sphere_cells(direction, theta_cells, phi_cells)
    probability = np.bincount(cells, pdf * solid_angle, minlength=theta_cells * phi_cells + 1)
    probability[-1] = 1.0 - probability[:-1].sum()
    return probability


def chi_square_p(observed, probability, least=5.0):
    """p-value of the counts against the cell probabilities, cells expecting fewer than
    ``least`` pooled into one (as Mitsuba's chi2 tests do)."""
    expected = probability * observed.sum()
    small = expected < least
    observed = np.append(observed[~small], observed[small].sum())
    expected = np.append(expected[~small], expected[small].sum())
    if expected[-1] == 0:
        observed, expected = observed[:-1], expected[:-1]
    expected *= observed.sum() / expected.sum()
    return stats.chisquare(observed, expected).pvalue


N = 400_000


@pytest.mark.parametrize("alpha,cos_o", [(0.1, 0.9), (0.3, 0.7), (0.3, 0.1), (0.7, 0.5),
                                         (1.0, 0.95)])
def test_sampler_is_distributed_as_its_pdf(alpha, cos_o):
    rng = np.random.default_rng(int(alpha * 100 + cos_o * 10))
    w_o = outgoing_at(cos_o)
    w_i = glossy.sample_ggx(np.tile(w_o, (N, 1)), alpha, rng.random((N, 2)))
    assert np.allclose(np.linalg.norm(w_i, axis=1), 1.0, atol=1e-12)
    theta_cells, phi_cells = (40, 40) if alpha < 0.2 else (16, 32)
    counts = np.bincount(sphere_cells(w_i, theta_cells, phi_cells),
                         minlength=theta_cells * phi_cells + 1)
    probability = expected_cell_probability(w_o, alpha, theta_cells, phi_cells)
    assert chi_square_p(counts, probability) > ALPHA


def test_chi_square_rejects_normals_that_are_not_the_visible_ones():
    # Negative control: normals drawn from D(m)(n.m) (every microfacet, not the visible
    # ones) and reflected about: a valid sampler of another pdf, rejected against ggx_pdf
    rng = np.random.default_rng(9)
    alpha, cos_o = 0.3, 0.3
    u = rng.random((N, 2))
    tan2 = alpha**2 * u[:, 0] / (1 - u[:, 0])                 # inverse CDF of D(m)(n.m)
    cos_m = 1 / np.sqrt(1 + tan2)
    sin_m = np.sqrt(1 - cos_m**2)
    phi = 2 * np.pi * u[:, 1]
    m = np.stack([sin_m * np.cos(phi), sin_m * np.sin(phi), cos_m], axis=1)
    w_o = np.tile(outgoing_at(cos_o), (N, 1))
    w_i = 2 * np.sum(w_o * m, axis=1)[:, None] * m - w_o
    counts = np.bincount(sphere_cells(w_i, 16, 32), minlength=16 * 32 + 1)
    assert chi_square_p(counts, expected_cell_probability(w_o[0], alpha, 16, 32)) < ALPHA


@pytest.mark.parametrize("alpha", [0.1, 0.3, 1.0])
def test_pdf_integrates_to_one_over_the_sphere(alpha):
    # Every visible normal reflects w_o somewhere: over the whole sphere p(w_i) sums to 1
    # (quadrature about the mirror direction, where the peak is)
    w_o = outgoing_at(0.6)
    local, solid_angle = polar_grid(4000, 256, theta_max=np.pi)
    mirror = np.array([-w_o[0], 0.0, w_o[2]])
    tangent = normalize(np.cross(mirror, [0.0, 1.0, 0.0])[None])[0]
    frame = np.stack([tangent, np.cross(mirror, tangent), mirror])
    w_i = local @ frame
    n = np.tile([0.0, 0.0, 1.0], (len(w_i), 1))
    pdf = glossy.ggx_pdf(np.full(len(w_i), w_o[2]),
                         glossy.half_vector_cosine(np.tile(w_o, (len(w_i), 1)), w_i, n), alpha)
    assert np.sum(pdf * solid_angle) == pytest.approx(1.0, abs=2e-5)


# What a sample weighs: G1(w_i) = f cos / pdf, and on average the directional albedo

def directional_albedo(cos_o, alpha):
    """int f_GGX (n.w_i) dw_i over the hemisphere, by the midpoint rule in (theta, phi)
    on a grid about the mirror direction's pole (fine enough for alpha >= 0.1)."""
    w_i, solid_angle = polar_grid(1500, 300)        # 1e-7 from a grid twice as fine
    w_o = outgoing_at(cos_o)
    f, _ = glossy.glossy_reflectance(np.tile(w_o, (len(w_i), 1)), w_i,
                                     np.tile([0.0, 0.0, 1.0], (len(w_i), 1)), alpha)
    return np.sum(f * w_i[:, 2] * solid_angle)


@pytest.mark.parametrize("alpha,cos_o", [(0.1, 0.9), (0.3, 0.5), (0.7, 0.2), (1.0, 1.0)])
def test_mean_weight_is_the_directional_albedo(alpha, cos_o):
    rng = np.random.default_rng(4)
    n = 200_000
    arriving = -np.tile(outgoing_at(cos_o), (n, 1))
    normal = np.tile([0.0, 0.0, 1.0], (n, 1))
    _, weight, _ = glossy.glossy_bounce(arriving, normal, normal, np.full(n, alpha),
                                        rng.random((n, 2)))
    assert np.all((weight >= 0) & (weight <= 1))
    albedo = directional_albedo(cos_o, alpha)
    assert 0 < albedo <= 1
    assert weight.mean() == pytest.approx(albedo, abs=5 * weight.std() / np.sqrt(n) + 1e-4)


def test_bounce_weight_is_f_cos_over_pdf():
    rng = np.random.default_rng(5)
    n = 10_000
    normal = normalize(rng.normal(size=(n, 3)))
    outgoing = normalize(rng.normal(size=(n, 3)))
    outgoing *= np.sign(np.sum(outgoing * normal, axis=1))[:, None]
    alpha = rng.uniform(0.05, 1.0, n)
    leaving, weight, pdf = glossy.glossy_bounce(-outgoing, normal, normal, alpha,
                                                rng.random((n, 2)))
    f, pdf_again = glossy.glossy_reflectance(outgoing, leaving, normal, alpha)
    cos_i = np.sum(leaving * normal, axis=1)
    above = cos_i > 0
    np.testing.assert_allclose(pdf, pdf_again, rtol=1e-9)
    np.testing.assert_allclose(weight[above], f[above] * cos_i[above] / pdf[above],
                               rtol=1e-8)
    assert np.all(weight[~above] == 0)


def test_bounce_never_leaves_below_the_facet():
    # A smooth normal leaning 30 degrees off the facet's: directions the lobe sends below
    # the facet weigh nothing (the path ends: the light is lost, not created)
    rng = np.random.default_rng(6)
    n = 20_000
    geometric = np.tile([0.0, 0.0, 1.0], (n, 1))
    shading = np.tile([np.sin(0.5), 0.0, np.cos(0.5)], (n, 1))
    arriving = normalize(np.tile([1.0, 0.0, -0.3], (n, 1)))
    leaving, weight, _ = glossy.glossy_bounce(arriving, shading, geometric, np.full(n, 0.5),
                                              rng.random((n, 2)))
    below = leaving[:, 2] <= 0
    assert below.any() and np.all(weight[below] == 0)


def test_mis_weights_of_one_direction_add_up_to_one():
    rng = np.random.default_rng(7)
    a, b = rng.exponential(size=(2, 1000))
    b[:10] = 0.0
    np.testing.assert_allclose(glossy.mis_weight(a, b) + glossy.mis_weight(b, a), 1.0)
    assert np.all(glossy.mis_weight(a[:10], b[:10]) == 1.0)
    assert glossy.mis_weight(np.zeros(1), np.zeros(1))[0] == 0.0


# The lobe in the passes: photons keep their expected power, direct light its closed form

def glossy_floor(glossy=0.8, roughness=0.3, diffuse=0.0, ceiling=0.5, light=None,
                 scale=100.0, glossy_texture=None):
    """A glossy floor (y = 0, 2 ``scale`` wide, its lobe's reflectance mapped by
    ``glossy_texture`` if given) under a diffuse ceiling (y = 2); a point light, or
    ``light``, a square area light facing down."""
    floor = {"diffuse": diffuse, "glossy": glossy, "roughness": roughness}
    if glossy_texture is not None:
        floor["glossy_texture"] = glossy_texture
    data = {
        "camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": floor, "ceiling": {"diffuse": ceiling}},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "floor", "scale": scale,
                    "rotate": {"axis": "x", "degrees": -90}},
                   {"name": "ceiling", "type": "rectangle", "material": "ceiling",
                    "scale": 100, "translate": [0, 2, 0],
                    "rotate": {"axis": "x", "degrees": 90}}],
        "lights": [{"position": [0, 1, 0], "intensity": 1}],
    }
    if light is not None:
        data["materials"]["lamp"] = {"emission": 1.0}
        data["shapes"][1:] = [light]
        data["lights"] = []
    return scene_from_dict(data, path="glossy-floor.toml")


def test_photons_keep_the_power_the_lobe_reflects():
    # Photons straight from a point onto a glossy floor (rho_g 0.8, no diffuse part, so
    # none is stored there) at 60 degrees: P_g = 0.8 of them leave along the lobe with
    # Phi rho_g G1 / P_g, and what reaches the ceiling (stored there) or escapes past it
    # is, on average, Phi rho_g A(w_o) with A the lobe's albedo (quadrature above).
    scene = glossy_floor()
    n = 100_000
    direction = np.tile([np.sin(np.radians(60)), -np.cos(np.radians(60)), 0.0], (n, 1))
    photons = Photons(np.tile([0.0, 1.0, 0.0], (n, 1)), direction, np.full((n, 3), 1.0 / n))
    records, stats_ = trace_photons(scene, RayTracer(scene, workers=1), photons,
                                    rng=np.random.default_rng(31), max_bounces=2)
    assert abs(stats_.glossy - 0.8 * n) < 4 * np.sqrt(n * 0.8 * 0.2)    # only the floor's
    assert np.all(records.bounces == 1)                # all at the ceiling
    reflected = records.power.sum(axis=0) + stats_.escaped_power
    expected = 0.8 * directional_albedo(np.cos(np.radians(60)), 0.3)
    # a photon carries X = G1 / n with probability 0.8, else 0: Var(X) <= E[X^2] <= 0.8/n^2
    sigma = np.sqrt(0.8 / n)
    assert np.all(np.abs(reflected - expected) < 4 * sigma), (reflected, expected)


# The floor of mapped_floor: its lobe's map_Ks (sRGB) and map_Ns (raw, grey), 2 x 2 texels
MAP_KS = np.array([[[255, 255, 255], [255, 128, 64]], [[64, 128, 255], [128, 128, 128]]],
                  dtype=np.uint8)
MAP_NS = np.array([[255, 64], [128, 0]], dtype=np.uint8)


def mapped_floor(tmp_path):
    """glossy_floor's ceiling over a glossy floor read from an OBJ: 4 m square at y = 0,
    its texture coordinates (u, v) = ((x + 2) / 4, (2 - z) / 4), its MTL material Kd 0,
    Ks 0.8, Ns 30 (alpha 0.25) with map_Ks MAP_KS and map_Ns MAP_NS."""
    Image.fromarray(MAP_KS).save(tmp_path / "ks.png")
    Image.fromarray(MAP_NS).save(tmp_path / "ns.png")
    (tmp_path / "floor.mtl").write_text("newmtl polished\nKd 0 0 0\nKs 0.8 0.8 0.8\n"
                                        "Ns 30\nillum 2\nmap_Ks ks.png\nmap_Ns ns.png\n")
    (tmp_path / "floor.obj").write_text(
        "mtllib floor.mtl\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\nvt 0 0\nvt 1 0\n"
        "vt 1 1\nvt 0 1\nusemtl polished\nf 1/1 2/2 3/3 4/4\n")
    return scene_from_dict({
        "camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"ceiling": {"diffuse": 0.5}},
        "shapes": [{"name": "floor", "type": "mesh", "file": "floor.obj"},
                   {"name": "ceiling", "type": "rectangle", "material": "ceiling",
                    "scale": 100, "translate": [0, 2, 0],
                    "rotate": {"axis": "x", "degrees": 90}}],
        "lights": [{"position": [0, 1, 0], "intensity": 1}]}, path=tmp_path / "floor.toml")


def test_photons_keep_the_power_a_mapped_lobe_reflects(tmp_path):
    # Parallel photons at 60 degrees onto mapped_floor, landing uniformly on its middle
    # 3 m: each goes on along the lobe with probability P_g = max_c rho_g(x) (white
    # photons, no diffuse part) and power Phi rho_g(x) G1 / P_g, so what reaches the
    # ceiling or escapes is sum_i Phi rho_g(x_i) A(w_o, alpha(x_i)): rho_g(x) = 0.8 T_Ks,
    # alpha(x) = sqrt(2 / (30 Y(T_Ns) + 2)), T looked up at each landing point's (u, v)
    # from the geometry, and the lobe's albedo A from the quadrature above (a spline
    # through 16 values of alpha).
    scene = mapped_floor(tmp_path)
    n = 100_000
    rng = np.random.default_rng(33)
    landing = np.column_stack([rng.uniform(-1.5, 1.5, n), np.zeros(n), rng.uniform(-1.5, 1.5, n)])
    direction = np.tile([np.sin(np.radians(60)), -np.cos(np.radians(60)), 0.0], (n, 1))
    photons = Photons(landing - 2.0 * direction, direction, np.full((n, 3), 1.0 / n))
    records, stats_ = trace_photons(scene, RayTracer(scene, workers=1), photons, rng=rng,
                                    max_bounces=2)
    assert np.all(records.bounces == 1)                # none on the floor: all at the ceiling
    reflected = records.power.sum(axis=0) + stats_.escaped_power
    material = scene.materials[scene.shapes[0].material]
    uv = np.column_stack([(landing[:, 0] + 2) / 4, (2 - landing[:, 2]) / 4])
    rho_g = 0.8 * material.glossy_texture.lookup(uv)                        # (n, 3)
    luminance = material.exponent_texture.lookup(uv) @ [0.2126, 0.7152, 0.0722]
    alpha = np.sqrt(2.0 / (30.0 * luminance + 2.0))
    nodes = np.linspace(0.25, 1.0, 16)
    albedo = interpolate.CubicSpline(nodes, [directional_albedo(0.5, a) for a in nodes])
    expected = (rho_g * albedo(alpha)[:, None]).sum(axis=0) / n
    p_g = rho_g.max(axis=1)
    # X = Phi rho_g G1 / P_g with probability P_g, else 0: Var(X) <= E[X^2] <= Phi^2 rho_g^2 / P_g
    sigma = np.sqrt(((rho_g / n) ** 2 / p_g[:, None]).sum(axis=0))
    assert np.all(np.abs(reflected - expected) < 4 * sigma), (reflected, expected, sigma)
    assert abs(stats_.glossy - p_g.sum()) < 4 * np.sqrt(np.sum(p_g * (1 - p_g)))
    # The maps matter here: the material's own Ks and alpha would reflect far more
    unmapped = 0.8 * directional_albedo(0.5, 0.25)
    assert np.all(np.abs(unmapped - expected) > 20 * sigma)


SQUARE_LIGHT = {"name": "lamp", "type": "rectangle", "material": "lamp", "scale": 0.2,
                "translate": [-0.5, 1.0, 0.0], "rotate": {"axis": "x", "degrees": 90}}
SEEN_FROM = np.array([np.sin(np.radians(40)), np.cos(np.radians(40)), 0.0])   # w_o


def direct_light_by_both(scene, point, n, rng):
    """The direct light at ``point`` on the floor (y = 0) seen from SEEN_FROM by n eye
    rays: direct_light's shadow rays (weighted by the power heuristic) plus the rays' lobe
    samples that meet the light (weighted by lobe_sample_mis_weight). Its mean (3,) and
    standard error (3,)."""
    tracer = RayTracer(scene, workers=1)
    arriving = -np.tile(SEEN_FROM, (n, 1))
    hits = tracer.intersect(point + np.tile(SEEN_FROM, (n, 1)) * 1e-3, arriving)
    assert np.all(hits.hit)
    normal = np.tile([0.0, 1.0, 0.0], (n, 1))
    lobe = glossy_passes.GlossyLobe.at(scene, hits, arriving)
    by_light = direct_light(scene, tracer, hits.position, normal, normal, np.zeros((n, 3)),
                            rng=rng, glossy=lobe)
    origin, direction, weight, _, pdf = glossy_passes.glossy_rays(
        scene, tracer, hits, arriving, np.ones((n, 3)), rng=rng)
    found = tracer.intersect(origin, direction)
    lit = found.hit & (np.sum(direction * found.geometric_normal, axis=1) < 0)
    light_area = glossy_passes.light_area_of_triangles(scene)
    mis = glossy_passes.lobe_sample_mis_weight(light_area, found, found.distance,
                                               direction, pdf)
    by_lobe = np.zeros((n, 3))
    by_lobe[:len(weight)] = np.where(lit[:, None], weight * mis[:, None], 0.0)
    total = by_light + by_lobe
    return total.mean(axis=0), total.std(axis=0) / np.sqrt(n)


def square_light_quadrature(point, roughness):
    """int f_GGX L_e cos over SQUARE_LIGHT (L_e = 1) at ``point`` on the floor seen from
    SEEN_FROM: the midpoint rule on 400 x 400 points of the light."""
    grid = (np.arange(400) + 0.5) / 400 * 0.4 - 0.2
    x, z = np.meshgrid(grid - 0.5, grid, indexing="ij")
    y = np.stack([x.ravel(), np.ones(x.size), z.ravel()], axis=1) - point
    distance2 = np.sum(y * y, axis=1)
    w_i = y / np.sqrt(distance2)[:, None]
    f, _ = glossy.glossy_reflectance(np.tile(SEEN_FROM, (len(y), 1)), w_i,
                                     np.tile([0.0, 1.0, 0.0], (len(y), 1)), roughness)
    return np.sum(f * w_i[:, 1] * w_i[:, 1] / distance2) * (0.4 / 400) ** 2


def test_light_and_lobe_samples_add_up_to_the_direct_light():
    # A small square light (0.4 m, L_e = 1) 1 m above a glossy point, seen 40 degrees off
    # the normal: shadow rays and lobe samples, each weighted by the power heuristic, give
    # the quadrature of rho_g f_GGX L_e cos over the light, for a sharp and a rough lobe.
    for roughness in (0.05, 0.3):
        scene = glossy_floor(glossy=0.6, roughness=roughness, light=SQUARE_LIGHT)
        mean, error = direct_light_by_both(scene, np.zeros(3), 200_000,
                                           np.random.default_rng(32))
        exact = 0.6 * square_light_quadrature(np.zeros(3), roughness)
        assert np.all(np.abs(mean - exact) < 4 * error + 1e-4 * exact), (roughness, mean,
                                                                         exact, error)


def test_the_direct_light_of_a_mapped_lobe_is_its_texels():
    # The same light over a floor whose lobe's reflectance is 0.6 T(u, v), T the checker
    # of tests/data/textures/ks-checker.png (the floor 4 m wide: 2 x 2 texel blocks 1 m
    # wide, their edges at x, z = 0, +-1), at the centres of a bright block, of a dark
    # one, and on the edge between them (where the look-up blends them): 0.6 T(u, v) times
    # the quadrature, channel by channel (T is coloured)
    scene = glossy_floor(glossy=0.6, roughness=0.3, light=SQUARE_LIGHT, scale=2.0,
                         glossy_texture=str(DATA / "textures" / "ks-checker.png"))
    texture = scene.materials[0].glossy_texture
    for number, point in enumerate(([-0.5, 0.0, 0.5], [0.5, 0.0, 0.5], [0.0, 0.0, 0.5])):
        point = np.array(point)
        uv = np.array([[(point[0] / 2 + 1) / 2, (-point[2] / 2 + 1) / 2]])
        mean, error = direct_light_by_both(scene, point, 100_000,
                                           np.random.default_rng(40 + number))
        exact = 0.6 * texture.lookup(uv)[0] * square_light_quadrature(point, 0.3)
        assert np.all(np.abs(mean - exact) < 4 * error + 1e-4 * exact), (point, mean,
                                                                         exact, error)


# A glossy scene against Mitsuba 3 (tests/data/cornell-glossy-128.npy, tests/data/README.md)

def test_glossy_cornell_box_against_mitsuba():
    # 32x32, 50k photons, 8 spp, final gathering of 16 rays at 2 of them (the settings of
    # tests/test_obj.py's Mitsuba checks). Over seeds 1-8, away from the pixels that see
    # the light: relative MSE 0.0077-0.0086, channel means 0.984-1.005 of Mitsuba's. The
    # diffuse Cornell box (scenes/cornell.toml against tests/data/cornell-256.npy) at the
    # same settings and seeds: 0.0081-0.0095. Bound: the diffuse box's largest, 0.0095,
    # and 2.5% on the means.
    scene = load_scene(DATA / "cornell-glossy.toml")
    reference, light = reference_blocks(DATA / "cornell-glossy-128.npy")
    result = render(scene, check_settings(scene, seed=3))
    image = result.image.astype(np.float64)
    assert relative_mse(image[~light], reference[~light]) < 0.0095
    ratio = image[~light].mean(axis=0) / reference[~light].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.025), ratio
    plan = "\n".join(result.plan)
    assert "read: materials.glossy_box: glossy lobe, GGX alpha 0.05 (roughness)" in plan
    assert "caustic map: 200,000 photons aimed at the bounding spheres of floor, small box" in plan
    assert "specular recursion: left out (no mirror or glass)" in plan
    assert ("glossy lobes: glossy_floor (alpha 0.15), glossy_box (alpha 0.05); eye rays and "
            "gather rays go on along one sample of each lobe (up to 8 bounces)") in plan


@pytest.mark.slow
def test_path_tracer_agrees_with_mitsuba_on_the_glossy_box():
    # The reference path tracer, the ground truth of `reference` and `converge`, on the
    # glossy box: 32x32 at 512 spp, in 8x8 blocks of 4x4 pixels against Mitsuba's.
    # Measured, seeds 5 and 6: mean |difference| 0.98 and 0.91 standard errors (the
    # largest 5.0 and 3.2: rare bright paths, the floor's reflection of the light seen from
    # the ceiling, make single blocks heavy-tailed, hence a bound on the mean), channel
    # means 0.997-0.999 of Mitsuba's. Bounds: 1.3 standard errors and 1%.
    scene = load_scene(DATA / "cornell-glossy.toml")
    result = path_trace(scene, 512, seed=5, width=32, height=32, workers=2)
    reference, _ = reference_blocks(DATA / "cornell-glossy-128.npy")
    image = result.image.astype(np.float64)
    blocks = image.reshape(8, 4, 8, 4, 3).mean(axis=(1, 3))
    expected = reference.reshape(8, 4, 8, 4, 3).mean(axis=(1, 3))
    error = np.sqrt(result.variance.reshape(8, 4, 8, 4, 3).sum(axis=(1, 3)) / 16**2)
    z = (blocks - expected) / error
    assert np.mean(np.abs(z)) < 1.3, np.mean(np.abs(z))
    ratio = image.mean(axis=(0, 1)) / reference.mean(axis=(0, 1))
    assert np.all(np.abs(ratio - 1) < 0.01), ratio
