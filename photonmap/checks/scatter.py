"""The checks of step 1B, scatter: Russian roulette's probabilities and outcomes, the
survivors' power and directions, and the photon pass as a whole, which keeps the
expected power, reports what the bounce cap cuts and stores a photon at every diffuse hit.

The closed white box: a point light inside a closed box of reflectance rho (the same in
every channel). Every photon hits a wall, so a photon is stored at each hit and survives
each with probability P_d = rho, keeping its power. The number of hits of one photon is
geometric: mean 1/(1 - rho), variance rho/(1 - rho)^2, so the stored power of N photons has
mean Phi/(1 - rho) and standard deviation Phi sqrt(rho/N)/(1 - rho). With a bounce cap B
the mean is Phi (1 - rho^B)/(1 - rho) and the cut power has mean Phi rho^B.

Glass is checked against Snell's law and Fresnel's equations (:func:`scenes.fresnel`).
"""

import numpy as np

from photonmap.scatter_log import ABSORBED, DIFFUSE, REFRACTED, SPECULAR
from photonmap.support.trace import RayTracer

from .grading import (expect, expect_chi_square, expect_close, expect_equal, expect_shape,
                      expect_within_sigma, grades)
from .scenes import (closed_box, first_hits_on_a_mixed_floor, floor_of, fresnel,
                     glass_bounce, photons_down, shoot, smooth_low_poly_furnace,
                     survivors_of_a_mixed_floor)


# 1B.1 roulette_probabilities: Jensen's P_x = max(rho_x Phi) / max(Phi)

