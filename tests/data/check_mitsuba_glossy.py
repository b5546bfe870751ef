"""Check Mitsuba 3's GGX against photonmap/glossy.py before trusting a glossy reference.

    pip install mitsuba
    python tests/data/check_mitsuba_glossy.py

1. Mitsuba's ``roughconductor`` (``distribution: ggx``, ``material: none``) evaluated at
   random pairs of directions: its ``eval`` (f cos) and ``pdf`` against
   ``glossy.evaluate_ggx`` and ``glossy.ggx_pdf`` (the largest relative difference).
2. The ``blendbsdf`` of a ``diffuse`` and a ``roughconductor`` part (as
   ``photonmap.measure.mitsuba`` writes a glossy material) on a plane under a small square
   light in the mirror direction, rendered by Mitsuba's path tracer (one bounce), against
   the quadrature of f = rho_d / pi + rho_g f_GGX over the light: the difference in
   standard errors.
"""

import numpy as np

from photonmap import glossy
from photonmap.measure.mitsuba import import_mitsuba


def check_pointwise(mi, rng, pairs=300):
    context = mi.BSDFContext()
    for alpha in (0.1, 0.4):
        bsdf = mi.load_dict({"type": "roughconductor", "distribution": "ggx", "alpha": alpha,
                             "material": "none"})
        worst_f = worst_pdf = 0.0
        for _ in range(pairs):
            a, b = rng.normal(size=(2, 3))
            a[2], b[2] = abs(a[2]), abs(b[2])
            a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
            interaction = mi.SurfaceInteraction3f()
            interaction.wi = mi.Vector3f(*a)
            interaction.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
            theirs_f = float(np.array(bsdf.eval(context, interaction, mi.Vector3f(*b)))[0])
            theirs_pdf = float(bsdf.pdf(context, interaction, mi.Vector3f(*b)))
            cos_h = glossy.half_vector_cosine(a[None], b[None], np.array([[0.0, 0, 1]]))
            ours_f = glossy.evaluate_ggx(b[None, 2], a[None, 2], cos_h, alpha)[0] * b[2]
            ours_pdf = glossy.ggx_pdf(a[None, 2], cos_h, alpha)[0]
            worst_f = max(worst_f, abs(ours_f - theirs_f) / max(theirs_f, 1e-12))
            worst_pdf = max(worst_pdf, abs(ours_pdf - theirs_pdf) / max(theirs_pdf, 1e-12))
        print(f"roughconductor alpha {alpha}: {pairs} pairs, largest relative difference "
              f"f cos {worst_f:.1e}, pdf {worst_pdf:.1e}")


def check_blend_under_a_light(mi, spp=40_000):
    cos_o = 0.8
    w_o = np.array([np.sqrt(1 - cos_o**2), 0.0, cos_o])
    mirror = np.array([-w_o[0], 0.0, w_o[2]])
    centre, size = 2.0 * mirror, 0.3
    normal = -mirror
    side_a = np.array([0.0, 1.0, 0.0])
    side_b = np.cross(normal, side_a)
    for alpha, kd, ks in ((0.1, 0.4, 0.5), (0.3, 0.3, 0.6)):
        # the quadrature over the light's area
        grid = (np.arange(1500) + 0.5) / 1500 * 2 - 1
        a, b = np.meshgrid(grid, grid, indexing="ij")
        y = (centre + size * (a[..., None] * side_a + b[..., None] * side_b)).reshape(-1, 3)
        distance2 = np.sum(y * y, axis=1)
        w_i = y / np.sqrt(distance2)[:, None]
        cos_h = glossy.half_vector_cosine(np.tile(w_o, (len(w_i), 1)), w_i,
                                          np.tile([0.0, 0, 1], (len(w_i), 1)))
        f = kd / np.pi + ks * glossy.evaluate_ggx(w_i[:, 2], np.full(len(w_i), cos_o), cos_h,
                                                  alpha)
        exact = np.sum(f * w_i[:, 2] * -(w_i @ normal) / distance2) * (2 * size / 1500) ** 2
        # Mitsuba: an orthographic view of a tiny patch of the plane, one bounce
        weight = ks / (kd + ks)
        bsdf = {"type": "blendbsdf", "weight": weight,
                "bsdf_0": {"type": "diffuse",
                           "reflectance": {"type": "rgb", "value": kd / (1 - weight)}},
                "bsdf_1": {"type": "roughconductor", "distribution": "ggx", "alpha": alpha,
                           "material": "none",
                           "specular_reflectance": {"type": "rgb", "value": ks / weight}}}
        transform = mi.ScalarTransform4f()
        scene = mi.load_dict({
            "type": "scene", "integrator": {"type": "path", "max_depth": 2},
            "sensor": {"type": "orthographic",
                       "to_world": transform.look_at(origin=(5 * w_o).tolist(),
                                                     target=[0, 0, 0], up=[0, 0, 1])
                       @ transform.scale([0.001, 0.001, 1]),
                       "film": {"type": "hdrfilm", "width": 4, "height": 4,
                                "rfilter": {"type": "box"}},
                       "sampler": {"type": "independent"}},
            "plane": {"type": "rectangle", "to_world": transform.scale(10), "bsdf": bsdf},
            "light": {"type": "rectangle",
                      "to_world": transform.look_at(origin=centre.tolist(), target=[0, 0, 0],
                                                    up=[0, 1, 0]) @ transform.scale(
                                                        [size, size, 1]),
                      "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 1.0}}}})
        image = np.array(mi.render(scene, spp=spp, seed=2))[..., 0]
        error = image.std() / np.sqrt(image.size)
        print(f"blendbsdf rho_d {kd}, rho_g {ks}, alpha {alpha}: Mitsuba {image.mean():.5f} "
              f"+- {error:.5f}, quadrature {exact:.5f}: "
              f"{abs(image.mean() - exact) / error:.1f} standard errors apart")


def main():
    mi = import_mitsuba()
    check_pointwise(mi, np.random.default_rng(1))
    check_blend_under_a_light(mi)


if __name__ == "__main__":
    main()
