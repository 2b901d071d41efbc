"""Sensor realism for the simulated camera: what a real RGB-D camera and segmenter get wrong.

The TinyRenderer's depth is exact and its segmentation perfect; a model
trained only on that meets its first real cloud with flying pixels, holes
and ragged masks.  :func:`corrupt` spoils a clean metric depth image and
label image the way a structured-light or time-of-flight camera and an
instance segmenter do, and the simulator's camera then cleans the result
with the same function ``neurosym scene from-rgbd`` uses
(:func:`neurosym.sensors.cleaning.clean_segments`).  Everything is drawn from
the caller's generator in a fixed order, so a noisy episode is as
reproducible as a clean one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorNoise:
    """How much of each error to add; ``SensorNoise()`` is a Kinect-like camera.

    - Depth noise: Gaussian along the optical axis with standard deviation
      ``sigma_base + sigma_quadratic * (z - sigma_offset)**2`` metres (the
      Kinect model of Nguyen et al. 2012: 1.5 mm at 0.8 m, 4 mm at 1.6 m).
    - Dropped pixels: a ``dropout`` share anywhere, and an ``edge_dropout``
      share of the pixels next to a depth discontinuity (a neighbour more
      than ``edge_jump`` metres nearer or farther, or without a return),
      where real sensors lose most returns.
    - Mask edges: a pixel on a mask boundary takes the label of a random
      4-neighbour with probability ``mask_edge``: masks are eroded by, or
      bleed into their neighbours by, about a pixel.
    - Spurious blobs: on average ``spurious_rate`` discs per image, radius
      in ``spurious_radius`` pixels, are claimed by a random visible segment
      (a segmenter's stray patch).  Such a patch has fewer points than the
      cleaning's neighbourhood, so cleaning removes it where it lies away
      from the segment it was given to.
    """

    sigma_base: float = 0.0012
    sigma_quadratic: float = 0.0019
    sigma_offset: float = 0.4
    dropout: float = 0.02
    edge_jump: float = 0.03
    edge_dropout: float = 0.5
    mask_edge: float = 0.25
    spurious_rate: float = 2.0
    spurious_radius: tuple[int, int] = (1, 2)

    def sigma(self, z: np.ndarray) -> np.ndarray:
        """Depth noise standard deviation (metres) at depth ``z``."""
        return self.sigma_base + self.sigma_quadratic * (z - self.sigma_offset) ** 2


def _neighbours(image: np.ndarray) -> np.ndarray:
    """(4, H, W): each pixel's up, down, left and right neighbour (edges repeat themselves)."""
    padded = np.pad(image, 1, mode="edge")
    return np.stack(
        [padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]], axis=0
    )


def discontinuities(depth: np.ndarray, jump: float) -> np.ndarray:
    """(H, W) bool: a 4-neighbour differs by more than ``jump`` metres or only one has a return."""
    near = _neighbours(depth)
    has, near_has = depth > 0, near > 0
    step = (np.abs(near - depth) > jump) & has & near_has
    return np.any(step | (has != near_has), axis=0)


def corrupt(
    depth: np.ndarray, label: np.ndarray, noise: SensorNoise, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Noisy copies of a metric depth image (0 = no return) and a label image (-1 = none)."""
    z = np.asarray(depth, np.float64).copy()
    lab = np.asarray(label, np.int64).copy()
    has = z > 0
    edges = discontinuities(z, noise.edge_jump)
    z[has] += rng.normal(0.0, 1.0, int(has.sum())) * noise.sigma(z[has])
    z[z < 0] = 0.0
    z[rng.random(z.shape) < noise.dropout] = 0.0
    z[edges & (rng.random(z.shape) < noise.edge_dropout)] = 0.0
    side = _neighbours(lab)
    pick = rng.integers(0, 4, size=lab.shape)
    other = np.take_along_axis(side, pick[None], axis=0)[0]
    bleed = (other != lab) & (rng.random(lab.shape) < noise.mask_edge)
    lab[bleed] = other[bleed]
    present = np.unique(lab[lab >= 0])
    rows, cols = np.nonzero(z > 0)
    count = int(rng.poisson(noise.spurious_rate))
    if not len(present) or not len(rows):
        return z, lab
    grid_r, grid_c = np.indices(lab.shape)
    for _ in range(count):
        k = int(rng.integers(len(rows)))
        radius = int(rng.integers(noise.spurious_radius[0], noise.spurious_radius[1] + 1))
        disc = (grid_r - rows[k]) ** 2 + (grid_c - cols[k]) ** 2 <= radius**2
        lab[disc] = present[int(rng.integers(len(present)))]
    return z, lab
