"""Optics: Fresnel, Snell and total internal reflection against closed forms.

- Normal incidence: F = ((n - 1) / (n + 1))^2, 0.04 for n = 1.5 and 0.020059 for 1.33.
- From air into n = 1.5 at 45 degrees: F = 0.050240 and theta_t = asin(sin 45 / 1.5) =
  28.1255 degrees; from inside at 45 degrees: sin(theta_t) = 1.06 > 1, total internal
  reflection; from inside at 10 degrees: theta_t = 15.0981 degrees, F = 0.040083.
- eta = 1: no interface at all, F = 0 and no bending.
- Reciprocity: F is the same for the light going either way (theta_i in n_1 against
  theta_t in n_2).
- Radiance through a pair of interfaces (into glass and out again) takes 1/eta^2 and
  then eta^2: they cancel, so a slab seen at normal incidence passes (1 - F)^2.
The tolerances are those of the quoted digits (half a unit in the last place) or float64
rounding (1e-12).
"""

import numpy as np
import pytest


@pytest.fixture
def optics(impl):
    return impl("specular")


def incoming(theta_degrees):
    """Unit directions arriving at the plane z = 0 from above at angles theta to -z."""
    theta = np.radians(np.atleast_1d(theta_degrees))
    return np.stack([np.sin(theta), np.zeros_like(theta), -np.cos(theta)], axis=1)


def angle_to_minus_z(direction):
    return np.degrees(np.arccos(np.clip(-direction[:, 2], -1, 1)))


UP = np.array([[0.0, 0.0, 1.0]])


@pytest.mark.parametrize("n, expected", [(1.5, 0.04), (1.33, 0.0200593)])
def test_fresnel_at_normal_incidence(optics, n, expected):
    f = optics.fresnel_dielectric(np.array([1.0]), n)
    assert f[0] == pytest.approx(((n - 1) / (n + 1)) ** 2, abs=1e-12)
    assert f[0] == pytest.approx(expected, abs=5e-8)


def test_air_into_glass_at_45_degrees(optics):
    direction = incoming(45.0)
    f = optics.fresnel_dielectric(np.cos(np.radians([45.0])), 1.5)
    assert f[0] == pytest.approx(0.050240, abs=5e-7)
    refracted, total = optics.refract(direction, UP, 1.5)
    assert not total[0]
    assert angle_to_minus_z(refracted)[0] == pytest.approx(28.1255, abs=5e-5)
    assert np.linalg.norm(refracted[0]) == pytest.approx(1.0, abs=1e-12)


def test_total_internal_reflection_from_inside_at_45_degrees(optics):
    direction = incoming(45.0)
    f = optics.fresnel_dielectric(np.cos(np.radians([45.0])), 1 / 1.5)
    assert f[0] == 1.0
    refracted, total = optics.refract(direction, UP, 1 / 1.5)
    assert total[0]
    assert np.allclose(refracted, optics.reflect(direction, UP), atol=1e-12)


def test_glass_into_air_at_10_degrees(optics):
    direction = incoming(10.0)
    f = optics.fresnel_dielectric(np.cos(np.radians([10.0])), 1 / 1.5)
    assert f[0] == pytest.approx(0.040083, abs=5e-7)
    refracted, total = optics.refract(direction, UP, 1 / 1.5)
    assert not total[0]
    assert angle_to_minus_z(refracted)[0] == pytest.approx(15.0981, abs=5e-5)


def test_eta_one_is_no_interface(optics):
    rng = np.random.default_rng(3)
    theta = rng.uniform(0, 89.9, 1000)
    direction = incoming(theta)
    normal = np.repeat(UP, len(theta), axis=0)
    f = optics.fresnel_dielectric(np.cos(np.radians(theta)), 1.0)
    assert np.all(np.abs(f) < 1e-15)         # 0 but for float64 rounding of cos_t
    refracted, total = optics.refract(direction, normal, 1.0)
    assert not np.any(total)
    assert np.allclose(refracted, direction, atol=1e-12)


