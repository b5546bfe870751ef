"""Mirrors and glass in both passes: photons carry flux, eye rays carry radiance.

Photon pass (``scatter``):
- Russian roulette on a coloured mixture follows Jensen's P_x = max(rho_x Phi) / max(Phi)
  (chi-square), and the survivors carry rho_x Phi / P_x, so the expected power leaving
  is (rho_d + rho_s + rho_t) Phi.
- A glass sheet hit at 45 degrees reflects the Fresnel fraction F = 0.050240 of the
  photons (binomial), refracts the rest at 28.1255 degrees, and changes no photon's
  power: flux crossing an interface takes no 1/eta^2.
- A glass slab at normal incidence passes (1 - F)^2 (1 + F^2 + F^4 + ...) = (1 - F) /
  (1 + F) of the photons, counting the internal reflections.

Rendering pass (``render``), closed forms at normal incidence (F = 0.04, n = 1.5):
- an emitter seen in a mirror of reflectance 0.7: 0.7 L_e;
- an emitter behind a glass slab: L_e (1 - F) / (1 + F) (the 1/eta^2 of entering and
  the eta^2 of leaving cancel);
- an emitter inside a glass block: L_e (1 - F) / n^2, the radiance side of the asymmetry.

Eye rays through glass (``specular``): through two glass balls in a mirror box at
max_depth 10 an eye ray makes at most 8 rays at once and 71 in all (splitting at every
bounce breaks the first bound).

Step 2B's functions, one at a time: the checks of photonmap/checks/specular.py (the
mirror direction, Snell's law, Fresnel's closed forms, the branch weights, the choice of
a branch), each on the one function it grades, through the submission fixture
(``--impl specular=FILE``), as ``python -m photonmap check specular FILE`` runs them; and
two properties of the written plumbing around them: glass is entered or left as the
geometric normal says, and a mirror direction stays above a smooth surface.
"""

import sys

import numpy as np
import pytest
from scipy import stats

import photonmap.specular as specular       # the plumbing handed out written: the reference's
from photonmap.__main__ import main
from photonmap.checks.grading import check_id, checks_of
from photonmap.emit import Photons
from photonmap.support.image import relative_mse
from photonmap.render import COMPONENTS, RenderSettings, render
from photonmap.scene import load_scene, scene_from_dict
from photonmap.support.trace import RayTracer

from conftest import DATA

F_NORMAL = 0.04                  # ((1.5 - 1) / (1.5 + 1))^2


@pytest.fixture
def scatter(impl):
    return impl("scatter")




