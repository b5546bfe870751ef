"""Glossy reflection, beyond the lecture: a microfacet lobe beside the diffuse one.

Beyond the lecture. The slides know three things a photon does at a surface: it is
absorbed, reflected or refracted, with the probabilities p_d, p_s and p_t of a diffuse
and a specular reflectance and a transparency. Most materials that users bring (every
MTL file with ``Ks``, ``Ns`` and ``illum 2``: plastic, paint, varnish) have a fourth
part, a *glossy* one: a blurred mirror, whose highlight moves with the eye. This module
gives it as a microfacet lobe added to the Lambertian one
(:mod:`photonmap.glossy_passes` says what each pass does with it),

    f_r(x, w_i, w_o) = rho_d / pi + rho_g f_GGX(w_i, w_o)

with rho_g the lobe's reflectance (MTL ``Ks``, TOML ``glossy``) and no Fresnel term, as
Mitsuba 3's ``roughconductor`` with ``material = "none"`` computes it:

    f_GGX(w_i, w_o) = D(h) G1(w_i) G1(w_o) / (4 |n.w_i| |n.w_o|),   h = (w_i + w_o) / |w_i + w_o|

    D(m)  = alpha^2 / (pi ((n.m)^2 (alpha^2 - 1) + 1)^2)        Trowbridge-Reitz (GGX)
    G1(w) = 2 (n.w) / ((n.w) + sqrt(alpha^2 + (1 - alpha^2) (n.w)^2))
          = 2 / (1 + sqrt(1 + alpha^2 tan^2(theta)))             Smith's masking for GGX

(Walter, Marschner, Li and Torrance 2007, "Microfacet models for refraction through rough
surfaces", eq. 33-34), with Smith's separable masking-shadowing G = G1(w_i) G1(w_o).
``alpha`` is the lobe's width: TOML's ``roughness`` is alpha itself; an MTL's Phong
exponent ``Ns`` becomes ``alpha = sqrt(2 / (Ns + 2))`` (:func:`scene.mtl.roughness_from_shininess`:
the map Walter et al. give from a Phong exponent to a Beckmann width, used for GGX too).
Written with the second form of G1, ``f_GGX = D(h) / ((c_i + s_i) (c_o + s_o))`` with
``c = n.w`` and ``s = sqrt(alpha^2 + (1 - alpha^2) c^2)``: no division by a cosine that
goes to zero at grazing angles.

Two closed forms hold the lobe to account (the "weak white furnace", Heitz 2014,
"Understanding the masking-shadowing function in microfacet-based BRDFs", eq. 2 and 18):

    int D(m) (n.m) dm = 1                       the microfacets' area projects onto the
                                                surface's (tests/test_glossy.py)
    int D(m) G1(w_o) max(0, w_o.m) dm = n.w_o   the visible microfacets project onto the
                                                surface as seen from w_o

so the lobe's directional albedo ``int f_GGX (n.w_i) dw_i`` is at most 1. It is less: the
model counts one bounce off the microfacets, and the light that would bounce twice is
lost (by the quadrature of tests/test_glossy.py, straight on: 1.2% at alpha 0.1, 12% at
0.3, 69% at 1), as in Mitsuba's ``roughconductor``.

Sampling, in pbrt's triples (sample / pdf / evaluate): :func:`sample_ggx` draws a
microfacet normal m from the normals *visible* from w_o, ``D_wo(m) = G1(w_o) max(0,
w_o.m) D(m) / (n.w_o)`` (Heitz 2018, "Sampling the GGX distribution of visible normals",
by the spherical caps of Dupuy and Benyoub 2023), and reflects w_o about it. The
reflection's density (the Jacobian of the mirror map is ``1 / (4 |w_o.m|)``) is

    p(w_i) = D_wo(h) / (4 |w_o.h|) = G1(w_o) D(h) / (4 n.w_o)      (:func:`ggx_pdf`)

and a sample's weight is ``f_GGX (n.w_i) / p(w_i) = G1(w_i)``, at most 1: a photon or a
path never grows brighter at a glossy bounce. A direction reflected below the surface
(possible: some visible microfacets face away enough) has weight 0, and the light it
stands for is the lobe's loss.

Everything is isotropic, so the functions of a direction take its cosines to the normal
(and to the half vector); a sampler works in a local frame where the normal is +z
(:func:`support.sampling.to_world`). Photons, eye rays, gather rays and the reference
path tracer all bounce off a lobe through :func:`glossy_bounce`.
"""

import numpy as np

from .support.sampling import dot, orthonormal_basis, to_world


# The lobe: the microfacet distribution D, Smith's masking G1, and f_GGX

