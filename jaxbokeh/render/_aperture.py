"""Stop apertures: transmission over the stop plane, for the tracer and for bokeh shapes.

Coordinates (x, y) are in mm in the stop surface's local frame (vertex at the origin, +z
along the axis, so +x, +y as seen looking from the object towards the sensor). A ray whose
transmission at the stop is 0 is VIGNETTED; `inside(x, y)` is `transmission(x, y) > 0`.

Shapes with an edge (circle, iris of straight or curved blades) are described by their
signed distance d (mm; < 0 inside, exact for these convex shapes). With `softness` w = 0 the
edge is hard, T = [d <= 0]; with w > 0 it is the C1 smoothstep of d over [-w/2, w/2],

    t = clip(1/2 - d / w, 0, 1),   T = t^2 (3 - 2 t),

so T = 1/2 on the nominal edge, T = 0 beyond d = w/2 (rays there are still vignetted) and
the enclosed "area" (integral of T) equals the hard one to O(w^2 curvature). Gradients
with respect to x, y and every shape parameter are finite everywhere (square roots are
double-where guarded, as in dLux `utils/math.py`).

Every aperture has a `radius` (mm, a dynamic leaf): the radius of the circle circumscribing
the shape (for a texture: half the side of the square the image spans), and a
`bounding_radius` outside which transmission is 0 (for aiming rays at the stop).

Library code takes its dtype from (x, y): the aperture's parameters are cast to it.
"""

from __future__ import annotations

import abc
import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float

from jaxbokeh._arrays import as_leaf as _leaf, coords as _coords, safe_div, safe_sqrt as _safe_sqrt

__all__ = [
    "AbstractAperture",
    "AbstractShapeAperture",
    "AnnularAperture",
    "CircularAperture",
    "PolygonAperture",
    "TextureAperture",
    "edge_ramp",
]


def edge_ramp(d: Float[ArrayLike, "*shape"], softness) -> Float[Array, "*shape"]:
    """Transmission from the signed distance d (mm, < 0 inside) to an edge of width
    `softness` (mm): the hard step [d <= 0] at 0, else the smoothstep over [-w/2, w/2]."""
    d = jnp.asarray(d)
    w = jnp.asarray(softness).astype(d.dtype)
    soft = w > 0
    t = jnp.clip(0.5 - d / jnp.where(soft, w, 1), 0, 1)
    return jnp.where(soft, t * t * (3 - 2 * t), (d <= 0).astype(d.dtype))


class AbstractAperture(eqx.Module):
    """A stop aperture: transmission in [0, 1] over the stop plane (x, y in mm)."""

    radius: eqx.AbstractVar[Float[Array, ""]]

    @abc.abstractmethod
    def transmission(
        self, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"]
    ) -> Float[Array, "*shape"]:
        """Transmission in [0, 1] at stop-plane points (x, y) (mm); dtype of x and y."""

    @property
    @abc.abstractmethod
    def bounding_radius(self) -> Float[Array, ""]:
        """Radius (mm) of a centred disc outside which the transmission is 0."""

    def inside(
        self, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"]
    ) -> Bool[Array, "*shape"]:
        """True where light passes (transmission > 0); False rays are VIGNETTED."""
        return self.transmission(x, y) > 0


class AbstractShapeAperture(AbstractAperture):
    """An aperture with an edge, given by its signed distance; edge width `softness` (mm)."""

    softness: eqx.AbstractVar[Float[Array, ""]]

    @abc.abstractmethod
    def signed_distance(
        self, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"]
    ) -> Float[Array, "*shape"]:
        """Euclidean signed distance (mm) from (x, y) to the edge: < 0 inside, > 0 outside."""

    def transmission(self, x, y):
        x, y, _ = _coords(x, y)
        return edge_ramp(self.signed_distance(x, y), self.softness)

    @property
    def bounding_radius(self):
        return self.radius + jnp.maximum(self.softness, 0) / 2


class CircularAperture(AbstractShapeAperture):
    """A circular stop of `radius` (mm): d = sqrt(x^2 + y^2) - radius."""

    radius: Float[Array, ""]
    softness: Float[Array, ""]

    def __init__(self, radius, softness=0.0):
        self.radius = _leaf(radius)
        self.softness = _leaf(softness)

    def signed_distance(self, x, y):
        x, y, dtype = _coords(x, y)
        return _safe_sqrt(x * x + y * y) - self.radius.astype(dtype)


