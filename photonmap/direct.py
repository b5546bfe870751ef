"""Direct light by shadow rays, beyond 2B: what a diffuse point receives from the lights.

Beyond the lecture. Slide 2B says to "compute diffuse from the photon map and do away
with ambient completely"; like Jensen's renderer, this code takes the *direct* part of
the diffuse light from shadow rays instead, since they give it sharp and noise-free,
and leaves the photon map the indirect part and the caustics. The slides' first problem
holds here: a "shadow ray strikes transparent, refractive object", and the "refracted
shadow ray will now miss the light", so a shadow ray blocked by glass is blocked. The
light that does come through glass is a caustic, and the caustic map (2D) has it.

For each light, one shadow ray per point x:

    area light (radiance L_e, area A; y uniform on it, p_A = 1 / A):
        L_direct(x) = f_r L_e cos(theta_x) cos(theta_y) / |x - y|^2 / p_A(y) * V(x, y)
    point light (intensity I at y):
        L_direct(x) = f_r I cos(theta_x) / |x - y|^2 * V(x, y)

with f_r = rho_d / pi and V the shadow ray's visibility. At a point with a glossy lobe
(``glossy``, :mod:`photonmap.glossy_passes`), f_r gains rho_g f_GGX(w, w_o) times the power
heuristic's weight of the light sample against a sample of the lobe, whose own weight
the eye ray's lobe sample takes where it meets the light.

One rule for which points a light reaches, shared by the renderer and the path tracer
(:mod:`photonmap.measure.reference`): both normals are turned to the side the eye ray
arrived from, and the light must lie above the surface as it is (the geometric normal
n_g) *and* as it is shaded (the shading normal n_s): ``n_g . w > 0`` and ``n_s . w > 0``,
w the direction to the light; cos(theta_x) = n_s . w.

The two functions are lesson 6's exercise (``python -m photonmap assignment direct``):
the irradiance a sampled light point sends (:func:`light_sample_irradiance`, L6.1) and
the shadow rays' sum (:func:`direct_light`, L6.2). Beyond the slides, they carry the
lesson's number rather than a slide's step.
"""

import numpy as np

from .emit import intensity_towards, sample_points_on_light
from .glossy import light_sample_pdf
from .scene import AreaLight
from .support.sampling import channel_max, dot, take
from .support.trace import offset_origin


# Assignment L6.1
def light_sample_irradiance(light, target, light_normal, pdf_area, position, normal,
                            geometric):
    """The irradiance a point y sampled on ``light`` sends to each point x, unoccluded.

    ``E = I(y, -w) / p_A(y) * cos(theta_x) / |x - y|^2`` with w the unit direction from x
    to y: for an area light ``I(y, -w) / p_A(y) = L_e cos(theta_y) / p_A``, the
    solid-angle conversion ``dw = cos(theta_y) dA / |x - y|^2``. Zero where the light lies
    below the surface as it is (``n_g . w <= 0``) or as it is shaded (``n_s . w <= 0``).

    Parameters
    ----------
    light : AreaLight or PointLight
    target, light_normal : (n, 3) float64, the points y sampled on the light
        (:func:`emit.sample_points_on_light`) [m] and its unit normals there
    pdf_area : (n,) float64, their density per area p_A(y) [1/m^2] (unused for a point)
    position : (n, 3) float64, the points x [m]
    normal, geometric : (n, 3) float64, unit shading and geometric normals at x, on the
        side the light is wanted from

    Returns
    -------
    (n, 3) float64, the irradiance E [W/m^2]
    """
    to_light = target - position                                  # (n, 3)
    distance2 = np.maximum(dot(to_light, to_light), np.finfo(np.float64).tiny)
    w = to_light / np.sqrt(distance2)[:, None]
    cos_x = np.maximum(dot(normal, w), 0.0)
    # I(y, -w) / p_A(y): L_e cos(theta_y) / p_A for an area light, I for a point light
    intensity = intensity_towards(light, light_normal, -w, pdf_area)
    irradiance = intensity * (cos_x / distance2)[:, None]
    # The light must be above the surface as it is, not only as it is shaded
    irradiance[dot(geometric, w) <= 0.0] = 0.0
    return irradiance


# Assignment L6.2
def direct_light(scene, tracer, position, normal, geometric, rho_d, *, rng, glossy=None):
    """Direct light reflected by diffuse points: one shadow ray per light per point.

    Parameters
    ----------
    scene : Scene
    tracer : support.trace.RayTracer
    position : (n, 3) float64, the diffuse points x [m]
    normal : (n, 3) float64, unit shading normals on the side the eye ray came from
    geometric : (n, 3) float64, unit geometric normals on the same side
    rho_d : (n, 3) float64, diffuse reflectance
    rng : numpy.random.Generator
    glossy : glossy_passes.GlossyLobe or None, the points' glossy part: its light is
        added, each sample weighted for multiple importance sampling against a lobe
        sample (beyond the lecture: :mod:`photonmap.glossy`)

    Returns
    -------
    (n, 3) float64, ``sum_l (rho_d / pi) E_l V`` [W / (m^2 sr)], E_l the irradiance of a
    point sampled on light l (:func:`light_sample_irradiance`) and V its shadow ray's
    visibility
    """
    radiance = np.zeros((len(position), 3))
    for light in scene.lights:
        target, light_normal, pdf_area = sample_points_on_light(light, len(position), rng=rng)
        irradiance = light_sample_irradiance(light, target, light_normal, pdf_area, position,
                                             normal, geometric)
        lit = np.flatnonzero(channel_max(irradiance) > 0)
        if len(lit) == 0:
            continue
        to_light = take(target, lit) - take(position, lit)
        origin = offset_origin(take(position, lit), take(geometric, lit), to_light,
                               tracer.epsilon)
        visible = lit[~tracer.occluded(origin, take(target, lit))]
        f_r = take(rho_d, visible) / np.pi
        if glossy is not None:          # and rho_g f_GGX, weighted against lobe samples
            f_r += glossy_brdf(glossy, light, visible, target, light_normal, pdf_area,
                               position, normal)
        radiance[visible] += f_r * take(irradiance, visible)
    return radiance


def glossy_brdf(glossy, light, visible, target, light_normal, pdf_area, position, normal):
    """rho_g f_GGX of the lobes at the points ``visible`` towards their light samples,
    weighted against a lobe sample (:mod:`photonmap.glossy_passes`): (v, 3)."""
    to_light = target - position
    distance2 = np.maximum(dot(to_light, to_light), np.finfo(np.float64).tiny)
    w = to_light / np.sqrt(distance2)[:, None]
    light_pdf = None
    if isinstance(light, AreaLight):
        light_pdf = light_sample_pdf(pdf_area, distance2, w, light_normal)
    return glossy.light_sample_brdf(visible, take(w, visible), take(normal, visible),
                                    light_pdf)