def test_snell_law_and_plane_of_incidence_for_random_rays(optics):
    # n_i sin(theta_i) = n_t sin(theta_t); the refracted ray lies in the plane of the
    # incident ray and the normal, on the far side of the surface.
    rng = np.random.default_rng(4)
    n = 2000
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction *= np.where(np.einsum("ij,ij->i", direction, normal) > 0, -1.0, 1.0)[:, None]
    eta = rng.uniform(0.5, 2.5, n)
    refracted, total = optics.refract(direction, normal, eta)
    cos_i = -np.einsum("ij,ij->i", direction, normal)
    cos_t = -np.einsum("ij,ij->i", refracted, normal)
    sin_i = np.sqrt(1 - cos_i**2)
    sin_t = np.sqrt(np.clip(1 - cos_t**2, 0, 1))
    ok = ~total
    assert np.allclose(sin_i[ok], eta[ok] * sin_t[ok], atol=1e-9)
    assert np.all(cos_t[ok] > 0)
    coplanar = np.einsum("ij,ij->i", np.cross(direction, normal), refracted)
    assert np.allclose(coplanar, 0.0, atol=1e-9)
    assert np.array_equal(total, sin_i / eta >= 1.0)


def test_fresnel_is_reciprocal(optics):
    theta_i = np.radians(np.linspace(0, 80, 50))
    n = 1.5
    theta_t = np.arcsin(np.sin(theta_i) / n)
    forward = optics.fresnel_dielectric(np.cos(theta_i), n)
    backward = optics.fresnel_dielectric(np.cos(theta_t), 1 / n)
    assert np.allclose(forward, backward, atol=1e-12)


def test_enter_or_leave_is_decided_by_the_geometric_normal(optics):
    # A shading normal tilted 5 degrees off the geometric one must not change whether
    # the ray enters (eta = ior) or leaves (eta = 1 / ior).
    tilt = np.radians(5)
    shading = np.array([[np.sin(tilt), 0.0, np.cos(tilt)]])
    geometric = UP
    down, up = incoming(30.0), -incoming(30.0)
    _, _, _, eta_down = optics.dielectric_interface(down, shading, geometric, np.array([1.5]))
    _, _, _, eta_up = optics.dielectric_interface(up, shading, geometric, np.array([1.5]))
    assert eta_down[0] == 1.5 and eta_up[0] == pytest.approx(1 / 1.5, abs=1e-15)


def test_radiance_weights_through_a_slab_cancel_the_eta_squares(optics):
    # In at theta, out at the same theta: w_t(in) * w_t(out) = (1 - F)^2, the 1/eta^2 of
    # entering and the eta^2 of leaving cancel. One interface alone scales by 1/eta^2.
    theta = np.array([0.0, 20.0, 45.0, 70.0])
    direction = incoming(theta)
    normal = np.repeat(UP, len(theta), axis=0)
    zero, one = np.zeros((len(theta), 3)), np.ones((len(theta), 3))
    ior = np.full(len(theta), 1.5)
    _, w_r, refracted, w_t, eta = optics.specular_branches(direction, normal, normal, zero,
                                                           one, ior)
    f = optics.fresnel_dielectric(np.cos(np.radians(theta)), 1.5)
    assert np.allclose(w_t[:, 0], (1 - f) / 1.5**2, atol=1e-12)
    assert np.allclose(w_r[:, 0], f, atol=1e-12)
    # leave through a parallel face: the same normal (outward is now -z, below)
    _, _, out, w_t_out, eta_out = optics.specular_branches(refracted, -normal, -normal,
                                                           zero, one, ior)
    assert np.allclose(w_t[:, 0] * w_t_out[:, 0], (1 - f) ** 2, atol=1e-12)
    assert np.allclose(out, direction, atol=1e-12)
    assert np.allclose(eta, 1.5, rtol=1e-15) and np.allclose(eta_out, 1 / 1.5, rtol=1e-15)
    assert optics.radiance_scale(1.5) == pytest.approx(1 / 2.25, abs=1e-15)


def test_mirror_direction_stays_above_a_smooth_surface(optics):
    # A grazing ray against a shading normal tilted towards it would reflect below the
    # geometric surface; the mirror direction keeps it above.
    tilt = np.radians(10)
    shading = np.array([[-np.sin(tilt), 0.0, np.cos(tilt)]])
    direction = incoming(88.0)
    reflected = optics.mirror_direction(direction, shading, UP)
    assert reflected[0, 2] > 0
    assert np.linalg.norm(reflected[0]) == pytest.approx(1.0, abs=1e-12)
    # and where nothing is grazing it is the plain mirror about the shading normal
    straight = optics.mirror_direction(incoming(30.0), UP, UP)
    assert np.allclose(straight, optics.reflect(incoming(30.0), UP), atol=1e-15)