class PolygonAperture(AbstractShapeAperture):
    """An iris of n blades: a regular n-gon inscribed in the circle of `radius` (mm).

    Vertex j sits on that circle at the angle rotation_deg + 360 j / n degrees,
    counter-clockwise from +x (rotation 0: a vertex on +x). Blade edge j joins vertices j and
    j + 1. With chord half-length h = R sin(pi/n), apothem a = R cos(pi/n) and R - a the
    distance from the chord's midpoint to the circumscribed circle, each edge is the
    circular arc through its two vertices, bulging outward, with sagitta

        s = blade_curvature * (R - a),   arc curvature k = 2 s / (h^2 + s^2).

    blade_curvature = 0 gives straight blades (the n-gon, area (n/2) R^2 sin(2 pi / n));
    blade_curvature = 1 gives arcs of radius R centred on the axis, i.e. exactly the
    circumscribed circle; in between the area, n-gon plus n circular segments
    (n/2) R^2 sin(2 pi/n) + n (alpha - sin(alpha) cos(alpha)) / k^2 with sin(alpha) = k h,
    grows monotonically. blade_curvature must lie in [0, 1] (for n >= 3 the shape is then
    the intersection of the n discs bounded by the arcs, hence convex).

    `signed_distance` is exact: inside, minus the distance to the nearest arc (the largest
    of the n disc distances); outside, the distance to the nearest arc or vertex. A disc
    distance is written as (k (e^2 + v^2) + 2 e) / (1 + sqrt((1 + k e)^2 + k^2 v^2)) in the
    edge's frame (e along the outward normal from the arc's apex, v along the chord), which
    is |p - centre| - 1/k without cancellation and tends to the line distance e as k -> 0.
    """

    radius: Float[Array, ""]
    rotation_deg: Float[Array, ""]
    blade_curvature: Float[Array, ""]
    softness: Float[Array, ""]
    blades: int = eqx.field(static=True)

    def __init__(self, radius, blades=6, rotation_deg=0.0, blade_curvature=0.0, softness=0.0):
        if isinstance(blades, bool) or not isinstance(blades, int) or blades < 3:
            raise ValueError(f"blades must be an integer >= 3, got {blades!r}")
        self.radius = _leaf(radius)
        self.blades = blades
        self.rotation_deg = _leaf(rotation_deg)
        self.blade_curvature = _leaf(blade_curvature)
        self.softness = _leaf(softness)

    def _edges(self, dtype):
        """Edge normal angles (n,), chord half-length h, apothem a, sagitta s, curvature k."""
        n = self.blades
        r = self.radius.astype(dtype)
        half = math.pi / n
        h, a = r * math.sin(half), r * math.cos(half)
        s = self.blade_curvature.astype(dtype) * (r - a)
        den = h * h + s * s
        k = safe_div(2 * s, den, den > 0)
        rot = jnp.deg2rad(self.rotation_deg.astype(dtype))
        theta = rot + (2 * jnp.arange(n, dtype=dtype) + 1) * half
        return theta, h, a, s, k

    def signed_distance(self, x, y):
        x, y, dtype = _coords(x, y)
        theta, h, a, s, k = self._edges(dtype)
        c, sn = jnp.cos(theta), jnp.sin(theta)
        u = x[..., None] * c + y[..., None] * sn  # along edge j's outward normal
        v = y[..., None] * c - x[..., None] * sn  # along its chord, towards vertex j + 1
        e = u - (a + s)
        disc = (k * (e * e + v * v) + 2 * e) / (1 + _safe_sqrt((1 + k * e) ** 2 + (k * v) ** 2))
        inner = jnp.max(disc, axis=-1)
        # outside: the nearest point of arc j is on the arc when p lies in the cone from the
        # arc's centre through its two vertices, otherwise it is one of the vertices
        in_cone = jnp.abs(v) * (1 - k * s) <= h * (1 + k * e)
        du = u - a
        corner = jnp.minimum(_safe_sqrt(du * du + (v - h) ** 2), _safe_sqrt(du * du + (v + h) ** 2))
        outer = jnp.min(jnp.where(in_cone, jnp.abs(disc), corner), axis=-1)
        return jnp.where(inner <= 0, inner, outer)

    def area(self) -> Float[Array, ""]:
        """Enclosed area (mm^2) of the hard-edged iris, in closed form (see the class)."""
        dtype = self.radius.dtype
        _, h, a, _, k = self._edges(dtype)
        sin_alpha = jnp.clip(k * h, 0, 1)
        alpha = jnp.arcsin(sin_alpha)
        cos_alpha = _safe_sqrt(1 - sin_alpha * sin_alpha)
        # segment area (alpha - sin cos) / k^2; its series in x = k h for nearly straight blades
        x = k * h
        small = x < 1e-2
        ks = jnp.where(small, 1, k)
        series = h**3 * k * (2 / 3 + x * x / 5)
        segment = jnp.where(small, series, (alpha - sin_alpha * cos_alpha) / (ks * ks))
        return self.blades * (h * a + segment)


