"""`GrinderParams`: the virtual grinder's parameters as a pytree, and its height field.

h(x, y) = h_rings + h_zones + h_noise + h_dust (nm), t(x, y) = dust transmission, over a surface of
clear radius R (mm) given at evaluation, so one set of parameters serves every asphere of
a lens (ring count and pools are per surface; the pattern scales with R). The components
and their formulas: `_rings` (circles, radial profile, spacing irregularity, angular
jitter), `_zones` (explicit zonal rings in normalised pupil radius), `_noise` (polishing
noise), `_dust` (dust blobs, fungus filaments, images).
Thesis: Joo 2016, Section 4, Fig. 4.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax.numpy as jnp
import jax.random as jr
from jaxtyping import Array, Float, PRNGKeyArray

from jaxbokeh.grinder._dust import dust
from jaxbokeh.grinder._field import AbstractHeightField, _cast, _coords, _jvp_slope, _leaf
from jaxbokeh.grinder._noise import value_noise
from jaxbokeh.grinder._rings import ring_height, ring_height_and_slope
from jaxbokeh.grinder._zones import zone_height, zone_height_and_slope

__all__ = ["GrinderParams", "PARAM_LIMITS", "ParamLimit"]


class ParamLimit(NamedTuple):
    """The values a config may give one `GrinderParams` keyword: low <= value <= high
    (low < value where `open_low`), in `unit`. kind: "int", "float", "floats" (a number or a
    list of numbers), "ints" (a list of integers), "image" (an image file, no range)."""

    low: float | None
    high: float | None
    kind: str
    unit: str = ""
    open_low: bool = False


# the limits of every `GrinderParams.__init__` keyword but `seed` and `key` (which a config
# gives as `grinder.seed`); tests/test_render_config.py checks that the two sets agree
PARAM_LIMITS: dict[str, ParamLimit] = {
    "rings": ParamLimit(1, 2000, "int"),  # GrinderParams takes 0 (no rings), configs not
    "ring_amplitude": ParamLimit(0.0, 1000.0, "float", "nm"),
    "ring_profile": ParamLimit(-100.0, 100.0, "floats"),
    "ring_width": ParamLimit(0.0, 100.0, "float", open_low=True),  # of the ring spacing
    "ring_spacing": ParamLimit(0.0, 10.0, "float", open_low=True),  # of R / rings
    "spacing_irregularity": ParamLimit(0.0, 10.0, "float"),
    "amplitude_irregularity": ParamLimit(0.0, 10.0, "float"),
    "jitter_amplitude": ParamLimit(0.0, 10.0, "float", "mm"),
    "jitter_harmonics": ParamLimit(1, 64, "ints"),  # cycles per turn
    "jitter_spectrum": ParamLimit(0.0, 1000.0, "floats"),
    "jitter_coherence": ParamLimit(0.0, 1.0, "float"),
    "zone_radii": ParamLimit(0.0, 2.0, "floats"),  # of the clear radius R
    "zone_amplitudes": ParamLimit(-1000.0, 1000.0, "floats", "nm"),
    "zone_widths": ParamLimit(0.0, 1.0, "floats"),  # Gaussian sigma, of R
    "noise_level": ParamLimit(0.0, 1000.0, "float", "nm"),
    "noise_cells": ParamLimit(1, 4096, "int"),
    "dust_density": ParamLimit(0.0, 10.0, "float", "1/mm^2"),
    "fungus_density": ParamLimit(0.0, 10.0, "float", "1/mm^2"),
    "dust_size": ParamLimit(0.0, 10.0, "float", "mm"),
    "dust_opacity": ParamLimit(0.0, 1.0, "float"),
    "dust_height": ParamLimit(0.0, 1000.0, "float", "nm"),
    "dust_max": ParamLimit(0, 1024, "int"),
    "filaments": ParamLimit(0, 64, "int"),
    "filament_segments": ParamLimit(1, 64, "int"),
    "dust_image": ParamLimit(None, None, "image"),
}


def _count(name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


class GrinderParams(AbstractHeightField):
    """Parameters of the virtual grinder (dynamic leaves unless marked static).

    The defaults (after the units in parentheses) are a clean molded asphere: rings of a
    few nm, wide enough to overlap into a smooth onion-ring ripple, sub-nm polishing noise,
    one or two dust specks per 25 mm element and no fungus (a defect to opt into with
    `fungus_density`). Worn or dirty glass is a choice of parameters, e.g. ring_amplitude
    20, ring_width 0.35, noise_level 2, dust_density 0.03, fungus_density 0.004.

    Rings (`_rings`):
      rings (static int, 80): number of grinding circles (the thesis draws 50 to 120);
        0: no rings at all (a static zero: nothing of the ring sum is computed, which a
        zero `ring_amplitude`, a traced number, cannot skip; a config's smallest, 1 ring
        of amplitude 0, costs one Gaussian per point).
      ring_amplitude (nm, 2): peak height A of a ring.
      ring_profile ((k,), (0.4, 0.6)): radial amplitude profile P(u) = sum_k p_k u^k,
        u = r / R (default: rings grow from 0.4 A at the centre to A at the rim).
      ring_width (0.8): Gaussian sigma of a ring, as a fraction of the mean spacing s R / N
        (neighbouring rings overlap: the irregular spacing and amplitudes make the rings).
      ring_spacing (1.0): s, the mean ring spacing in units of R / N (continuous, so the
        spacing is fittable with N static): r_i = R (1 - s (i + 1/2 + q delta_i) / N).
        s < 1 leaves the rim zone r > R (1 - s / 2N) without rings; s > 1 pushes the
        innermost rings through the centre: a ring of negative nominal radius is kept
        as the Gaussian of r it is, so only its tail shows and it fades out continuously.
      spacing_irregularity (0.6): q, ring radii are displaced by U(-1/2, 1/2) x q x spacing.
      amplitude_irregularity (0.3): relative RMS ring-to-ring amplitude scatter.
      jitter_amplitude (mm, 0.06): RMS radial swing of a ring.
      jitter_harmonics (static tuple of ints, (1, 2, 3, 5)): angular frequencies of the
        swing, cycles per turn (integers: the field is continuous across theta = +-pi).
      jitter_spectrum ((M,), (1, 0.5, 0.3, 0.15)): relative weight of each harmonic.
      jitter_coherence (0.8): ring-to-ring correlation of the swing, in [0, 1].
    Zones (`_zones`; telescope zonal errors, empty by default):
      zone_radii ((K,), ()): zone centres rho_k, fractions of the clear radius R.
      zone_amplitudes ((K,) nm, ()): zone heights a_k (signed).
      zone_widths ((K,), ()): Gaussian sigma w_k of each zone, a fraction of R; the zones
        add sum_k a_k exp(-(r / R - rho_k)^2 / (2 w_k^2)). The three have one length K
        (static: no zones cost nothing).
    Noise (`_noise`):
      noise_level (nm, 0.1): RMS of the polishing noise lattice. Its curvature, not its
        height, shows in bokeh: at 0.3 nm it mottles a rendered texture (pixel std of
        ground / plain 0.13 on the Canon RF 50) three times more than the 2 nm rings do
        (0.04); at 0.1 nm the rings stay the visible pattern, as in photographs.
      noise_cells (static int, 256): lattice cells across the diameter 2R.
    Dust (`_dust`):
      dust_density (1/mm^2, 0.003), fungus_density (1/mm^2, 0): expected particles and
        filaments per unit area (capped by the static pools dust_max = 64, filaments = 4;
        0.003 puts 1.4 specks on a surface of clear radius 12 mm).
      dust_size (mm, 0.1): blob semi-axis (filaments: width 0.2x, segments ~3x this).
      dust_opacity (0.85): peak opacity of a particle, in [0, 1].
      dust_height (nm, 30): height bump of fully covered dust.
      filament_segments (static int, 6).
      dust_image (None or (rows, cols) array): an extra transmission image in [0, 1]
        (1 = clear) over [-R, R]^2, row 0 at y = +R (files: `jaxbokeh.io.load_dust_image`).
    key: the fixed PRNG key of every random draw (from `seed`, default 0): a non-float
    leaf, untouched by `eqx.filter_grad`.

    `evaluate(x, y, radius) -> (h nm, t)`; zero ring_amplitude, noise_level and
    dust_density/fungus_density (and no image) give h = 0, t = 1 exactly.
    """

    ring_amplitude: Float[Array, ""]
    ring_profile: Float[Array, " k"]
    ring_width: Float[Array, ""]
    ring_spacing: Float[Array, ""]
    spacing_irregularity: Float[Array, ""]
    amplitude_irregularity: Float[Array, ""]
    jitter_amplitude: Float[Array, ""]
    jitter_spectrum: Float[Array, " harmonics"]
    jitter_coherence: Float[Array, ""]
    zone_radii: Float[Array, " zones"]
    zone_amplitudes: Float[Array, " zones"]
    zone_widths: Float[Array, " zones"]
    noise_level: Float[Array, ""]
    dust_density: Float[Array, ""]
    fungus_density: Float[Array, ""]
    dust_size: Float[Array, ""]
    dust_opacity: Float[Array, ""]
    dust_height: Float[Array, ""]
    key: PRNGKeyArray
    dust_image: Float[Array, "rows cols"] | None
    rings: int = eqx.field(static=True)
    jitter_harmonics: tuple[int, ...] = eqx.field(static=True)
    noise_cells: int = eqx.field(static=True)
    dust_max: int = eqx.field(static=True)
    filaments: int = eqx.field(static=True)
    filament_segments: int = eqx.field(static=True)

    def __init__(
        self,
        *,
        rings: int = 80,
        ring_amplitude=2.0,
        ring_profile=(0.4, 0.6),
        ring_width=0.8,
        ring_spacing=1.0,
        spacing_irregularity=0.6,
        amplitude_irregularity=0.3,
        jitter_amplitude=0.06,
        jitter_harmonics: tuple[int, ...] = (1, 2, 3, 5),
        jitter_spectrum=(1.0, 0.5, 0.3, 0.15),
        jitter_coherence=0.8,
        zone_radii=(),
        zone_amplitudes=(),
        zone_widths=(),
        noise_level=0.1,
        noise_cells: int = 256,
        dust_density=0.003,
        fungus_density=0.0,
        dust_size=0.1,
        dust_opacity=0.85,
        dust_height=30.0,
        dust_max: int = 64,
        filaments: int = 4,
        filament_segments: int = 6,
        dust_image=None,
        seed: int = 0,
        key=None,
    ):
        self.rings = _count("rings", rings, 0)
        harmonics = tuple(jitter_harmonics)
        for m in harmonics:
            _count("jitter_harmonics[...]", m, 1)
        self.jitter_harmonics = harmonics
        self.noise_cells = _count("noise_cells", noise_cells, 1)
        self.dust_max = _count("dust_max", dust_max, 0)
        self.filaments = _count("filaments", filaments, 0)
        self.filament_segments = _count("filament_segments", filament_segments, 1)
        self.ring_amplitude = _leaf(ring_amplitude)
        self.ring_profile = jnp.atleast_1d(_leaf(ring_profile))
        if self.ring_profile.ndim != 1:
            raise ValueError(f"ring_profile must be a vector, got shape {self.ring_profile.shape}")
        self.ring_width = _leaf(ring_width)
        self.ring_spacing = _leaf(ring_spacing)
        self.spacing_irregularity = _leaf(spacing_irregularity)
        self.amplitude_irregularity = _leaf(amplitude_irregularity)
        self.jitter_amplitude = _leaf(jitter_amplitude)
        self.jitter_spectrum = jnp.atleast_1d(_leaf(jitter_spectrum))
        if self.jitter_spectrum.shape != (len(harmonics),):
            raise ValueError(
                f"jitter_spectrum must have one weight per harmonic {harmonics}, "
                f"got shape {self.jitter_spectrum.shape}"
            )
        self.jitter_coherence = _leaf(jitter_coherence)
        zones = [jnp.atleast_1d(_leaf(v)) for v in (zone_radii, zone_amplitudes, zone_widths)]
        if any(z.ndim != 1 for z in zones) or len({z.shape for z in zones}) != 1:
            raise ValueError(
                "zone_radii, zone_amplitudes and zone_widths must be vectors of one length, "
                f"got shapes {[z.shape for z in zones]}"
            )
        self.zone_radii, self.zone_amplitudes, self.zone_widths = zones
        self.noise_level = _leaf(noise_level)
        self.dust_density = _leaf(dust_density)
        self.fungus_density = _leaf(fungus_density)
        self.dust_size = _leaf(dust_size)
        self.dust_opacity = _leaf(dust_opacity)
        self.dust_height = _leaf(dust_height)
        self.dust_image = None if dust_image is None else _leaf(dust_image)
        if self.dust_image is not None and (
            self.dust_image.ndim != 2 or min(self.dust_image.shape) < 2
        ):
            raise ValueError(f"dust_image must be (rows, cols), both >= 2: {self.dust_image.shape}")
        self.key = jr.PRNGKey(seed) if key is None else key

    def for_surface(self, index: int) -> GrinderParams:
        """The same parameters with the key folded with `index`: an independent pattern
        for each ground surface of a lens (one key would give them all the same rings)."""
        return eqx.tree_at(lambda p: p.key, self, jr.fold_in(self.key, index))

    def evaluate(self, x, y, radius):
        x, y, dtype = _coords(x, y)
        p = _cast(self, dtype)
        r = jnp.asarray(radius).astype(dtype)
        h = value_noise(p, x, y, r)
        if p.rings:
            h = ring_height(p, x, y, r) + h
        if p.zone_radii.shape[0]:
            h = h + zone_height(p, x, y, r)
        dh, t = dust(p, x, y, r)
        return h + dh, t

    def height_and_slope(self, x, y, radius):
        """(h, dh/dx, dh/dy, t): the rings' slope in closed form (`ring_height_and_slope`),
        the noise's and the dust's by forward-mode autodiff."""
        x, y, dtype = _coords(x, y)
        p = _cast(self, dtype)
        r = jnp.asarray(radius).astype(dtype)

        def rest(x, y):
            dh, t = dust(p, x, y, r)
            return value_noise(p, x, y, r) + dh, t

        h, hx, hy, t = _jvp_slope(rest, x, y)
        for part, on in ((ring_height_and_slope, p.rings), (zone_height_and_slope,
                                                            p.zone_radii.shape[0])):  # fmt: skip
            if on:
                a, ax, ay = part(p, x, y, r)
                h, hx, hy = h + a, hx + ax, hy + ay
        return h, hx, hy, t
