"""The checks of step 2B, specular by the ray tracer, each property on the one function
that produces it: 2B.1 ``reflect`` keeps the angle to the normal and the plane of
incidence; 2B.2 ``refract`` obeys Snell's law n1 sin t1 = n2 sin t2 in the plane of
incidence and reflects totally past the critical angle; 2B.3 ``fresnel_dielectric`` is
((n - 1)/(n + 1))^2 head on, r_s^2 / 2 at Brewster's angle (r_p = 0), 1 past the critical
angle, and the same both ways; 2B.4 ``specular_branches`` makes no flux and loses none
(w_r + eta^2 w_t = rho_s + rho_t) and shows an emitter inside glass at L_e (1 - F) / n^2;
2B.5 ``choose_branch`` takes each branch with its share of the flux (chi-square), keeping
the estimate unbiased; 2B.6 ``split_rays`` sends both branches on with the eye ray's
weight times w, faint ones by Russian roulette; 2B.7 ``choose_one_branch`` sends one on,
its weight divided by its probability. Tolerances are float64 rounding, or 4 standard
errors and chi-square tests at significance 1e-4.
"""
import numpy as np

from photonmap.support.trace import RayTracer

from .grading import (expect, expect_chi_square, expect_close, expect_equal, expect_shape,
                      expect_within_sigma, grades)
from .scenes import (branches_at, branches_of, choice, fresnel, incoming,
                     lamp_in_a_glass_block, one_branch, random_incidence, rays_on,
                     reflectance, refracted, shiny_balls, split)

UP = np.array([0.0, 0.0, 1.0])


def rows_dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def along_the_surface(direction, normal):
    return direction - rows_dot(direction, normal)[:, None] * normal


# 2B.1 reflect: r = d - 2 (d . n) n

@grades("2B.1")
def check_the_mirror_keeps_the_angle_to_the_normal(step):
    direction, normal = random_incidence(2000, seed=21)
    reflected = step.reflect(direction, normal)
    expect_shape(reflected, (2000, 3), "reflected directions of 2000 rays")
    expect_close(np.linalg.norm(reflected, axis=1), 1.0, "length of the reflected "
                 "directions of unit rays", atol=1e-12)
    expect_close(rows_dot(reflected, normal), -rows_dot(direction, normal), "cos of the "
                 "angle of reflection, against that of incidence (the mirror keeps the "
                 "angle, on the side the ray came from)", atol=1e-12)


@grades("2B.1")
def check_the_mirror_keeps_the_part_along_the_surface(step):
    direction, normal = random_incidence(2000, seed=22)
    reflected = step.reflect(direction, normal)
    expect_close(along_the_surface(reflected, normal), along_the_surface(direction, normal),
                 "the part of the reflected direction along the surface, against the "
                 "incoming ray's (the mirror turns only the part along the normal)",
                 atol=1e-12)


# 2B.2 refract: Snell's law, in the plane of incidence, total internal reflection

@grades("2B.2")
def check_snells_law_holds(step):
    direction, total = refracted(step, incoming(45.0), UP[None, :], [1.5])
    expect_equal(total, [False], "total internal reflection of a ray from air into glass "
                 "(n = 1.5) at 45 deg, where Snell's law n1 sin t1 = n2 sin t2 gives sin t2 = "
                 "sin 45 / 1.5 = 0.471")
    angle = np.degrees(np.arccos(-direction[:, 2]))
    expect_close(angle, np.degrees(np.arcsin(np.sin(np.pi / 4) / 1.5)), "angle [deg] of a "
                 "ray refracted from air into glass (n = 1.5) at 45 deg, against Snell's law "
                 "n1 sin t1 = n2 sin t2", atol=1e-9)
    direction, normal = random_incidence(2000, seed=23)
    eta = np.random.default_rng(24).uniform(0.5, 2.5, 2000)
    leaving, total = refracted(step, direction, normal, eta)
    through = ~total
    sin_i = np.sqrt(1.0 - rows_dot(direction, normal) ** 2)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - rows_dot(leaving, normal) ** 2))
    expect_close(eta[through] * sin_t[through], sin_i[through], "eta sin t2 against sin t1 "
                 "of 2000 rays at random indices eta = n2 / n1 (Snell's law)", atol=1e-9)