@pytest.mark.step_2B
@pytest.mark.parametrize("check", checks_of("specular"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check specular FILE`` runs the same checks on the same hybrids."""
    submission("specular").run(check)


def incoming(theta_degrees):
    """Unit directions arriving at the plane z = 0 from above at angles theta to -z."""
    theta = np.radians(np.atleast_1d(theta_degrees))
    return np.stack([np.sin(theta), np.zeros_like(theta), -np.cos(theta)], axis=1)


UP = np.array([[0.0, 0.0, 1.0]])


@pytest.mark.step_2B
def test_enter_or_leave_is_decided_by_the_geometric_normal():
    # A shading normal tilted 5 degrees off the geometric one must not change whether
    # the ray enters (eta = ior) or leaves (eta = 1 / ior).
    tilt = np.radians(5)
    shading = np.array([[np.sin(tilt), 0.0, np.cos(tilt)]])
    down = incoming(30.0)
    _, _, _, eta_down = specular.dielectric_interface(down, shading, UP, np.array([1.5]))
    _, _, _, eta_up = specular.dielectric_interface(-down, shading, UP, np.array([1.5]))
    assert eta_down[0] == 1.5 and eta_up[0] == pytest.approx(1 / 1.5, abs=1e-15)


@pytest.mark.step_2B
def test_mirror_direction_stays_above_a_smooth_surface():
    # A grazing ray against a shading normal tilted towards it would reflect below the
    # geometric surface; the mirror direction keeps it above.
    tilt = np.radians(10)
    shading = np.array([[-np.sin(tilt), 0.0, np.cos(tilt)]])
    reflected = specular.mirror_direction(incoming(88.0), shading, UP)
    assert reflected[0, 2] > 0
    assert np.linalg.norm(reflected[0]) == pytest.approx(1.0, abs=1e-12)
    # and where nothing is grazing it is the plain mirror about the shading normal
    straight = specular.mirror_direction(incoming(30.0), UP, UP)
    assert np.allclose(straight, specular.reflect(incoming(30.0), UP), atol=1e-15)


def catcher_scene(glass_shape):
    """A glass shape between two large diffuse catchers at y = +1 and y = -1."""
    return scene_from_dict({
        "camera": {"position": [0, 0.5, 3], "look_at": [0, 0, 0], "fov": 30, "width": 4,
                   "height": 4},
        "materials": {"glass": {"transmission": 1.0, "ior": 1.5},
                      "catcher": {"diffuse": 0.5}},
        "shapes": [glass_shape,
                   {"type": "rectangle", "material": "catcher", "translate": [0, 1, 0],
                    "rotate": {"axis": "x", "degrees": 90}, "scale": 10},
                   {"type": "rectangle", "material": "catcher", "translate": [0, -1, 0],
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 10}],
        "lights": [{"type": "point", "position": [0, 0.9, 0], "intensity": 1}],
    })


def photons_at(n, direction, start=(0.0, 0.5, 0.0)):
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    return Photons(np.tile(start, (n, 1)), np.tile(direction, (n, 1)),
                   np.full((n, 3), 1.0 / n))


def binomial_bound(n, p):
    """4 standard deviations of a binomial count (a false alarm once in 16,000 runs)."""
    return 4 * np.sqrt(n * p * (1 - p))


# The photon pass (1B: mirrors and glass scatter photons)

@pytest.mark.step_1B
def test_roulette_on_a_coloured_mixture_keeps_the_expected_power(scatter):
    rho_d, rho_s, rho_t = (np.array([0.5, 0.2, 0.1]), np.array([0.1, 0.3, 0.1]),
                           np.array([0.2, 0.4, 0.6]))
    scene = scene_from_dict({
        "camera": {"position": [0, 3, 0], "look_at": [0, 0, 0], "up": [0, 0, 1], "fov": 30,
                   "width": 4, "height": 4},
        "materials": {"mix": {"diffuse": rho_d.tolist(), "specular": rho_s.tolist(),
                              "transmission": rho_t.tolist(), "ior": 1.5}},
        "shapes": [{"type": "rectangle", "material": "mix", "scale": 100,
                    "rotate": {"axis": "x", "degrees": -90}}],
        "lights": [{"type": "point", "position": [0, 1, 0], "intensity": 1}],
    })
    n = 40_000
    colour = np.array([1.0, 0.5, 0.25])
    photons = photons_at(n, [0.05, -1, 0.02], start=(0.0, 1.0, 0.0))
    photons = Photons(photons.position, photons.direction, np.tile(colour / n, (n, 1)))
    _, result = scatter.trace_photons(scene, RayTracer(scene, workers=1), photons,
                                      rng=np.random.default_rng(31), max_bounces=1)
    # Jensen: P_x = max(rho_x Phi) / max(Phi) = 0.5, 0.15, 0.2; absorbed 0.15
    p = np.array([(rho * colour).max() for rho in (rho_d, rho_s, rho_t)]) / colour.max()
    expected = n * np.append(p, 1 - p.sum())
    observed = [result.diffuse, result.specular, result.refracted, result.absorbed]
    assert stats.chisquare(observed, expected).pvalue > 1e-4
    # The survivors (all cut by the bounce cap of 1) carry rho_x Phi / P_x each ...
    phi = colour / n
    carried = sum(count * rho * phi / p_x for count, rho, p_x in
                  zip(observed[:3], (rho_d, rho_s, rho_t), p))
    assert np.allclose(result.cut_power, carried, rtol=1e-9)
    # ... so the power leaving is (rho_d + rho_s + rho_t) Phi in expectation
    mean = (rho_d + rho_s + rho_t) * colour
    variance_per_photon = sum(p_x * (rho * phi / p_x) ** 2 for rho, p_x in
                              zip((rho_d, rho_s, rho_t), p)) - (mean / n) ** 2
    error = np.sqrt(n * variance_per_photon)
    assert np.all(np.abs(result.cut_power - mean) < 4 * error)


@pytest.mark.step_1B
def test_a_glass_sheet_reflects_the_fresnel_fraction_at_45_degrees(scatter):
    scene = catcher_scene({"type": "rectangle", "material": "glass", "scale": 10,
                           "rotate": {"axis": "x", "degrees": -90}})      # normal +y
    n = 40_000
    photons = photons_at(n, [1, -1, 0])
    records, _ = scatter.trace_photons(scene, RayTracer(scene, workers=1), photons,
                                       rng=np.random.default_rng(32))
    first = records.bounces == 1
    reflected = first & (records.position[:, 1] > 0)
    refracted = first & (records.position[:, 1] < 0)
    assert reflected.sum() + refracted.sum() == n
    assert abs(reflected.sum() - n * 0.050240) < binomial_bound(n, 0.050240)
    angle = np.degrees(np.arccos(-records.direction[refracted, 1]))
    assert np.allclose(angle, 28.1255, atol=5e-4)
    angle = np.degrees(np.arccos(records.direction[reflected, 1]))
    assert np.allclose(angle, 45.0, atol=5e-4)
    # flux takes no 1/eta^2: every photon arrives with the power it left with
    assert np.allclose(records.power[first], 1.0 / n, rtol=1e-12)


@pytest.mark.step_1B
def test_a_glass_slab_passes_one_minus_f_over_one_plus_f(scatter):
    scene = catcher_scene({"type": "cube", "material": "glass", "scale": [5, 0.05, 5]})
    n = 40_000
    # the caustic map's records (path CAUSTIC): each photon is stored once, where it
    # first meets a catcher through the glass alone
    records, _ = scatter.trace_photons(scene, RayTracer(scene, workers=1),
                                       photons_at(n, [0, -1, 0]),
                                       rng=np.random.default_rng(33))
    records = records.select(records.path == scatter.CAUSTIC)
    below = records.position[:, 1] < -0.5
    above = records.position[:, 1] > 0.5
    assert below.sum() + above.sum() == n         # each photon reaches a catcher once
    transmitted = (1 - F_NORMAL) / (1 + F_NORMAL)
    assert abs(below.sum() - n * transmitted) < binomial_bound(n, transmitted)


# The rendering pass (2B: the ray tracer for specular)

def eye_scene(between, emitter_z=0.0, camera_z=5.0):
    """A camera looking down -z at an emitter (L_e = 2) with ``between`` in front of it."""
    return scene_from_dict({
        "camera": {"position": [0, 0, camera_z], "look_at": [0, 0, 0], "fov": 2,
                   "width": 4, "height": 4},
        "materials": {"lamp": {"emission": 2.0},
                      "glass": {"transmission": 1.0, "ior": 1.5},
                      "mirror": {"specular": 0.7}},
        "shapes": [{"type": "rectangle", "material": "lamp", "translate": [0, 0, emitter_z],
                    "scale": 10}] + between,
    })


def eye_render(scene, max_depth=20):
    return render(scene, RenderSettings(photons=0, caustic_photons=0, spp=16, seed=2,
                                        max_depth=max_depth, workers=1)).image


@pytest.mark.step_2B
def test_an_emitter_seen_in_a_mirror(tmp_path):
    # The camera looks along +z at a mirror facing it; behind the camera the emitter
    # faces the mirror. Exactly 0.7 L_e: no randomness on this path.
    scene = scene_from_dict({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, 1], "fov": 2, "width": 4,
                   "height": 4},
        "materials": {"lamp": {"emission": 2.0}, "mirror": {"specular": 0.7}},
        "shapes": [{"type": "rectangle", "material": "mirror", "translate": [0, 0, 2],
                    "rotate": {"axis": "y", "degrees": 180}, "scale": 10},
                   {"type": "rectangle", "material": "lamp", "translate": [0, 0, -1],
                    "scale": 10}],
    })
    assert np.allclose(eye_render(scene), 0.7 * 2.0, rtol=1e-9)


@pytest.mark.step_2B
def test_an_emitter_behind_a_glass_slab():
    # The slab's radiance transmittance with every internal reflection: (1 - F)/(1 + F).
    # Branches lighter than 0.01 play Russian roulette (unbiased); the third-order term
    # is 0.0015 L_e, its roulette noise about 5e-5 L_e on the mean of 256 samples, so the
    # bound 5e-4 separates (1 - F)/(1 + F) = 0.92308 from (1 - F)^2 = 0.9216 (no internal
    # reflections) and from (1 - F)^2 / eta^2 (the 1/eta^2 of entering left uncancelled).
    slab = {"type": "cube", "material": "glass", "translate": [0, 0, 1],
            "scale": [10, 10, 0.1]}
    image = eye_render(eye_scene([slab]))
    transmitted = (1 - F_NORMAL) / (1 + F_NORMAL)
    assert image.mean() == pytest.approx(2.0 * transmitted, rel=5e-4)
    assert np.all(np.abs(image / (2.0 * transmitted) - 1) < 0.01)


@pytest.mark.step_2B
def test_an_emitter_inside_glass_shows_one_over_n_squared():
    # The camera outside a glass block, the emitter inside it: L = L_e (1 - F) / n^2.
    # Deterministic up to the light internal-reflection branches (weight F^2 (1 - F)
    # / n^2 ~ 7e-4 and below, played by roulette), bound 1e-3.
    block = {"type": "cube", "material": "glass", "scale": 2}
    image = eye_render(eye_scene([block], emitter_z=0.0))
    assert image.mean() == pytest.approx(2.0 * (1 - F_NORMAL) / 1.5**2, rel=1e-3)


@pytest.mark.step_2B
def test_components_add_up_to_the_image_and_the_cli_writes_them(tmp_path, capsys):
    scene = load_scene("cornell-spheres")
    result = render(scene, RenderSettings.for_scene(
        scene, photons=5_000, caustic_photons=5_000, spp=2, gather_rays=4, width=24,
        height=24))
    assert set(result.components) == set(COMPONENTS)
    assert np.allclose(sum(result.components.values()), result.image, atol=1e-5)
    for name in ("emitted", "direct", "specular", "caustics", "indirect"):
        assert result.components[name].max() > 0, name
    status = main(["render", "cornell-spheres", "--components", "--photons", "2000",
                   "--caustic-photons", "2000", "--spp", "1", "--size", "8x8",
                   "--no-progress", "--out", str(tmp_path / "spheres.png")])
    assert status == 0
    for name in COMPONENTS:
        assert (tmp_path / f"spheres-{name}.png").exists()
    assert "caustic photons: 2,000 aimed" in capsys.readouterr().out


@pytest.mark.step_2C
def test_final_gathering_matches_mitsuba_on_the_cornell_box():
    # The Cornell box at 64x64 (the reference averaged over 4x4 blocks), 100k photons,
    # 16 spp of which 4 gather with 16 rays each. Measured over seeds 1-5: relative MSE
    # 0.0031-0.0038 (the direct look-up at the same settings: 0.0040-0.0046), channel
    # means 0.996-1.017 of the reference; bounds 0.0055 and 2.5%.
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    reference = reference.reshape(64, 4, 64, 4, 3).mean(axis=(1, 3))
    scene = load_scene("cornell")
    result = render(scene, RenderSettings.for_scene(
        scene, photons=100_000, spp=16, gather_spp=4, gather_rays=16, width=64, height=64,
        seed=3))
    assert any(line.startswith("final gathering: irradiance in")
               for line in result.plan)
    assert relative_mse(result.image, reference) < 0.0055
    ratio = result.image.reshape(-1, 3).mean(axis=0) / reference.reshape(-1, 3).mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.025), ratio


# Eye rays through glass: a bound on the rays they make, and the one-branch choice unbiased

def glass_balls_in_a_mirror_box(ball):
    """Two balls in a row, of the material table ``ball``, inside a mirror cube (rho_s 0.95)
    with the camera: every branch of an eye ray stays in the box and meets glass again."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 2.5], "look_at": [0, 0, 0], "fov": 20, "width": 16,
                   "height": 16},
        "materials": {"mirror": {"specular": 0.95, "diffuse": 0.05}, "ball": ball,
                      "lamp": {"emission": 5.0}},
        "shapes": [
            {"name": "box", "type": "cube", "material": "mirror", "scale": 3},
            {"name": "front ball", "type": "sphere", "material": "ball",
             "center": [0, 0, 1.0], "radius": 0.8, "subdivisions": 3},
            {"name": "back ball", "type": "sphere", "material": "ball",
             "center": [0, 0, -1.0], "radius": 0.8, "subdivisions": 3},
            {"name": "lamp", "type": "rectangle", "material": "lamp",
             "translate": [0, 2.9, 0], "rotate": {"axis": "x", "degrees": 90},
             "scale": 0.5}]})