def ggx_distribution(cos_m, alpha):
    """D(m) = alpha^2 / (pi ((n.m)^2 (alpha^2 - 1) + 1)^2) for n.m > 0, else 0.

    Parameters
    ----------
    cos_m : (n,) float64, n.m, the cosine of the microfacet normal to the surface normal
    alpha : (n,) or float, the lobe's width

    Returns
    -------
    (n,) float64 [1/sr], the density of microfacet normals per solid angle, weighted so
    that ``int D(m) (n.m) dm = 1``
    """
    alpha2 = np.asarray(alpha, dtype=np.float64) ** 2
    cos2 = cos_m * cos_m
    denominator = cos2 * (alpha2 - 1.0) + 1.0
    return np.where(cos_m > 0.0, alpha2 / (np.pi * denominator * denominator), 0.0)


def masking_root(cos_w, alpha):
    """s = sqrt(alpha^2 + (1 - alpha^2) (n.w)^2): the root in Smith's G1 for GGX."""
    alpha2 = np.asarray(alpha, dtype=np.float64) ** 2
    return np.sqrt(alpha2 + (1.0 - alpha2) * cos_w * cos_w)


def smith_g1(cos_w, alpha):
    """Smith's masking G1(w) = 2 (n.w) / ((n.w) + s) for GGX (0 where n.w <= 0).

    The share of the microfacets' projected area that is seen from w (Walter et al.
    2007, eq. 34, ``2 / (1 + sqrt(1 + alpha^2 tan^2 theta))``, times (n.w) / (n.w)).
    """
    c = np.maximum(cos_w, 0.0)
    return 2.0 * c / (c + masking_root(c, alpha))


def evaluate_ggx(cos_i, cos_o, cos_h, alpha):
    """f_GGX = D(h) G1(w_i) G1(w_o) / (4 (n.w_i) (n.w_o)) = D(h) / ((c_i + s_i)(c_o + s_o)).

    Parameters
    ----------
    cos_i, cos_o : (n,) float64, n.w_i and n.w_o (both must be > 0, else f = 0)
    cos_h : (n,) float64, n.h of the half vector h = (w_i + w_o) / |w_i + w_o|
    alpha : (n,) or float

    Returns
    -------
    (n,) float64 [1/sr], without the reflectance rho_g
    """
    above = (cos_i > 0.0) & (cos_o > 0.0)
    c_i = np.maximum(cos_i, 0.0)
    c_o = np.maximum(cos_o, 0.0)
    value = ggx_distribution(cos_h, alpha) / ((c_i + masking_root(c_i, alpha))
                                               * (c_o + masking_root(c_o, alpha)))
    return np.where(above, value, 0.0)


def ggx_pdf(cos_o, cos_h, alpha):
    """Solid-angle density of :func:`sample_ggx`: p(w_i) = G1(w_o) D(h) / (4 n.w_o).

    Over the whole sphere of w_i (it integrates to 1 there; directions below the surface
    hold the lobe's loss). 0 where n.w_o <= 0.

    Parameters
    ----------
    cos_o : (n,) float64, n.w_o
    cos_h : (n,) float64, n.h, h the half vector of w_o and the sampled w_i
    alpha : (n,) or float
    """
    c_o = np.maximum(cos_o, 0.0)
    # G1(w_o) / (4 n.w_o) = 1 / (2 (c_o + s_o)), finite at grazing w_o
    return np.where(cos_o > 0.0, ggx_distribution(cos_h, alpha)
                    / (2.0 * (c_o + masking_root(c_o, alpha))), 0.0)


def sample_visible_normal(outgoing, alpha, u):
    """Microfacet normals m drawn from those visible from ``outgoing``: density D_wo(m).

    Dupuy and Benyoub 2023, "Sound and complete visible normals sampling for GGX"
    (spherical caps): stretch w_o by alpha into the hemisphere configuration, where the
    visible normals are those of a unit hemisphere seen from w_o; draw a point c
    uniformly on the spherical cap ``z > -w_o.z`` of the unit sphere, take h = c + w_o,
    and unstretch.

    Parameters
    ----------
    outgoing : (n, 3) float64, unit w_o in the local frame (normal +z), w_o.z > 0
    alpha : (n,) or float
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    (n, 3) float64, unit microfacet normals with m.z >= 0
    """
    alpha = np.broadcast_to(np.asarray(alpha, dtype=np.float64), (len(outgoing),))
    stretched = np.stack([alpha * outgoing[:, 0], alpha * outgoing[:, 1], outgoing[:, 2]],
                         axis=1)
    stretched /= np.sqrt(dot(stretched, stretched))[:, None]
    phi = 2.0 * np.pi * u[:, 0]
    z = (1.0 - u[:, 1]) * (1.0 + stretched[:, 2]) - stretched[:, 2]
    sin_theta = np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
    half = np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), z], axis=1)
    half += stretched
    normal = np.stack([alpha * half[:, 0], alpha * half[:, 1], np.maximum(half[:, 2], 0.0)],
                      axis=1)
    length = np.sqrt(dot(normal, normal))
    return normal / np.where(length > 0.0, length, 1.0)[:, None]