@grades("2B.2")
def check_the_refracted_ray_goes_through_in_the_plane_of_incidence(step):
    direction, normal = random_incidence(2000, seed=25)
    eta = np.random.default_rng(26).uniform(0.5, 2.5, 2000)
    leaving, total = refracted(step, direction, normal, eta)
    d = direction[~total]
    n = normal[~total]
    t = leaving[~total]
    expect_close(np.linalg.norm(t, axis=1), 1.0, "length of the refracted directions",
                 atol=1e-12)
    expect(np.all(rows_dot(t, n) < 0.0), "a refracted ray goes through the surface (t . n "
           "< 0 for a normal towards the incoming ray); one turns back")
    expect_close(rows_dot(np.cross(d, n), t), 0.0, "(d x n) . t: the refracted ray lies in "
                 "the plane of the incoming ray and the normal", atol=1e-9)
    expect(np.all(rows_dot(along_the_surface(d, n), along_the_surface(t, n)) >= -1e-12),
           "the refracted ray bends to the other side of the normal; it keeps the incoming "
           "ray's direction along the surface")


@grades("2B.2")
def check_total_internal_reflection_past_the_critical_angle(step):
    # Glass into air (eta = 1 / 1.5): the critical angle is asin(1 / 1.5) = 41.81 degrees
    theta = np.concatenate([np.linspace(0.0, 41.7, 40), np.linspace(41.9, 89.0, 40)])
    direction = incoming(theta)
    normal = np.tile(UP, (80, 1))
    leaving, total = refracted(step, direction, normal, np.full(80, 1 / 1.5))
    expect_equal(total, theta > 41.81, "total internal reflection from glass (n = 1.5) into "
                 "air at 0 to 41.7 and 41.9 to 89 deg (the critical angle is 41.81 deg)")
    mirror = direction - 2.0 * rows_dot(direction, normal)[:, None] * normal
    expect_close(leaving[total], mirror[total], "the direction refract returns under total "
                 "internal reflection, against the mirror direction", atol=1e-12)


@grades("2B.2")
def check_equal_indices_and_normal_incidence_do_not_bend(step):
    direction, normal = random_incidence(500, seed=27)
    leaving, total = refracted(step, direction, normal, np.ones(500))
    expect_equal(total, np.zeros(500, dtype=bool), "total internal reflection at eta = 1")
    expect_close(leaving, direction, "rays through eta = 1 (no interface) go straight on",
                 atol=1e-12)
    head_on = np.tile(-UP, (3, 1))
    leaving, _ = refracted(step, head_on, np.tile(UP, (3, 1)), [1.5, 1 / 1.5, 4.0])
    expect_close(leaving, head_on, "rays at normal incidence onto eta = 1.5, 1/1.5 and 4",
                 atol=1e-12)


# 2B.3 fresnel_dielectric: F = (r_s^2 + r_p^2) / 2

@grades("2B.3")
def check_fresnel_head_on_is_the_closed_form(step):
    eta = np.array([1.5, 1.33, 2.42, 4.0, 1 / 1.5, 0.25])
    expect_close(reflectance(step, np.ones(6), eta), ((eta - 1.0) / (eta + 1.0)) ** 2,
                 "F at normal incidence onto eta = 1.5, 1.33, 2.42, 4, 1/1.5, 1/4, against "
                 "((n - 1) / (n + 1))^2", atol=1e-12)


@grades("2B.3")
def check_fresnel_at_brewsters_angle_has_no_p_part(step):
    # At tan(theta_B) = eta the p-polarised part is not reflected (r_p = 0), so
    # F = r_s^2 / 2 with r_s = (1 - eta^2) / (1 + eta^2)
    eta = np.array([1.5, 1.33, 4.0, 1 / 1.5])
    expect_close(reflectance(step, 1.0 / np.sqrt(1.0 + eta**2), eta),
                 0.5 * ((1.0 - eta**2) / (1.0 + eta**2)) ** 2, "F at Brewster's angle onto "
                 "eta = 1.5, 1.33, 4 and 1/1.5, against r_s^2 / 2 (r_p = 0 there)", atol=1e-12)