@grades("1B.1")
def check_probabilities_are_jensens_for_rgb_power(step):
    # Row 0: Phi = (1, 0.5, 0.25): P_d = max(0.2, 0.4, 0.1) = 0.4, P_s = 0.1,
    # P_t = max(0, 0, 0.125) = 0.125; row 1: white power on grey 0.5: P_d = 0.5; row 2:
    # no power at all: nothing is chosen (and nothing is divided by zero)
    power = np.array([[1.0, 0.5, 0.25], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    diffuse = np.array([[0.2, 0.8, 0.4], [0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    specular = np.array([[0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.3, 0.3, 0.3]])
    transmission = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 0.0], [0.1, 0.1, 0.1]])
    p_d, p_s, p_t = step.roulette_probabilities(power, diffuse, specular, transmission)
    expect_shape(p_d, (3,), "P_d of three hits")
    expect_close(p_d, [0.4, 0.5, 0.0], "P_d = max(rho_d Phi) / max(Phi) of three hits",
                 rtol=1e-12)
    expect_close(p_s, [0.1, 0.0, 0.0], "P_s = max(rho_s Phi) / max(Phi)", rtol=1e-12)
    expect_close(p_t, [0.125, 0.0, 0.0], "P_t = max(rho_t Phi) / max(Phi)", rtol=1e-12)
    # a part no surface of the scene has is given as None: its P is 0
    p_d, p_s, p_t = step.roulette_probabilities(power, diffuse, None, None)
    expect_close(p_s, np.zeros(3), "P_s where no surface is specular (None)")
    expect_close(p_t, np.zeros(3), "P_t where no surface is transparent (None)")
    expect_close(p_d, [0.4, 0.5, 0.0], "P_d beside parts given as None", rtol=1e-12)


@grades("1B.1")
def check_probabilities_are_scaled_down_when_channels_disagree(step):
    # rho_d = (0.9, 0, 0) and rho_s = (0, 0.9, 0) under white power: max(rho_d Phi)/max(Phi)
    # and max(rho_s Phi)/max(Phi) are 0.9 each, 1.8 together; scaled to add up to 1, each
    # is 1/2 (and a survivor carries Phi rho / (1/2), still rho Phi on average)
    p_d, p_s, p_t = step.roulette_probabilities(np.ones((1, 3)), np.array([[0.9, 0, 0]]),
                                                np.array([[0, 0.9, 0]]), np.zeros((1, 3)))
    expect(p_d[0] + p_s[0] + p_t[0] <= 1.0 + 1e-12, f"p_d + p_s + p_t = "
           f"{p_d[0] + p_s[0] + p_t[0]:.6g} where at most 1 was expected (the slide's "
           "(p_d + p_s + p_t) <= 1)")
    expect_close([p_d[0], p_s[0], p_t[0]], [0.5, 0.5, 0.0], "P_d, P_s, P_t of rho_d = "
                 "(0.9, 0, 0), rho_s = (0, 0.9, 0) under white power", rtol=1e-12)


@grades("1B.1")
def check_roulette_stays_a_probability_when_channels_disagree(step):
    # The same material as a floor: half the photons reflected diffusely, half
    # specularly (chi-square), none refracted or absorbed
    scene = floor_of({"diffuse": [0.9, 0, 0], "specular": [0, 0.9, 0]})
    n = 40_000
    tracer = RayTracer(scene, workers=1)
    _, stats = step.trace_photons(scene, tracer, photons_down(n),
                                  rng=np.random.default_rng(22), max_bounces=1)
    expect_chi_square([stats.diffuse, stats.specular], [n / 2, n / 2],
                      "diffuse and specular outcomes on rho_d = (0.9, 0, 0), "
                      "rho_s = (0, 0.9, 0)")
    expect_equal(stats.refracted + stats.absorbed, 0, "photons refracted or absorbed "
                 "where p_d + p_s = 1")


# 1B.2 roulette: where xi falls in the probability map

@grades("1B.2")
def check_the_outcome_is_where_xi_falls(step):
    # p_d = 0.3, p_s = 0.2, p_t = 0.4: [0, 0.3) diffuse, [0.3, 0.5) specular,
    # [0.5, 0.9) refracted, [0.9, 1) absorbed
    xi = np.array([0.0, 0.2999, 0.3, 0.4999, 0.5, 0.8999, 0.9, 0.9999])
    n = len(xi)
    outcome = step.roulette(np.full(n, 0.3), np.full(n, 0.2), np.full(n, 0.4), xi)
    expected = np.array([DIFFUSE, DIFFUSE, SPECULAR, SPECULAR, REFRACTED, REFRACTED,
                         ABSORBED, ABSORBED])
    expect_shape(outcome, (n,), "outcomes of 8 hits")
    expect_equal(np.asarray(outcome).astype(np.int64), expected,
                 f"outcomes ({DIFFUSE} diffuse, {SPECULAR} specular, {REFRACTED} refracted, "
                 f"{ABSORBED} absorbed) at xi = 0, 0.2999, 0.3, 0.4999, 0.5, 0.8999, 0.9, "
                 "0.9999")
    # where a part has probability 0 it never happens, not even at xi = 0
    outcome = step.roulette(np.zeros(2), np.zeros(2), np.array([0.5, 0.0]), np.zeros(2))
    expect_equal(np.asarray(outcome).astype(np.int64), [REFRACTED, ABSORBED],
                 "outcomes at xi = 0 with p_d = p_s = 0 and p_t = 0.5, then 0")


@grades("1B.2")
def check_roulette_outcomes_follow_the_probability_map(step):
    # A mixed floor, p_d = 0.3, p_s = 0.2, p_t = 0.4, absorbed 0.1: the outcome counts of
    # many first hits pass a chi-square test against those probabilities.
    n = 50_000
    _, stats = first_hits_on_a_mixed_floor(step, n)
    observed = [stats.diffuse, stats.specular, stats.refracted, stats.absorbed]
    expect_chi_square(observed, n * np.array([0.3, 0.2, 0.4, 0.1]),
                      "outcomes of 50,000 first hits (diffuse, specular, refracted, "
                      "absorbed) on p_d = 0.3, p_s = 0.2, p_t = 0.4")


# 1B.3 survivor_power: Phi rho / P

@grades("1B.3")
def check_survivor_power_is_phi_rho_over_p(step):
    power = np.array([[1.0, 0.5, 0.25], [2.0, 2.0, 2.0], [0.3, 0.0, 0.1]])
    reflectance = np.array([[0.2, 0.8, 0.4], [0.5, 0.5, 0.5], [0.9, 0.1, 0.0]])
    probability = np.array([0.4, 0.5, 0.27])
    survivor = step.survivor_power(power, reflectance, probability)
    expect_close(survivor, power * reflectance / probability[:, None],
                 "survivor power Phi rho / P [W]", rtol=1e-12)


@grades("1B.3")
def check_coloured_walls_keep_each_channels_expected_power(step):
    # Jensen's RGB roulette: P_d = max(rho Phi)/max(Phi) and Phi -> Phi rho / P_d keep
    # E[stored power] = Phi / (1 - rho_c) in every channel c. Standard errors from 8
    # independent runs.
    rho = np.array([0.8, 0.4, 0.1])
    scene = closed_box(rho.tolist())
    power = scene.point_lights[0].power
    runs = np.array([np.asarray(shoot(step, scene, 10_000, seed=100 + s)[0].power).sum(axis=0)
                     for s in range(8)])
    mean = runs.mean(axis=0)
    error = runs.std(axis=0, ddof=1) / np.sqrt(len(runs))
    expect_within_sigma(mean, power / (1 - rho), error, "stored power in a closed box of "
                        "reflectance (0.8, 0.4, 0.1), Phi / (1 - rho) per channel [W]",
                        sigmas=4.5, slack=1e-12)


# 1B.4 dielectric_bounce: reflected with probability F, refracted by Snell's law

@grades("1B.4")
def check_snell_and_fresnel_from_outside_the_glass(step):
    # At normal incidence F = ((n - 1) / (n + 1))^2 = 0.04; at 60 degrees F = 0.0892 and
    # sin(theta_t) = sin(60) / 1.5. The reflected share of 100,000 photons within 4
    # binomial standard errors of F; each leaves by the mirror or by Snell's law.
    n = 100_000
    for degrees in (0.0, 60.0):
        cos_i = np.cos(np.radians(degrees))
        arriving, leaving = glass_bounce(step, cos_i, False, n, seed=int(degrees) + 1)
        expect_shape(leaving, (n, 3), "directions leaving the glass")
        expect_close(np.linalg.norm(leaving, axis=1), 1.0, "length of the directions "
                     "leaving the glass", atol=1e-9)
        f, cos_t = fresnel(cos_i, 1.0 / 1.5)
        reflected = leaving[:, 2] > 0
        expect_within_sigma(reflected.mean(), f, np.sqrt(f * (1 - f) / n),
                            f"share of photons reflected by glass of index 1.5 at "
                            f"{degrees:g} degrees, Fresnel's F")
        mirror = arriving * np.array([1.0, 1.0, -1.0])
        expect_close(leaving[reflected], mirror[0], f"reflected directions at {degrees:g} "
                     "degrees (the mirror direction)", atol=1e-9)
        refracted = np.array([np.sqrt(1 - cos_t * cos_t), 0.0, -cos_t])
        expect_close(leaving[~reflected], refracted, f"refracted directions at "
                     f"{degrees:g} degrees, sin(theta_t) = sin(theta_i) / 1.5",
                     atol=1e-9)


@grades("1B.4")
def check_snell_and_total_internal_reflection_from_inside_the_glass(step):
    # Leaving the glass (arriving along the outward normal): eta = 1.5, so at 30 degrees
    # sin(theta_t) = 0.75 and F = 0.0915; beyond the critical angle, asin(1 / 1.5) =
    # 41.8 degrees, every photon is reflected.
    n = 100_000
    cos_i = np.cos(np.radians(30.0))
    arriving, leaving = glass_bounce(step, cos_i, True, n, seed=7)
    f, cos_t = fresnel(cos_i, 1.5)
    reflected = leaving[:, 2] < 0
    expect_within_sigma(reflected.mean(), f, np.sqrt(f * (1 - f) / n),
                        "share of photons reflected inside glass of index 1.5 at 30 "
                        "degrees, Fresnel's F")
    expect_close(leaving[~reflected], [np.sqrt(1 - cos_t * cos_t), 0.0, cos_t],
                 "directions refracted out of the glass at 30 degrees, sin(theta_t) = "
                 "1.5 sin(theta_i)", atol=1e-9)
    arriving, leaving = glass_bounce(step, np.cos(np.radians(50.0)), True, 1000, seed=8)
    expect_close(leaving, arriving[0] * np.array([1.0, 1.0, -1.0]), "directions inside "
                 "glass at 50 degrees, beyond the critical angle (all reflected)", atol=1e-9)


# 1B.5 scatter_survivors: the survivors' directions, power and path

@grades("1B.5")
def check_survivors_leave_by_their_outcome(step):
    # 40,000 photons straight down (within 6 degrees) on a floor of p_d = 0.3, p_s = 0.2,
    # p_t = 0.4 (glass of index 1.5), outcomes given in turn: the absorbed ones are gone;
    # the others carry Phi rho / P of their outcome and leave off the surface, on the
    # side they leave to: diffusely by the cosine law about the normal (chi-square of
    # cos^2 in 10 bins), by the mirror, or by Fresnel's choice (reflected, or refracted
    # by Snell's law); a diffuse bounce makes the path INDIRECT, a specular one CAUSTIC
    # unless it was INDIRECT already.
    n = 40_000
    flight, hits, probabilities, outcome, survivors, tracer = survivors_of_a_mixed_floor(
        step, n, seed=30)
    row = np.asarray(survivors.photon)
    expect_equal(np.sort(row), np.flatnonzero(outcome != 3), "the photons that go on: "
                 "every one not absorbed, once")
    kind = outcome[row]
    power = np.asarray(survivors.power)
    rho = np.array([0.3, 0.2, 0.4])[kind]
    chance = np.choose(kind, [p[row] for p in probabilities])
    expect_close(power, flight.power[row] * (rho / chance)[:, None], "the survivors' power, "
                 "Phi rho / P of their outcome [W]", rtol=1e-12)
    leaving = np.asarray(survivors.direction)
    expect_close(np.linalg.norm(leaving, axis=1), 1.0, "length of the survivors' "
                 "directions", atol=1e-9)
    arriving = flight.direction[row]
    mirror = arriving * np.array([1.0, -1.0, 1.0])               # the floor's normal is +y
    diffuse = kind == 0
    expect(np.all(leaving[diffuse, 1] > 0), "diffuse survivors: some leave into the floor")
    expect_chi_square(np.bincount(np.minimum((leaving[diffuse, 1] ** 2 * 10).astype(int), 9),
                                  minlength=10), None,
                      "cos^2(theta) of the diffuse survivors' directions (uniform under the "
                      "cosine law), in 10 bins")
    expect_close(leaving[kind == 1], mirror[kind == 1], "the specular survivors' directions "
                 "(the mirror direction)", atol=1e-9)
    glass = kind == 2
    reflected = leaving[glass, 1] > 0
    expect_close(leaving[glass][reflected], mirror[glass][reflected], "refracted survivors "
                 "that Fresnel's choice reflected: the mirror direction", atol=1e-9)
    sin_i = np.hypot(arriving[glass][~reflected, 0], arriving[glass][~reflected, 2])
    sin_t = np.hypot(leaving[glass][~reflected, 0], leaving[glass][~reflected, 2])
    expect_close(sin_t, sin_i / 1.5, "sin(theta_t) of the survivors refracted into glass "
                 "of index 1.5, sin(theta_i) / 1.5", atol=1e-9)
    f = fresnel(-arriving[glass, 1], 1.0 / 1.5)[0]             # each photon's F
    expect_within_sigma(reflected.sum(), f.sum(), np.sqrt(np.sum(f * (1 - f))),
                        "refracted survivors that the glass reflects, the sum of their "
                        "Fresnel F")
    origin = np.asarray(survivors.origin)
    step_off = origin - hits.position[row]
    expect_close(np.linalg.norm(step_off, axis=1), tracer.epsilon, "how far the survivors "
                 "start from the hit point [m]: the ray epsilon", rtol=1e-6)
    expect(np.all(np.sign(step_off[:, 1]) == np.sign(leaving[:, 1])), "survivors that start "
           "on the other side of the floor from the one they leave to")
    expected_path = np.where(kind == 0, step.INDIRECT,
                             np.where(flight.path[row] == step.INDIRECT, step.INDIRECT,
                                      step.CAUSTIC))
    expect_equal(np.asarray(survivors.path), expected_path, "the survivors' path types")


@grades("1B.5")
def check_the_survivors_draw_from_the_generator_passed_in(step):
    # The same generator seed, the same survivors, bit for bit
    one = survivors_of_a_mixed_floor(step, 3000, seed=31)[4]
    two = survivors_of_a_mixed_floor(step, 3000, seed=31)[4]
    for name in ("origin", "direction", "power", "path", "photon"):
        expect_equal(getattr(one, name), getattr(two, name), f"survivors.{name} of two "
                     "bounces with the same seed")


@grades("1B.5")
def check_shading_normals_keep_a_smooth_furnace_at_its_closed_form(step):
    # 1B with smooth normals: diffuse bounces are cosine-weighted about the shading
    # normal, kept above the facet, and carry Phi rho / P_d with no adjoint factor
    # (Veach, section 5.3). No photon may then leave the closed polyhedron, and every
    # stored photon carries exactly the emitted Phi / N (grey walls, white light:
    # P_d = rho, Phi rho / P_d = Phi), so the stored power is Phi times the number of
    # hits, whose mean is 1 / (1 - rho) and variance rho / (1 - rho)^2 per photon: within
    # 4 standard errors of Phi / (1 - rho). The stored normals are the shading ones.
    n = 40_000
    for rho in (0.5, 0.8):
        scene = smooth_low_poly_furnace(rho)
        tracer = RayTracer(scene, workers=1)
        expect(tracer.smooth.all(), "the check's furnace has smooth normals")
        power = scene.point_lights[0].power[0]
        records, stats = shoot(step, scene, n, seed=14)
        expect_equal([stats.escaped, stats.cut], [0, 0], f"photons escaped and cut in a "
                     f"closed smooth polyhedron of reflectance {rho}")
        expect_close(records.power, power / n, "the stored photons' power, Phi / N of every "
                     f"photon in a grey furnace of reflectance {rho} [W]", atol=0.0)
        sigma = power * np.sqrt(rho / n) / (1 - rho)
        expect_within_sigma(np.asarray(records.power).sum(axis=0), power / (1 - rho), sigma,
                            f"stored power in a smooth furnace of reflectance {rho}, "
                            "Phi / (1 - rho) [W]")
        # per bounce: Phi rho^b reach the b-th hit (within 4 binomial standard errors)
        for bounce in range(4):
            arrived = np.sum(np.asarray(records.bounces) == bounce)
            p = rho ** bounce
            expect_within_sigma(arrived, n * p, np.sqrt(n * p * (1 - p)),
                                f"photons that reach hit {bounce + 1} of {n}, N rho^{bounce}",
                                slack=1e-9)
        # the stored normal is the interpolated one: nearly radial, unlike the facets'
        radial = records.position / np.linalg.norm(records.position, axis=1, keepdims=True)
        hits = tracer.intersect(np.zeros((len(radial), 3)), radial)
        facet_cos = np.abs(np.einsum("ij,ij->i", hits.geometric_normal, radial))
        stored_cos = np.abs(np.einsum("ij,ij->i", records.normal, radial))
        expect(facet_cos.min() < np.cos(np.radians(10)), "the check's furnace has facets "
               "more than 10 degrees off the radial")
        expect(np.all(stored_cos > facet_cos - 1e-9) and stored_cos.mean() > facet_cos.mean(),
               "stored normals: not the shading (interpolated, nearly radial) ones")


# 1B.6 trace_photons: the bounce loop

@grades("1B.6")
def check_stored_power_in_a_closed_white_box(step):
    n = 40_000
    for rho in (0.3, 0.5, 0.8):
        scene = closed_box(rho)
        power = scene.point_lights[0].power[0]                  # 4 pi W per channel
        records, stats = shoot(step, scene, n, seed=11)
        mean = power / (1 - rho)
        sigma = power * np.sqrt(rho / n) / (1 - rho)
        expect_within_sigma(np.asarray(records.power).sum(axis=0), mean, sigma,
                            f"stored power in a closed white box of reflectance {rho}, "
                            "Phi / (1 - rho) [W]")
        expect_equal([stats.escaped, stats.cut], [0, 0], f"photons escaped and cut in a "
                     f"closed box of reflectance {rho}")


@grades("1B.6")
def check_bounce_cap_reports_the_power_it_cuts(step):
    n = 40_000
    rho = 0.8
    cap = 3
    scene = closed_box(rho)
    power = scene.point_lights[0].power[0]
    records, stats = shoot(step, scene, n, seed=12, max_bounces=cap)
    expect_equal(int(np.max(records.bounces)), cap - 1, "the most bounces before a stored "
                 "hit, with a cap of 3")
    # stored: Phi (1 + rho + rho^2); cut: the photons alive after 3 hits, Phi rho^3
    p = rho**cap
    expect_within_sigma(stats.cut / n, p, np.sqrt(p * (1 - p) / n),
                        "share of photons the cap of 3 bounces cut, rho^3")
    expect_close(stats.cut_power, stats.cut * power / n, "power the cap cut [W], the cut "
                 "photons' power", rtol=1e-5, atol=1e-8)
    # hits per photon: K = min(geometric, cap), P(K = k) = rho^(k-1) (1 - rho) for k < cap
    k = np.arange(1, cap + 1)
    p_k = np.append(rho ** (k[:-1] - 1) * (1 - rho), rho ** (cap - 1))
    mean_k = np.sum(k * p_k)
    var_k = np.sum(k**2 * p_k) - np.sum(k * p_k) ** 2
    expect_close(mean_k, (1 - rho**cap) / (1 - rho), "the check's mean number of hits "
                 "under a cap of 3, (1 - rho^3) / (1 - rho)", rtol=1e-6, atol=1e-12)
    sigma = power / n * np.sqrt(n * var_k)
    expect_within_sigma(np.asarray(records.power).sum(axis=0), power * mean_k, sigma,
                        "stored power with a cap of 3 bounces, Phi (1 + rho + rho^2) [W]")


@grades("1B.6")
def check_every_first_hit_is_stored_before_the_roulette(step):
    # One bounce on the mixed floor: every photon hits it and is stored, whatever the
    # roulette then makes of it, and the outcomes add up to the photons
    n = 50_000
    records, stats = first_hits_on_a_mixed_floor(step, n)
    observed = [stats.diffuse, stats.specular, stats.refracted, stats.absorbed]
    expect_equal(sum(observed), n, "outcomes counted of 50,000 first hits")
    expect_equal(len(records.position), n, "photons stored at 50,000 first hits on a "
                 "surface with a diffuse part")
    expect(np.all(np.asarray(records.bounces) == 0), "bounces before a first hit: "
           f"{np.asarray(records.bounces).max()} at the most, where 0 was expected")


@grades("1B.6")
def check_stored_photons_carry_what_the_map_needs(step):
    scene = closed_box(0.5)
    records, _ = shoot(step, scene, 5_000, seed=13)
    n = len(records.position)
    for name in ("position", "direction", "power", "normal"):
        expect_shape(getattr(records, name), (n, 3), f"records.{name} of {n} photons")
    # on the walls of the cube [-1, 1]^3
    expect_close(np.abs(np.asarray(records.position)).max(axis=1), 1.0,
                 "stored photons' distance from the cube's centre (max norm): on its walls",
                 rtol=1e-5, atol=1e-6)
    # the stored normal faces the side the photon came from
    cos = np.einsum("ij,ij->i", records.direction, records.normal)
    expect(np.all(cos < 0), f"stored photons: {np.sum(cos >= 0)} of {n} have a normal on "
           "the side they did not come from")
    # the first hit is direct, later ones indirect
    first = np.asarray(records.bounces) == 0
    expect_equal(np.unique(np.asarray(records.path)[first]), [step.DIRECT],
                 "path types of first hits (DIRECT)")
    expect_equal(np.unique(np.asarray(records.path)[~first]), [step.INDIRECT],
                 "path types of later hits in a diffuse box (INDIRECT)")


@grades("1B.6")
def check_same_photons_and_generator_give_the_same_records(step):
    # Every draw comes from the generator passed in: the same seed, the same records,
    # bit for bit (the renderer's chunks rely on it, tests/test_passes.py).
    scene = closed_box(0.5)
    one, _ = shoot(step, scene, 3000, seed=5)
    two, _ = shoot(step, scene, 3000, seed=5)
    for name in ("position", "direction", "power", "normal", "bounces", "path"):
        expect_equal(getattr(one, name), getattr(two, name), f"records.{name} of two "
                     "passes with the same seed")