def _chord_integral(radius, h):
    """F(R, h) = integral_{-h}^{h} sqrt(R^2 - p^2) dp = h sqrt(R^2 - h^2) + R^2 asin(h / R):
    the area of a strip of half-width h from a disc's centre to its rim (h <= R)."""
    ok = radius > 0
    rs = jnp.where(ok, radius, 1)
    u = jnp.clip(h / rs, 0, 1)
    return jnp.where(ok, rs * rs * (u * _safe_sqrt(1 - u * u) + jnp.arcsin(u)), 0)


class AnnularAperture(AbstractShapeAperture):
    """A telescope pupil: the annulus eps R <= r <= R (central obstruction of ratio
    eps = `obstruction` = inner / outer radius) crossed by `vanes` spider vanes.

    Vane j is the half-strip of width `vane_width` (mm) from the axis outward along the
    angle rotation_deg + 360 j / vanes degrees, counter-clockwise from +x (4 vanes at
    rotation 0: a cross along x and y). With u_j, v_j the components of (x, y) along and
    across vane j, h = vane_width / 2, the signed distances are (all mm, < 0 inside):

        annulus  d_A = max(r - R, eps R - r)  (r - R for eps = 0)     (exact)
        vane j   d_j = |v_j| - h inside the strip's half-plane u_j >= 0, capped by -u_j
                 inside the strip; sqrt(u_j^2 + max(|v_j| - h, 0)^2) behind it  (exact)
        pupil    d = max(d_A, -d_1, ..., -d_N)

    d is the exact Euclidean distance to the pupil's edge inside the open pupil (the
    distance to the boundary of an intersection is the smallest of its parts'), and a
    lower bound outside near the corners where a vane meets a rim (exact elsewhere): the
    edge ramp over +-softness/2 is then slightly wider there. Transmission is
    `edge_ramp(d, softness)`, as for the other shapes; with softness > 0 it is
    differentiable in radius, obstruction, vane_width, rotation_deg and softness.

    `area()` is exact for the hard edge while the vanes do not overlap inside the
    annulus (eps R sin(pi / N) >= h for N >= 2 vanes, eps R >= h for one):

        A = pi R^2 (1 - eps^2) - N [F(R, h) - F(eps R, h)],
        F(a, h) = h sqrt(a^2 - h^2) + a^2 asin(h / a)

    (F(a, h): a centred strip of half-width h crossing the disc of radius a from its
    centre to its rim; to first order in h the vanes take N 2 h R (1 - eps)).
    """

    radius: Float[Array, ""]
    obstruction: Float[Array, ""]
    vane_width: Float[Array, ""]
    rotation_deg: Float[Array, ""]
    softness: Float[Array, ""]
    vanes: int = eqx.field(static=True)

    def __init__(self, radius, obstruction=0.0, vanes=0, vane_width=0.0, rotation_deg=0.0,
                 softness=0.0):  # fmt: skip
        if isinstance(vanes, bool) or not isinstance(vanes, int) or vanes < 0:
            raise ValueError(f"vanes must be an integer >= 0, got {vanes!r}")
        self.radius = _leaf(radius)
        self.obstruction = _leaf(obstruction)
        self.vanes = vanes
        self.vane_width = _leaf(vane_width)
        self.rotation_deg = _leaf(rotation_deg)
        self.softness = _leaf(softness)

    def signed_distance(self, x, y):
        x, y, dtype = _coords(x, y)
        r_out = self.radius.astype(dtype)
        r_in = self.obstruction.astype(dtype) * r_out
        r = _safe_sqrt(x * x + y * y)
        # no obstruction: no hole edge at the axis (the circle's distance, bit for bit)
        d = jnp.where(r_in > 0, jnp.maximum(r - r_out, r_in - r), r - r_out)
        if self.vanes == 0:
            return d
        h = self.vane_width.astype(dtype) / 2
        theta = jnp.deg2rad(self.rotation_deg.astype(dtype)) + (
            2 * math.pi / self.vanes) * jnp.arange(self.vanes, dtype=dtype)  # fmt: skip
        c, s = jnp.cos(theta), jnp.sin(theta)
        u = x[..., None] * c + y[..., None] * s  # along vane j
        v = jnp.abs(y[..., None] * c - x[..., None] * s)  # across it
        across = v - h
        ahead = jnp.where(across <= 0, jnp.maximum(across, -u), across)
        behind = _safe_sqrt(u * u + jnp.maximum(across, 0) ** 2)
        vane = jnp.where(u >= 0, ahead, behind)
        return jnp.maximum(d, jnp.max(-vane, axis=-1))

    def area(self) -> Float[Array, ""]:
        """Open area (mm^2) of the hard-edged pupil, in closed form (see the class; exact
        while the vanes do not overlap inside the annulus)."""
        r_out = self.radius
        r_in = self.obstruction.astype(r_out.dtype) * r_out
        ring = math.pi * (r_out * r_out - r_in * r_in)
        if self.vanes == 0:
            return ring
        h = self.vane_width.astype(r_out.dtype) / 2
        return ring - self.vanes * (_chord_integral(r_out, h) - _chord_integral(r_in, h))