@grades("2B.3")
def check_fresnel_is_one_under_total_internal_reflection(step):
    theta = np.linspace(42.0, 89.9, 50)               # past asin(1 / 1.5) = 41.81 degrees
    expect_close(reflectance(step, np.cos(np.radians(theta)), np.full(50, 1 / 1.5)), 1.0,
                 "F from glass (n = 1.5) into air at 42 to 89.9 deg, past the critical "
                 "angle 41.81 deg (total internal reflection)", atol=0.0)
    expect_close(reflectance(step, [0.0], [1.5]), 1.0, "F at grazing incidence (cos = 0) "
                 "onto glass", atol=1e-12)


@grades("2B.3")
def check_fresnel_is_the_same_both_ways_and_a_fraction(step):
    theta_i = np.radians(np.linspace(0.0, 85.0, 60))
    theta_t = np.arcsin(np.sin(theta_i) / 1.5)
    expect_close(reflectance(step, np.cos(theta_t), np.full(60, 1 / 1.5)),
                 reflectance(step, np.cos(theta_i), np.full(60, 1.5)), "F back out of glass "
                 "along the refracted ray, against F into it (reciprocity)", atol=1e-12)
    cos_i, eta = np.meshgrid(np.linspace(0.0, 1.0, 41), np.geomspace(0.25, 4.0, 41))
    value = reflectance(step, cos_i.ravel(), eta.ravel())
    expect(np.all((value >= 0.0) & (value <= 1.0)), f"F from {value.min():.4g} to "
           f"{value.max():.4g}: a reflected fraction lies in [0, 1]")
    expect_close(reflectance(step, np.linspace(0.1, 1.0, 10), np.ones(10)), 0.0,
                 "F at eta = 1 (no interface)", atol=1e-15)


# 2B.4 specular_branches: w_r = rho_s + rho_t F, w_t = rho_t (1 - F) / eta^2

@grades("2B.4")
def check_the_branch_weights_conserve_the_flux(step):
    # 1000 eye rays entering (against the outward normal) and 1000 leaving, on mixtures
    # of mirror and glass with rho_s + rho_t <= 1 and indices from 1 to 3
    rng = np.random.default_rng(41)
    direction, normal = random_incidence(2000, seed=42)
    normal[1000:] *= -1.0
    total = rng.uniform(0.0, 1.0, (2000, 3))
    share = rng.uniform(0.0, 1.0, (2000, 3))
    ior = rng.uniform(1.0, 3.0, 2000)
    _, w_r, _, w_t, eta = branches_of(step, direction, normal, total * share,
                                   total * (1.0 - share), ior)
    expect_close(eta, np.where(np.arange(2000) < 1000, ior, 1.0 / ior), "eta = n_t / n_i of "
                 "rays entering (ior) and leaving (1 / ior)", rtol=1e-12)
    expect(np.all(w_r >= 0.0) and np.all(w_t >= 0.0), "the branch weights are not negative")
    expect_close(w_r + eta[:, None] ** 2 * w_t, total, "the branches' flux w_r + eta^2 w_t, "
                 "against rho_s + rho_t (w_r = rho_s + rho_t F, w_t = rho_t (1 - F) / eta^2)",
                 atol=1e-12)


@grades("2B.4")
def check_the_weights_head_on(step):
    # Glass (n = 1.5, F = 0.04) entered and left head on, and a mirror of rho_s = 0.7
    normal = np.array([UP, -UP, UP])                   # outward: enter, leave, a mirror
    specular = np.array([0.0, 0.0, 0.7])[:, None] * np.ones(3)
    _, w_r, _, w_t, _ = branches_of(step, np.tile(-UP, (3, 1)), normal, specular,
                                 np.array([1.0, 1.0, 0.0])[:, None] * np.ones(3),
                                 np.full(3, 1.5))
    expect_close(w_r[:, 0], [0.04, 0.04, 0.7], "w_r head on into glass, out of glass, and "
                 "on a mirror of rho_s = 0.7", atol=1e-12)
    expect_close(w_t[:, 0], [0.96 / 1.5**2, 0.96 * 1.5**2, 0.0], "w_t = (1 - F) / eta^2 "
                 "head on into glass and out of it, and 0 on the mirror", atol=1e-12)


