"""Scattering, step 1B: the checks of photonmap/checks/scatter.py, each on the one function
it grades (Russian roulette's probabilities and outcomes, the survivors' power and
directions, glass by Snell and Fresnel, and the photon pass, which keeps the expected
power in a closed box, reports what the bounce cap cuts and stores a photon at every
diffuse hit), and the pass's bookkeeping, handed out written."""

import numpy as np
import pytest

from photonmap import scatter
from photonmap.checks.grading import check_id, checks_of
from photonmap.emit import Photons
from photonmap.store import PhotonRecords

pytestmark = pytest.mark.step_1B     # the lecture's step 1B (pytest -m step_1B)


@pytest.mark.parametrize("check", checks_of("scatter"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check scatter FILE`` runs the same checks on the same hybrids."""
    submission("scatter").run(check)


def test_the_pass_log_puts_each_photons_records_together_in_the_order_it_made_them():
    # Two bounces of photons 0-3: photon 2 and 0 at the first, photon 0, 3 and 2 at the
    # second; the records come out photon by photon, each photon's bounces in order
    def bounce(photons, number):
        n = len(photons)
        position = np.column_stack([photons, np.full(n, number), np.zeros(n)]).astype(float)
        return PhotonRecords(position, np.zeros((n, 3)), np.ones((n, 3)), np.zeros((n, 3)),
                             np.full(n, number, np.uint8), np.zeros(n, np.uint8))

    log = scatter.PassLog()
    for number, photons in enumerate(([2, 0], [0, 3, 2])):
        log.add(bounce(np.array(photons), number), np.array(photons, dtype=np.int64))
        log.count(np.array([scatter.DIFFUSE, scatter.ESCAPED, scatter.ABSORBED][:len(photons)]),
                  np.full((len(photons), 3), 0.5), number)
    records = log.records()
    assert records.position[:, :2].tolist() == [[0, 0], [0, 1], [2, 0], [2, 1], [3, 1]]
    assert records.bounces.tolist() == [0, 1, 0, 1, 1]
    flight = scatter.Flight(np.zeros((1, 3)), np.zeros((1, 3)), np.full((1, 3), 0.25),
                            np.zeros(1, np.uint8), np.zeros(1, np.int64))
    stats = log.stats(Photons(np.zeros((4, 3)), np.zeros((4, 3)), np.ones((4, 3))), flight, 2)
    assert (stats.emitted, stats.stored, stats.cut) == (4, 5, 1)
    assert (stats.diffuse, stats.escaped, stats.absorbed) == (2, 2, 1)
    assert stats.escaped_power.tolist() == [1.0, 1.0, 1.0]
    assert stats.cut_power.tolist() == [0.25, 0.25, 0.25]