GLASS = {"transmission": 1.0, "ior": 1.5}


def rays_of_the_rendering_pass(monkeypatch, split_depth, max_depth=10):
    """(rays traced, most rays in one call) per eye ray of the rendering pass."""
    render_module = sys.modules["photonmap.render"]
    calls = []

    class CountingTracer(RayTracer):
        def intersect(self, origin, direction):
            calls.append(len(origin))
            return super().intersect(origin, direction)

    monkeypatch.setattr(render_module, "RayTracer", CountingTracer)
    monkeypatch.setattr(render_module, "SPLIT_DEPTH", split_depth)
    settings = RenderSettings(photons=0, caustic_photons=0, spp=4, max_depth=max_depth,
                              seed=1, workers=1)
    render(glass_balls_in_a_mirror_box(GLASS), settings)
    eye_rays = 16 * 16 * 4                        # one tile: every call is the whole tile's
    return sum(calls) / eye_rays, max(calls) / eye_rays


@pytest.mark.step_2B
def test_eye_rays_through_two_glass_balls_stay_within_the_bound(monkeypatch):
    # specular.py's bound at SPLIT_DEPTH 3: an eye ray makes at most 2^3 = 8 rays at once
    # (the memory: a tile holds at most 8 rays per eye ray) and at most
    # 1 + 2 + 4 + 8 (max_depth - 2) = 71 in all at max_depth 10 (the time). Measured: 38.6
    # rays per eye ray, at most 4.1 at once.
    from photonmap.specular import SPLIT_DEPTH

    total, peak = rays_of_the_rendering_pass(monkeypatch, split_depth=SPLIT_DEPTH)
    assert peak <= 2**SPLIT_DEPTH
    assert total <= 1 + 2 + 4 + 8 * (10 - 2)
    # The bound bites: splitting at every bounce makes 10.6 rays per eye ray at once here
    _, peak_splitting = rays_of_the_rendering_pass(monkeypatch, split_depth=11)
    assert peak_splitting > 2**SPLIT_DEPTH