@grades("2B.4")
def check_an_emitter_inside_glass_is_seen_at_l_over_n_squared(step):
    # An eye ray meets the glass block's face head on, refracts and meets the emitter
    # (L_e = 2) inside: it sees L_e (1 - F) / n^2, the radiance side of refraction
    for ior in (1.5, 2.0):
        scene = lamp_in_a_glass_block(ior)
        tracer = RayTracer(scene, workers=1)
        direction = np.array([[0.0, 0.0, -1.0]])
        hits = tracer.intersect(np.array([[0.1, -0.05, 5.0]]), direction)
        material = hits.material
        _, _, inwards, w_t, _ = branches_of(step, direction, hits.shading_normal,
                                         scene.specular[material],
                                         scene.transmission[material], scene.ior[material],
                                         hits.geometric_normal)
        inside = tracer.intersect(tracer.leave(hits, inwards), inwards)
        seen = w_t[0] * scene.emission[inside.material[0]]
        f = ((ior - 1.0) / (ior + 1.0)) ** 2
        expect_close(seen, 2.0 * (1.0 - f) / ior**2, f"radiance of an emitter (L_e = 2) "
                     f"inside glass of n = {ior}, seen head on, against L_e (1 - F) / n^2",
                     rtol=1e-9)


@grades("2B.4")
def check_a_slab_cancels_the_eta_squares(step):
    # Into a slab and out through its parallel face at 0 to 70 degrees
    theta = np.array([0.0, 20.0, 45.0, 70.0])
    normal = np.tile(UP, (4, 1))
    glass = (np.zeros((4, 3)), np.ones((4, 3)), np.full(4, 1.5))
    _, _, inside, w_in, _ = branches_of(step, incoming(theta), normal, *glass)
    _, _, out, w_out, _ = branches_of(step, inside, -normal, *glass)
    f, _ = fresnel(np.cos(np.radians(theta)), 1 / 1.5)
    expect_close(w_in[:, 0] * w_out[:, 0], (1.0 - f) ** 2, "w_t in times w_t out of a "
                 "glass slab, against (1 - F)^2 (the 1/eta^2 and the eta^2 cancel)", atol=1e-9)
    expect_close(out, incoming(theta), "the direction a ray leaves a slab of parallel faces "
                 "with, against the one it came with", atol=1e-9)


# 2B.5 choose_branch: each branch by its share of the flux

@grades("2B.5")
def check_each_branch_is_taken_with_its_share_of_the_flux(step):
    # Grey weights: glass of n = 4 left head on (F = 0.36), half mirror half glass of
    # n = 1.5 head on, and glass (rho_t = 0.9) entered at 60 degrees
    n = 40_000
    rng = np.random.default_rng(51)
    at_60, _ = fresnel(0.5, 1 / 1.5)
    for rho_s, rho_t, f, eta in ((0.0, 1.0, 0.36, 0.25), (0.5, 0.5, 0.04, 1.5),
                                 (0.0, 0.9, float(at_60), 1.5)):
        w_r = rho_s + rho_t * f
        w_t = rho_t * (1.0 - f) / eta**2
        share = w_r / (rho_s + rho_t)
        reflected, probability = choice(step, np.full((n, 3), w_r), np.full((n, 3), w_t),
                                        np.full(n, eta), rng.random(n))
        what = f"branches taken with w_r = {w_r:.4f}, w_t = {w_t:.4f}, eta = {eta}"
        expect_chi_square([reflected.sum(), n - reflected.sum()],
                          [n * share, n * (1.0 - share)], f"{what} (reflected, refracted), "
                          f"against the shares of the flux {share:.4f}, {1 - share:.4f}")
        expect_close(probability, np.where(reflected, share, 1.0 - share), f"probabilities "
                     f"returned for the {what}: those of the branch taken", atol=1e-12)