def sample_ggx(outgoing, alpha, u):
    """Directions w_i of density :func:`ggx_pdf`: w_o reflected about a visible normal.

    ``w_i = 2 (w_o.m) m - w_o`` with m from :func:`sample_visible_normal`.

    Parameters
    ----------
    outgoing : (n, 3) float64, unit w_o in the local frame (normal +z), w_o.z > 0
    alpha : (n,) or float
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    (n, 3) float64, unit w_i; some lie below the surface (w_i.z <= 0): their weight is 0
    """
    normal = sample_visible_normal(outgoing, alpha, u)
    return 2.0 * dot(outgoing, normal)[:, None] * normal - outgoing


# Both passes bounce off a glossy lobe through this one function

def half_vector_cosine(direction_a, direction_b, normal):
    """n.h for the half vector h of two unit directions (n, 3) (0 where they cancel)."""
    half = direction_a + direction_b
    length = np.sqrt(dot(half, half))
    return dot(half, normal) / np.where(length > 0.0, length, 1.0)


def lobe_frame_normal(outgoing, shading, geometric):
    """The normal a lobe is taken about: the shading normal, or the geometric one where
    w_o lies below the shading normal's horizon (a smooth normal leaning past the ray)."""
    below = dot(outgoing, shading) <= 0.0
    return np.where(below[:, None], geometric, shading)


def glossy_bounce(arriving, shading, geometric, alpha, u):
    """A glossy bounce: a direction from the lobe, its weight f_GGX cos / pdf, its pdf.

    Parameters
    ----------
    arriving : (n, 3) float64, unit directions of travel onto the surface (w_o = -arriving)
    shading, geometric : (n, 3) float64, unit normals on the side the ray came from
    alpha : (n,) float64
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    leaving : (n, 3) float64, unit directions w_i
    weight : (n,) float64, G1(w_i) in [0, 1], 0 where w_i goes below the shading or the
        geometric surface (the path ends there: the lobe's loss)
    pdf : (n,) float64, p(w_i) [1/sr], for multiple importance sampling
    """
    outgoing = -arriving
    normal = lobe_frame_normal(outgoing, shading, geometric)
    tangent, bitangent = orthonormal_basis(normal)
    local = np.stack([dot(outgoing, tangent), dot(outgoing, bitangent),
                      np.maximum(dot(outgoing, normal), 0.0)], axis=1)
    leaving = to_world(sample_ggx(local, alpha, u), normal)
    cos_i = dot(leaving, normal)
    above = (cos_i > 0.0) & (dot(leaving, geometric) > 0.0)
    weight = np.where(above, smith_g1(cos_i, alpha), 0.0)
    pdf = ggx_pdf(local[:, 2], half_vector_cosine(outgoing, leaving, normal), alpha)
    return leaving, weight, pdf


def glossy_reflectance(outgoing, incident, normal, alpha):
    """f_GGX(w_i, w_o) for world directions: w_o to the viewer, w_i to the light (n, 3),
    about unit normals (n, 3) on the viewer's side; and the pdf with which
    :func:`glossy_bounce` would have drawn w_i. Returns (f (n,), pdf (n,))."""
    cos_o = dot(outgoing, normal)
    cos_h = half_vector_cosine(outgoing, incident, normal)
    return (evaluate_ggx(dot(incident, normal), cos_o, cos_h, alpha),
            ggx_pdf(cos_o, cos_h, alpha))


# Multiple importance sampling: light samples and lobe samples of the same light

def mis_weight(pdf_this, pdf_other):
    """Veach's power heuristic: p_this^2 / (p_this^2 + p_other^2) (0 where both are 0).

    A glossy surface's direct light is estimated twice, by a sample of the light (its
    pdf per solid angle ``p_A |x - y|^2 / cos(theta_y)``) and by a sample of the lobe
    that meets the light (:func:`ggx_pdf`); each is weighted by this, the two weights of
    one direction add up to 1, and the sum stays unbiased (Veach 1997, section 9.2).
    A light sample of a point light has weight 1 (no lobe sample can meet it).
    """
    a = pdf_this * pdf_this
    b = pdf_other * pdf_other
    total = a + b
    return np.where(total > 0.0, a / np.where(total > 0.0, total, 1.0), 0.0)


def light_sample_pdf(pdf_area, distance2, direction, light_normal):
    """An area light sample's pdf per solid angle at the lit point, p_A |x - y|^2 /
    cos(theta_y) (0 where the light faces away): (n,) from p_A (n,), |x - y|^2 (n,), the
    unit directions to the light (n, 3) and its normals there (n, 3)."""
    cos_light = -dot(direction, light_normal)
    return np.where(cos_light > 0.0, pdf_area * distance2
                    / np.where(cos_light > 0.0, cos_light, 1.0), 0.0)
