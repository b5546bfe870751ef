"""A time budget for Jensen's render: how much of the scene's work fits in S seconds.

``render SCENE --seconds S`` scales the work of the scene's ``[render]`` defaults by one
factor f: the photons of the global map and of the caustic map, and the samples per
pixel (``spp``, and with them the samples that look the maps up, ``gather_spp``, in the
same ratio as far as whole numbers allow). Gather rays, k and the image size stay as
they are. So the balance of the defaults, which were chosen by measuring each term's
error against its cost, is kept at every budget.

f comes from a short calibration on the workers the render then runs on: once they have
started (a first small render, not timed), the scene is rendered twice with its defaults
on a smaller image and with fewer photons, at the fractions q_1 and q_2 of its pixels
and of its photons (``CALIBRATION``), and the line

    seconds = T_0 + W q

is drawn through the two: T_0 is what any render costs (the ray tracer, handing the maps
to the workers), W what the defaults' work costs on top. Every count in a render at
scale f is f times the defaults' (but for rounding), so it takes T_0 + W f, and the
budget left after the calibration buys ``f = (S - elapsed - T_0) / W``.

The same seed still gives the same image for the same settings, and the plan says which
settings the budget chose; but which settings a budget buys depends on the machine and
its load. ``benchmarks/time_budget.py`` measures how close to S the runs end.
"""

import math
import time
from dataclasses import dataclass, replace

from ..plan import make_plan
from ..render import render
from ..settings import RenderSettings

CALIBRATION = (1 / 64, 1 / 8)      # the fractions of pixels and photons rendered first
SMALLEST_SCALE = 1 / 64           # no render below this much of the defaults


@dataclass(frozen=True)
class Calibration:
    """The line ``seconds = fixed + work * q`` through two calibration renders.

    Attributes
    ----------
    fractions : (q_1, q_2), the fractions of the defaults' pixels and photons rendered
    seconds : (t_1, t_2), their wall seconds
    """

    fractions: tuple
    seconds: tuple

    @property
    def work(self):
        """W: the seconds of the defaults' work, less the fixed cost (at least 0)."""
        q1, q2 = self.fractions
        t1, t2 = self.seconds
        return max((t2 - t1) / (q2 - q1), 0.0)

    @property
    def fixed(self):
        """T_0: the seconds any render costs (at least 0)."""
        return max(self.seconds[0] - self.work * self.fractions[0], 0.0)

    def scale_for(self, seconds):
        """The largest f that renders in ``seconds``, at least SMALLEST_SCALE."""
        if self.work <= 0.0:
            return 1.0
        return max((seconds - self.fixed) / self.work, SMALLEST_SCALE)


def scaled(settings, scale):
    """``settings`` with photons, caustic photons and samples per pixel times ``scale``.

    Parameters
    ----------
    settings : RenderSettings, resolved (no None left)
    scale : float > 0

    Returns
    -------
    RenderSettings; spp at least 1, gather_spp at least 1 and at most spp
    """
    spp = max(1, round(settings.spp * scale))
    gather_spp = min(spp, max(1, round(settings.gather_spp * spp / settings.spp)))
    return replace(settings, photons=round(settings.photons * scale),
                   caustic_photons=round(settings.caustic_photons * scale), spp=spp,
                   gather_spp=gather_spp)


def smaller(settings, fraction):
    """``settings`` for a calibration: ``fraction`` of the pixels and of the photons."""
    side = math.sqrt(fraction)
    return replace(settings, width=max(1, round(settings.width * side)),
                   height=max(1, round(settings.height * side)),
                   photons=round(settings.photons * fraction),
                   caustic_photons=round(settings.caustic_photons * fraction))


def calibrate(scene, settings, *, workers):
    """Render ``scene`` at the CALIBRATION fractions of ``settings`` and time it.

    Returns
    -------
    Calibration; its fractions are the pixel fractions the image sizes gave
    """
    render(scene, smaller(settings, CALIBRATION[0]), workers=workers)    # starts the
    # workers and their ray tracers
    fractions = []
    seconds = []
    for fraction in CALIBRATION:
        small = smaller(settings, fraction)
        start = time.perf_counter()
        render(scene, small, workers=workers)
        seconds.append(time.perf_counter() - start)
        fractions.append(small.width * small.height / (settings.width * settings.height))
    return Calibration(tuple(fractions), tuple(seconds))


def render_in_seconds(scene, settings, seconds, *, workers, progress=False):
    """Render ``scene`` with the work of ``settings`` scaled to end after ``seconds``.

    Parameters
    ----------
    scene : Scene
    settings : RenderSettings, the work at scale 1 (the scene's defaults and any options)
    seconds : float > 0, the budget, counted from this call (calibration included)
    workers : open workers (support.parallel.open_workers), used by every render here
    progress : bool, progress bars on the final render

    Returns
    -------
    render.RenderResult, whose plan opens with the budget's line
    """
    start = time.perf_counter()
    settings = (settings or RenderSettings.for_scene(scene)).resolved(scene)
    calibration = calibrate(scene, settings, workers=workers)
    left = seconds - (time.perf_counter() - start)
    scale = calibration.scale_for(left)
    final = scaled(settings, scale)
    result = render(scene, final, progress=progress, workers=workers)
    q1, q2 = calibration.fractions
    t1, t2 = calibration.seconds
    predicted = seconds - left + calibration.fixed + calibration.work * scale
    caustic = (f", {final.caustic_photons:,} caustic photons"
               if make_plan(scene, final).caustic_map else "")
    line = (f"time budget {seconds:g} s: calibrated on {q1:.3f} and {q2:.3f} of the pixels "
            f"and photons ({t1:.2f} s and {t2:.2f} s: seconds ~ {calibration.fixed:.2f} + "
            f"{calibration.work:.2f} q), the work of the settings x {scale:.3g}: "
            f"{final.photons:,} photons{caustic}, {final.spp} spp ({final.gather_spp} "
            f"looking up the maps); predicted to end after {predicted:.1f} s")
    return replace(result, plan=[line] + result.plan)