@grades("2B.5")
def check_following_one_branch_keeps_the_estimate_unbiased(step):
    # Coloured weights: the mean over u of w / P on the branch taken (0 on the other) is
    # each branch's w
    n = 200_000
    w_r = np.tile([0.30, 0.05, 0.60], (n, 1))
    w_t = np.tile([0.20, 0.40, 0.02], (n, 1))
    reflected, probability = choice(step, w_r, w_t, np.full(n, 1.3),
                                    np.random.default_rng(52).random(n))
    expect(np.all((probability > 0.0) & (probability <= 1.0)), "the probability of a branch "
           "taken lies in (0, 1] where both carry light")
    for name, took, weight in (("reflected", reflected, w_r), ("refracted", ~reflected, w_t)):
        carried = np.where(took[:, None], weight / probability[:, None], 0.0)
        expect_within_sigma(carried.mean(axis=0), weight[0], carried.std(axis=0) / np.sqrt(n),
                            f"mean weight w / P the {name} branch carries, against its w")


@grades("2B.5")
def check_a_branch_without_light_is_never_taken(step):
    n = 1000
    u = np.random.default_rng(53).random(n)
    for name, w_r, w_t, reflects in (("a mirror (w_t = 0)", 0.8, 0.0, True),
                                     ("clear glass at eta = 1 (w_r = 0)", 0.0, 0.9, False)):
        reflected, probability = choice(step, np.full((n, 3), w_r), np.full((n, 3), w_t),
                                        np.ones(n), u)
        expect_equal(reflected, np.full(n, reflects), f"reflected flags on {name}")
        expect_close(probability, 1.0, f"probability of the branch with light on {name}")
    _, probability = choice(step, np.zeros((n, 3)), np.zeros((n, 3)), np.ones(n), u)
    expect_close(probability, 0.0, "probability where neither branch carries light")


# 2B.6 split_rays and 2B.7 choose_one_branch: the branches of eye rays in a scene

@grades("2B.6")
def check_each_mirror_and_glass_hit_splits_into_its_branches(step):
    # 300 eye rays on each ball, and 300 on the wall between them
    scene = shiny_balls()
    tracer = RayTracer(scene, workers=1)
    direction, hits = rays_on(tracer, [[-0.5, 0, 4], [0.5, 0, 4], [0, 0.55, 4]], 300, 0.2, 60)
    weight = np.random.default_rng(61).uniform(0.5, 1.0, (900, 3))
    origin, leaving, carried, parent = split(step, scene, tracer, hits, direction, weight, 62)
    reflected, w_r, refracted, w_t, _ = branches_at(step, scene, hits, direction)
    expect_equal(np.bincount(parent, minlength=900), np.repeat([1, 2, 0], 300), "new rays "
                 "from each eye ray on the mirror ball (1), the glass ball (2) and the "
                 "diffuse wall (0: it is shaded, not followed)")
    is_reflected = np.all(np.abs(leaving - reflected[parent]) < 1e-12, axis=1)
    is_refracted = np.all(np.abs(leaving - refracted[parent]) < 1e-12, axis=1)
    expect(np.all(is_reflected | is_refracted), "each new ray goes along the mirror "
           "direction or along Snell's")
    expect_equal(np.sum(is_refracted & ~is_reflected), 300, "refracted rays of 300 eye rays "
                 "on glass")
    expect_close(carried, weight[parent] * np.where(is_reflected[:, None], w_r[parent],
                 w_t[parent]), "the new rays' weights, against the eye ray's weight times "
                 "the branch's w", rtol=1e-12)
    offset = origin - hits.position[parent]
    expect(np.all(np.linalg.norm(offset, axis=1) < 1e-3), "a new ray starts at the hit it "
           "leaves (within 1 mm)")
    normal = hits.geometric_normal[parent]
    expect(np.all(rows_dot(offset, normal) * rows_dot(leaving, normal) > 0.0), "each new ray "
           "starts a little off the surface on the side it goes to (tracer.leave)")