class TextureAperture(AbstractAperture):
    """A measured or drawn stop: an image of transmission in [0, 1] over the stop plane.

    The (rows, cols) image spans the square [-radius, radius]^2 (mm): row 0 is the top
    (y = +radius), column 0 the left (x = -radius), pixel (i, j) is centred on
    x = -R + (j + 1/2) 2R / cols, y = R - (i + 1/2) 2R / rows. Transmission is the bilinear
    interpolation of the pixel values (edge pixels extend to the square's border) and 0
    outside the square. Bilinear lookup is already continuous, so there is no `softness`;
    gradients flow to x, y, radius and the image itself. Files: `jaxbokeh.io`
    `load_aperture_texture`.
    """

    image: Float[Array, "rows cols"]
    radius: Float[Array, ""]

    def __init__(self, image, radius):
        image = _leaf(image)
        if image.ndim != 2 or min(image.shape) < 2:
            raise ValueError(
                f"image must have shape (rows, cols) with both >= 2, got {image.shape}"
            )
        self.image = image
        self.radius = _leaf(radius)

    @property
    def bounding_radius(self):
        return self.radius * math.sqrt(2)

    def transmission(self, x, y):
        x, y, dtype = _coords(x, y)
        img = self.image.astype(dtype)
        r = self.radius.astype(dtype)
        rows, cols = img.shape
        span = jnp.where(r > 0, 2 * r, 1)
        fx = jnp.clip((x + r) / span * cols - 0.5, 0, cols - 1)
        fy = jnp.clip((r - y) / span * rows - 0.5, 0, rows - 1)
        j = jnp.clip(jnp.floor(fx), 0, cols - 2).astype(jnp.int32)
        i = jnp.clip(jnp.floor(fy), 0, rows - 2).astype(jnp.int32)
        tx, ty = fx - j.astype(dtype), fy - i.astype(dtype)
        top = img[i, j] * (1 - tx) + img[i, j + 1] * tx
        bottom = img[i + 1, j] * (1 - tx) + img[i + 1, j + 1] * tx
        value = top * (1 - ty) + bottom * ty
        within = (jnp.abs(x) <= r) & (jnp.abs(y) <= r)
        return jnp.where(within, value, 0)
