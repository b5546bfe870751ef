"""The photon pass's bookkeeping, beyond 1B's physics and handed out written.

What happens at a hit (the outcome codes of the roulette), where the photons' power went
(:class:`ScatterStats`), the pass's log of cached records, put in photon order at the end
(:class:`PassLog`), and the survivors of a bounce grouped by their outcome
(:func:`group_survivors`). :mod:`photonmap.scatter`, step 1B, uses them and names them.
"""

from dataclasses import dataclass

import numpy as np

from .scene.texture import diffuse_reflectance
from .store import PhotonRecords
from .support.sampling import take

DIFFUSE, SPECULAR, REFRACTED, GLOSSY, ABSORBED, ESCAPED = range(6)   # what happens at a hit


@dataclass(frozen=True)
class ScatterStats:
    """Where the photons' power went.

    Attributes
    ----------
    emitted, stored : int, photons emitted and records stored
    emitted_power : (3,) float64 [W]
    diffuse, specular, refracted, absorbed : int, outcomes of Russian roulette
    first_specular : int, photons reflected (by a mirror or a glossy lobe) or refracted at
        their first hit (the start of every L S+ D path)
    escaped, cut : int, photons that left the scene, and that the bounce cap ended
    escaped_power, cut_power : (3,) float64 [W], the power they took away
    max_bounces, glossy : int, the bounce cap, and the glossy outcomes (beyond the lecture)
    """

    emitted: int
    emitted_power: np.ndarray
    stored: int
    diffuse: int
    specular: int
    refracted: int
    absorbed: int
    first_specular: int
    escaped: int
    escaped_power: np.ndarray
    cut: int
    cut_power: np.ndarray
    max_bounces: int
    glossy: int = 0

    @staticmethod
    def total(parts, max_bounces):
        """The stats of several passes (chunks) together."""
        names = [f for f in ScatterStats.__dataclass_fields__ if f != "max_bounces"]
        zero = {f: (np.zeros(3) if f.endswith("power") else 0) for f in names}
        return ScatterStats(**{f: sum((getattr(p, f) for p in parts), zero[f])
                               for f in names}, max_bounces=max_bounces)


class PassLog:
    """What a photon pass keeps as it goes: bookkeeping, handed out written.

    Each bounce's cached records are kept with their photons' numbers and put in order
    once, at the end: each photon's records together, in the order it made them. The
    outcomes of the roulette are counted, with the power that escaped.
    """

    def __init__(self):
        self.parts = []            # PhotonRecords cached at each bounce
        self.photons = []          # (s,) int64, their photons' rows in the emitted photons
        self.tally = np.zeros(6, dtype=np.int64)     # photons per outcome: DIFFUSE ... ESCAPED
        self.escaped_power = np.zeros(3)
        self.first_specular = 0

    def add(self, records, photon):
        """One bounce's cached ``records``, of the photons ``photon`` (s,) int64."""
        self.parts.append(records)
        self.photons.append(photon)

    def count(self, outcome, power, bounce):
        """One bounce's ``outcome`` (n,) (ESCAPED where nothing was hit) of photons of
        ``power`` (n, 3)."""
        counts = np.bincount(outcome, minlength=6)
        self.tally += counts
        self.escaped_power += take(power, np.flatnonzero(outcome == ESCAPED)).sum(axis=0)
        if bounce == 0:
            self.first_specular = int(counts[SPECULAR] + counts[REFRACTED] + counts[GLOSSY])

    def records(self):
        """PhotonRecords of the cached photons, sorted by photon, then by bounce."""
        if not self.parts:
            return PhotonRecords.concatenate([])
        order = np.argsort(np.concatenate(self.photons), kind="stable")
        return PhotonRecords.concatenate(self.parts, order)

    def stats(self, photons, flight, max_bounces):
        """The pass's ScatterStats: ``photons`` emitted, ``flight`` those the cap ended."""
        return ScatterStats(
            emitted=len(photons), emitted_power=photons.power.sum(axis=0),
            stored=sum(len(part) for part in self.parts),
            diffuse=int(self.tally[DIFFUSE]), specular=int(self.tally[SPECULAR]),
            refracted=int(self.tally[REFRACTED]), absorbed=int(self.tally[ABSORBED]),
            first_specular=self.first_specular, escaped=int(self.tally[ESCAPED]),
            escaped_power=self.escaped_power, cut=len(flight),
            cut_power=flight.power.sum(axis=0), max_bounces=max_bounces,
            glossy=int(self.tally[GLOSSY]))


@dataclass(frozen=True)
class Survivors:
    """The photons the roulette kept, grouped by outcome (:func:`group_survivors`).

    Attributes
    ----------
    order : (m,) int64, their rows in the bounce's arrays: the diffuse ones, then the
        specular, the refracted and the glossy
    lobes : dict, {DIFFUSE: slice, SPECULAR: slice, REFRACTED: slice, GLOSSY: slice} of
        ``order``
    material : (m,) int64, the material each one hit
    probability : (m,) float64, P_x of its outcome
    reflectance : (m, 3) float64, rho_x of its outcome
    """

    order: np.ndarray
    lobes: dict
    material: np.ndarray
    probability: np.ndarray
    reflectance: np.ndarray


def group_survivors(scene, hits, material, outcome, probabilities):
    """The survivors of one bounce's roulette, grouped by outcome, with the P_x and rho_x
    of each one's outcome: bookkeeping, handed out written.

    ``hits`` (support.trace.Hits), ``material`` (n,) int64 and ``outcome`` (n,) are the
    bounce's, ``probabilities`` its (p_d, p_s, p_t) or, with glossy lobes, (p_d, p_s, p_t,
    p_g), (n,) each; rho_d is the texture's where a diffuse survivor landed on one.
    Returns :class:`Survivors`.
    """
    if len(probabilities) == GLOSSY:            # no glossy lobe: no GLOSSY outcome either
        probabilities = tuple(probabilities) + (np.zeros(len(outcome)),)
    counts = np.bincount(outcome, minlength=6)
    order = np.argsort(outcome, kind="stable")[:counts[:ABSORBED].sum()]
    d = counts[DIFFUSE]
    s = d + counts[SPECULAR]
    t = s + counts[REFRACTED]
    lobes = {DIFFUSE: slice(0, d), SPECULAR: slice(d, s), REFRACTED: slice(s, t),
             GLOSSY: slice(t, len(order))}
    tables = {SPECULAR: scene.specular, REFRACTED: scene.transmission, GLOSSY: scene.glossy}
    material = np.take(material, order)
    probability = np.concatenate([np.take(probabilities[lobe], order[lobes[lobe]])
                                  for lobe in lobes])
    reflectance = [diffuse_reflectance(scene, hits, material[lobes[DIFFUSE]],
                                       rows=order[lobes[DIFFUSE]])]
    reflectance += [take(tables[lobe], material[lobes[lobe]]) for lobe in tables]
    return Survivors(order, lobes, material, probability, np.concatenate(reflectance))
