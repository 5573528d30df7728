"""The noise model of a target: Poisson-Gaussian in linear units,

    var(x) = gain * max(x - background, 0) + read_noise^2,

estimated from the target itself (host NumPy, float64; nothing here is traced), turned
into per-pixel sigmas in the target's own units, and the saturation mask.

Estimation (`estimate_noise`):
- background and read noise: the frame of border pixels (width max(2, min(H, W) // 10)),
  sigma-clipped at 3 sigma (5 passes) around the median; background = the median,
  read noise = 1.4826 MAD (the standard deviation of a normal variable; it includes the
  sky's own shot noise, which is why the Poisson term counts only the signal above it).
  If the MAD is 0 (a quantised flat border) the clipped standard deviation is used.
- gain: the photon-transfer relation inside the image. Each interior pixel's deviation
  from the mean of its 4 neighbours, d = x - mean4, has variance 1.25 var(x) where the
  signal is locally linear; pixels are grouped by their local (5 x 5) mean above the
  background into up to 8 quantile bins, the robust variance of d per bin
  ((1.4826 MAD)^2 / 1.25) is fitted by gain * level + read_noise^2 (weighted least
  squares through the read-noise intercept). The gain counts as estimated only with at
  least 3 bins of >= 30 pixels, a positive slope known to 30%, and a Poisson term at the
  brightest bin of at least 20% of the read variance; otherwise it falls back to
  `DEFAULT_GAIN` = 0 (pure read noise: uniform weights in linear units) and says so
  (`NoiseEstimate.gain_estimated` False).

Encoded targets (sRGB, gamma): the estimate is made on the decoded (linear) target; a
linear sigma s is carried to the encoded value by the response's chord slope over
[x - s, x + s] (finite at 0, where the gamma curve's derivative is not), and 8-bit
targets (every value a multiple of 1/255) add the quantisation variance 1 / (12 * 255^2).
Every sigma is floored at 1e-6 of the target's largest magnitude (a noiseless synthetic
target would otherwise weigh infinitely).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["DEFAULT_GAIN", "NoiseEstimate", "estimate_noise", "noise_sigma", "saturation_mask"]

DEFAULT_GAIN = 0.0  # when the image does not determine it: pure read noise
_MAD = 1.4826  # MAD -> standard deviation of a normal variable
_Q8 = 1.0 / (12 * 255.0**2)  # quantisation variance of 8-bit codes, in [0, 1] units


@dataclasses.dataclass(frozen=True)
class NoiseEstimate:
    """background, read_noise (linear target units), gain (variance per unit of linear
    signal above the background), and whether the gain came from the image."""

    background: float
    read_noise: float
    gain: float
    gain_estimated: bool


def _clipped(values, passes=5, k=3.0):
    v = values[np.isfinite(values)]
    for _ in range(passes):
        med = np.median(v)
        mad = _MAD * np.median(np.abs(v - med))
        if mad == 0:
            break
        keep = np.abs(v - med) < k * mad
        if keep.all():
            break
        v = v[keep]
    med = float(np.median(v))
    mad = float(_MAD * np.median(np.abs(v - med)))
    return med, (mad if mad > 0 else float(np.std(v)))


def _border(x, mask):
    h, w = x.shape
    f = max(2, min(h, w) // 10)
    frame = np.zeros_like(mask)
    frame[:f], frame[-f:], frame[:, :f], frame[:, -f:] = True, True, True, True
    return x[frame & mask]


def _box(x, r):
    """Mean over (2r + 1)^2 boxes, edges replicated."""
    p = np.pad(x, r, mode="edge")
    c = np.cumsum(np.cumsum(p, 0), 1)
    c = np.pad(c, ((1, 0), (1, 0)))
    n = 2 * r + 1
    s = c[n:, n:] - c[:-n, n:] - c[n:, :-n] + c[:-n, :-n]
    return s / (n * n)


def _gain(x, mask, background, read):
    """(gain, estimated) from the variance of 4-neighbour deviations against the level."""
    if min(x.shape) < 8:
        return DEFAULT_GAIN, False
    xf = np.where(mask, x, 0.0)
    d = xf[1:-1, 1:-1] - 0.25 * (xf[:-2, 1:-1] + xf[2:, 1:-1] + xf[1:-1, :-2] + xf[1:-1, 2:])
    ok = mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
    level = (_box(xf, 2) - background)[1:-1, 1:-1]
    sig = ok & (level > 3 * read)
    if np.count_nonzero(sig) < 90:
        return DEFAULT_GAIN, False
    lv, dv = level[sig], d[sig]
    edges = np.quantile(lv, np.linspace(0, 1, 9))
    m, v, n = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (lv >= lo) & (lv <= hi)
        if np.count_nonzero(sel) < 30:
            continue
        dd = dv[sel]
        m.append(np.mean(lv[sel]))
        v.append((_MAD * np.median(np.abs(dd - np.median(dd)))) ** 2 / 1.25)
        n.append(dd.size)
    if len(m) < 3:
        return DEFAULT_GAIN, False
    m, v, n = np.asarray(m), np.asarray(v), np.asarray(n, float)
    if not v.min() > 0:  # a noiseless bin: nothing to measure
        return DEFAULT_GAIN, False
    w = n / v**2  # the variance of a variance estimate ~ 2 v^2 / n
    g = float(np.sum(w * m * (v - read**2)) / np.sum(w * m * m))
    g_err = float(np.sqrt(2 / np.sum(w * m * m)))
    if not (g > 0 and g_err < 0.3 * g and g * m.max() >= 0.2 * read**2):
        return DEFAULT_GAIN, False
    return g, True


def estimate_noise(target_linear: np.ndarray, mask: np.ndarray | None = None) -> NoiseEstimate:
    """The Poisson-Gaussian noise of a linear target (see the module docstring for the
    method); `mask` (True = used) excludes saturated or invalid pixels."""
    x = np.asarray(target_linear, np.float64)
    used = np.isfinite(x) if mask is None else (np.asarray(mask, bool) & np.isfinite(x))
    if not used.any():
        raise ValueError("estimate_noise: no usable pixel (all masked or NaN)")
    border = _border(x, used)
    if border.size < 16:
        border = x[used][x[used] <= np.quantile(x[used], 0.1)]
    background, read = _clipped(border)
    gain, estimated = _gain(np.where(used, x, 0.0), used, background, read)
    return NoiseEstimate(background, read, gain, estimated)


def _is_8bit(target) -> bool:
    t = target[np.isfinite(target)]
    return bool(t.size) and bool(np.all(np.abs(t * 255 - np.round(t * 255)) < 1e-3))


def _encode(x, response, gamma):
    x = np.maximum(x, 0)
    if response == "srgb":
        return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.maximum(x, 0.0031308) ** (1 / 2.4)
                        - 0.055)  # fmt: skip
    return x ** (1 / gamma)


def _decode(v, response, gamma):
    v = np.clip(v, 0, None)
    if response == "srgb":
        return np.where(v <= 0.04045, v / 12.92, ((np.maximum(v, 0.04045) + 0.055) / 1.055) ** 2.4)
    return v**gamma


def decode_target(target: np.ndarray, response: str, gamma: float = 2.2) -> np.ndarray:
    """Target values -> linear light (NumPy; the inverse camera response)."""
    t = np.asarray(target, np.float64)
    return t if response == "linear" else _decode(t, response, gamma)


def noise_sigma(
    target: np.ndarray,
    noise: NoiseEstimate,
    *,
    response: str = "linear",
    gamma: float = 2.2,
    quantised: bool | None = None,
) -> np.ndarray:
    """Per-pixel noise sigma in the target's units (see the module docstring);
    `quantised` None: detect 8-bit codes (encoded responses only)."""
    t = np.asarray(target, np.float64)
    t0 = np.where(np.isfinite(t), t, 0.0)
    lin = decode_target(t0, response, gamma)
    var = noise.gain * np.maximum(lin - noise.background, 0) + noise.read_noise**2
    s = np.sqrt(np.maximum(var, 0))
    if response != "linear":
        h = np.maximum(s, 1e-6)
        lo, hi = np.maximum(lin - h, 0), lin + h
        slope = (_encode(hi, response, gamma) - _encode(lo, response, gamma)) / (hi - lo)
        var = (slope * s) ** 2
        if _is_8bit(t) if quantised is None else quantised:
            var = var + _Q8
        s = np.sqrt(var)
    floor = 1e-6 * max(float(np.max(np.abs(t0))), np.finfo(float).tiny)
    return np.maximum(s, floor)


def saturation_mask(target: np.ndarray, clip: float | None) -> np.ndarray:
    """True where a pixel is used: finite and below the clip level (`ObservationSpec.clip`;
    None: `max(target)` if at least 0.1% of the finite pixels reach it, else no clip)."""
    t = np.asarray(target, np.float64)
    finite = np.isfinite(t)
    if not finite.any():
        return finite
    if clip is None:
        top = np.max(t[finite])
        if np.count_nonzero(t[finite] >= top) >= 0.001 * np.count_nonzero(finite):
            clip = top
    if clip is None:
        return finite
    with np.errstate(invalid="ignore"):
        return finite & ~(t >= clip)