@grades("2B.6")
def check_faint_branches_keep_their_expected_weight(step):
    # 100,000 copies of one eye ray on the glass ball with weight 0.002: both branches are
    # lighter than ROULETTE_WEIGHT, and what survives carries what they would have
    scene = shiny_balls()
    tracer = RayTracer(scene, workers=1)
    n = 100_000
    direction, hits = rays_on(tracer, [[0.6, 0.1, 4.0]], n, 0.0, 63)
    _, leaving, carried, parent = split(step, scene, tracer, hits, direction,
                                        np.full((n, 3), 0.002), 64)
    reflected, w_r, _, w_t, _ = branches_at(step, scene, hits.select(np.arange(1)),
                                            direction[:1])
    is_reflected = np.all(np.abs(leaving - reflected[0]) < 1e-12, axis=1)
    for name, took, w in (("reflected", is_reflected, w_r[0]), ("refracted", ~is_reflected,
                                                                w_t[0])):
        per_ray = np.zeros((n, 3))
        np.add.at(per_ray, parent[took], carried[took])
        expect_within_sigma(per_ray.mean(axis=0), 0.002 * w, per_ray.std(axis=0) / np.sqrt(n),
                            f"mean weight of the faint {name} branches after Russian "
                            "roulette, against the eye ray's weight times w")
    expect(len(parent) <= n, f"{len(parent):,} rays kept of {2 * n:,} faint branches: "
           "Russian roulette keeps the number of rays bounded")


@grades("2B.7")
def check_one_branch_is_taken_by_its_share_of_the_flux(step):
    # Eye rays inside the ball of n = 4 meet its surface head on (F = 0.36): the reflected
    # branch is taken with probability F (rho_t F against rho_t (1 - F), not the radiance
    # weights F and 16 (1 - F)), and then carries w_r / F = 1, the refracted w_t / (1 - F) = 16
    scene = shiny_balls()
    tracer = RayTracer(scene, workers=1)
    n = 40_000
    direction = np.tile([0.0, 0.0, 1.0], (n, 1))
    hits = tracer.intersect(np.tile([0.0, -1.2, 0.0], (n, 1)), direction)
    shiny, leaving, carried = one_branch(step, scene, hits, direction, np.ones((n, 3)), 65)
    reflected, w_r, _, _, _ = branches_at(step, scene, hits.select(np.arange(1)),
                                          direction[:1])
    expect_equal(np.sort(shiny), np.arange(n), "the eye rays one branch goes on from")
    took = np.all(np.abs(leaving - reflected[0]) < 1e-12, axis=1)
    expect_chi_square([took.sum(), n - took.sum()], [n * w_r[0, 0], n * (1 - w_r[0, 0])],
                      "branches taken by rays leaving glass of n = 4 head on (reflected, "
                      f"refracted), against the shares of the flux F = {w_r[0, 0]:.4f}, 1 - F")
    expect_close(carried[:, 0], np.where(took, 1.0, 16.0), "weight w / P of the branch "
                 "taken: 1 reflected, 1/eta^2 = 16 refracted", rtol=1e-9)


@grades("2B.7")
def check_one_branch_keeps_each_branchs_expected_weight(step):
    # 200,000 copies of one eye ray on the half mirror, half glass ball at 30 degrees
    scene = shiny_balls()
    tracer = RayTracer(scene, workers=1)
    n = 200_000
    direction, hits = rays_on(tracer, [[0.4 * np.sin(np.pi / 6), 1.2, 4.0]], n, 0.0, 66)
    weight = np.tile([1.0, 0.5, 0.25], (n, 1))
    shiny, leaving, carried = one_branch(step, scene, hits, direction, weight, 67)
    reflected, w_r, _, w_t, _ = branches_at(step, scene, hits.select(np.arange(1)),
                                            direction[:1])
    took = np.all(np.abs(leaving - reflected[0]) < 1e-12, axis=1)
    for name, chosen, w in (("reflected", took, w_r[0]), ("refracted", ~took, w_t[0])):
        per_ray = np.zeros((n, 3))
        per_ray[shiny[chosen]] = carried[chosen]
        expect_within_sigma(per_ray.mean(axis=0), weight[0] * w, per_ray.std(axis=0)
                            / np.sqrt(n), f"mean weight the {name} branch carries, against "
                            "the eye ray's weight times its w")
