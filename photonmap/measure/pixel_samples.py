"""The path tracer's samples: randomised quasi-Monte Carlo, still unbiased.

A path's first random numbers decide the most: where in the pixel its eye ray goes (2
numbers) and the directions of its first two diffuse bounces (2 each). Drawn independently,
the samples of one pixel clump and leave gaps in those 6 dimensions. Here they come from
Sobol's low-discrepancy sequence instead, shifted at random for each pixel (a
Cranley-Patterson rotation): sample s of pixel p takes

    u = frac(q_j + shift_p),    q_j = point j of the 6-dimensional Sobol sequence

with ``shift_p`` uniform on [0, 1)^6. Whatever q_j is, u is uniform on [0, 1)^6, so each
path is a sample of exactly the same distribution as before and the estimate stays
unbiased; but the q_j of one pixel spread evenly through the cube, so its samples do not
clump. (Every other random number of the path, the light samples, the roulette and the
later bounces, is drawn independently as before.)

What this gains (the per-sample noise, relative MSE times spp, against independent
samples, and the number of replicates) is measured on ``docs/validation.md``. A
replicate's points spread the more evenly the more of them it has, so fewer replicates
give the lower error; four still give every pixel an error estimate (below).

The cost of this is that a pixel's samples are no longer independent, so its sample
variance s^2 / spp would overstate the error of its mean. The error is measured with
replicates instead: REPLICATES independent shifts per pixel, interleaved, so that sample
s belongs to replicate ``r = s mod R`` and takes Sobol point ``j = s div R``. The
replicates' means m_r (of n_r samples each, N in all) are independent and unbiased, and
the variance of the pixel's mean m is estimated as

    var(m) ~ sum_r n_r (m_r - m)^2 / ((R' - 1) N)        (R' replicates with samples)

which, with one sample per replicate (spp <= R), is the usual s^2 / spp. It has R - 1 = 3
degrees of freedom: over a block of pixels it is as good as any, but one pixel's
``(x - exact) / SE`` follows Student's t with 3 degrees of freedom, whose tails are wide
(|t| > 3 for 5.8% of pixels, > 5.84 for 0.9%). The first s samples of a long run are
still exactly a run of s samples.
"""

import numpy as np

SAMPLE_DIMENSIONS = 6      # the pixel jitter (2), the first and second diffuse bounce (2, 2)
REPLICATES = 4             # independent shifts per pixel; sample s is in replicate s % 4


def replicate_of(sample):
    """(replicate r, Sobol index j) of sample ``sample`` (0, 1, ...) of a pixel."""
    return sample % REPLICATES, sample // REPLICATES


def sobol_point(index):
    """Point ``index`` (0, 1, ...) of the unscrambled Sobol sequence, (SAMPLE_DIMENSIONS,)."""
    from scipy.stats import qmc         # here: importing scipy.stats takes a second

    engine = qmc.Sobol(SAMPLE_DIMENSIONS, scramble=False)
    if index:
        engine.fast_forward(index)
    return engine.random(1)[0]


def sobol_point_2d(index):
    """Point ``index`` of the first two dimensions of the unscrambled Sobol sequence, (2,),
    exactly as :func:`sobol_point` (scipy's) gives them, without importing scipy.stats
    (1.3 s in each new process). The first dimension's direction numbers are 1/2, 1/4,
    1/8, ... (van der Corput's sequence), the second's m_k / 2^k with m_1 = 1 and
    m_k = 2 m_(k-1) XOR m_(k-1) (the polynomial x + 1); point i is the XOR of the
    direction numbers of the bits of its Gray code i XOR (i >> 1), as scipy orders them.
    """
    gray = index ^ (index >> 1)
    x = y = 0
    m = 1
    for bit in range(32):
        if gray >> bit & 1:
            x ^= 1 << (31 - bit)
            y ^= m << (31 - bit)
        m = (m << 1) ^ m
    return np.array([x, y]) / 2.0**32


def pixel_shifts(seed, pixels):
    """The random shifts of one replicate, (pixels, SAMPLE_DIMENSIONS) uniform on [0, 1),
    drawn from ``seed`` (an int or a numpy.random.SeedSequence)."""
    return np.random.default_rng(seed).random((pixels, SAMPLE_DIMENSIONS))


def rotated(point, shift):
    """The samples ``frac(point + shift)``: (SAMPLE_DIMENSIONS,) and (n, SAMPLE_DIMENSIONS).

    Both lie in [0, 1), so the sum is below 2 and frac is one subtraction (exact where
    it is made: the sum is in [1, 2)), several times cheaper than ``np.mod``.
    """
    samples = shift + point[None, :]
    samples -= samples >= 1.0
    return samples


class ReplicateSums:
    """Running sums of a pixel array's samples by replicate, for its mean and variance.

    Parameters
    ----------
    pixels : int, the pixels of the image (each sample is (pixels, 3))
    """

    def __init__(self, pixels):
        self.sums = np.zeros((REPLICATES, pixels, 3))
        self.counts = np.zeros(REPLICATES, dtype=np.int64)

    def add(self, sample, radiance):
        """Add sample number ``sample``'s (pixels, 3) radiance to its replicate."""
        replicate, _ = replicate_of(sample)
        self.sums[replicate] += radiance
        self.counts[replicate] += 1

    def mean(self):
        """(pixels, 3) float64, each pixel's mean over all samples."""
        return self.sums.sum(axis=0) / max(int(self.counts.sum()), 1)

    def variance(self):
        """(pixels, 3) float64, the variance of each pixel's mean, from the spread of the
        replicates' means (zero with samples in fewer than two replicates)."""
        used = np.flatnonzero(self.counts)
        mean = self.mean()
        if len(used) < 2:
            return np.zeros_like(mean)
        spread = np.zeros_like(mean)
        for replicate in used:
            count = self.counts[replicate]
            spread += count * (self.sums[replicate] / count - mean) ** 2
        return spread / ((len(used) - 1) * self.counts.sum())
