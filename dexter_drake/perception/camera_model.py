"""What a 2006-era NTSC CCD camera and frame grabber do to a rendered image (Sec. VI-C).

Dexter's head carries two Sony colour CCD cameras whose composite NTSC signal is digitised at
640×480. The renderer gives ideal radiance; this module adds, in order, optical/electronic blur,
sensor noise and 8-bit quantisation. The numbers come from camera physics and spec sheets, stated
here once; they are not tuned to reproduce Fig. 10.

**Horizontal blur.** The video chain limits horizontal resolution: NTSC luma is band-limited to
4.2 MHz over the 52.66 µs active line, i.e. 4.2 MHz × 52.66 µs ≈ 221 cycles per line, ≈ 332 TV
lines per picture height (TVL/PH = 2 × cycles / aspect); Sony 1/3" colour CCD cameras of the period
are specified at 450-470 TVL, and a composite feed through a frame grabber's chroma filter lands in
between. We take 400 TVL/PH. A "limiting resolution" in TV lines is where the modulation of a bar
chart falls to a few percent; we take 5 % and a Gaussian line-spread function, whose MTF is
exp(-2π²σ²f²), so σ_total = sqrt(ln(1/0.05) / 2) / (π f) with f = 400·(4/3)/2 / 640 =
0.417 cycles/px, σ_total ≈ 0.93 px. The pixel's own aperture (a 1-px box, σ² = 1/12) is part of
that total; an area-sampled render already applies it, so the blur added is
σ_x = sqrt(σ_total² - 1/12) ≈ 0.89 px (set `render_is_area_sampled=False` for a point-sampled
render and the whole σ_total is added).

**Vertical blur.** No video bandwidth limit acts along a column; what remains is the lens and CCD
charge diffusion, taken as σ_y = 0.5 px (an assumption: a ~7.5 µm pixel and a lens at f/2 whose
blur spot is a few µm).

**Noise.** Sony CCD spec sheets of the period give S/N ≥ 48 dB (peak signal over rms noise), i.e.
255 / 10^(48/20) ≈ 1.0 DN read noise. Shot noise follows from a full well of ~20 000 e- mapped to
255 DN: σ_shot(I) = sqrt(I · g), g = 255 / 20 000 DN/e- (≈ 1.7 DN on white). Then round and clip
to 8 bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

PIXEL_APERTURE_VARIANCE = 1.0 / 12.0  # variance (px²) of a 1-px box


def sigma_from_tv_lines(
    tv_lines: float, width_px: int = 640, aspect: float = 4.0 / 3.0, mtf_at_limit: float = 0.05
) -> float:
    """Gaussian σ (px) whose MTF is `mtf_at_limit` at a limiting resolution of `tv_lines` TVL/PH."""
    cycles_per_px = tv_lines * aspect / 2.0 / width_px
    return math.sqrt(math.log(1.0 / mtf_at_limit) / 2.0) / (math.pi * cycles_per_px)


@dataclass(frozen=True)
class CameraModel:
    """Blur, noise and quantisation of an NTSC CCD camera digitised at 640×480 (see module doc)."""

    horizontal_tv_lines: float = 400.0
    mtf_at_tv_limit: float = 0.05
    sigma_y_px: float = 0.5
    read_noise_dn: float = 1.0
    full_well_electrons: float | None = 20000.0  # None: no shot noise
    width_px: int = 640
    aspect: float = 4.0 / 3.0
    render_is_area_sampled: bool = True

    @property
    def sigma_x_px(self) -> float:
        """Horizontal Gaussian σ (px) added to the render."""
        total = sigma_from_tv_lines(
            self.horizontal_tv_lines, self.width_px, self.aspect, self.mtf_at_tv_limit
        )
        if not self.render_is_area_sampled:
            return total
        return math.sqrt(max(total**2 - PIXEL_APERTURE_VARIANCE, 0.0))


IDEAL_CAMERA = CameraModel(
    horizontal_tv_lines=math.inf, sigma_y_px=0.0, read_noise_dn=0.0, full_well_electrons=None
)


def luma(image: np.ndarray) -> np.ndarray:
    """Luma (ITU-R BT.601) of an RGB(A) image as float32; a 2-D image is passed through."""
    image = np.asarray(image)
    if image.ndim == 2:
        return image.astype(np.float32)
    rgb = image[..., :3].astype(np.float32)
    return rgb @ np.array([0.299, 0.587, 0.114], dtype=np.float32)


def blur(image: np.ndarray, sigma_x_px: float, sigma_y_px: float) -> np.ndarray:
    """Separable Gaussian blur of a float image (H×W or H×W×C), reflecting at the borders."""
    if sigma_x_px <= 0.0 and sigma_y_px <= 0.0:
        return image
    ksize_x = 2 * int(math.ceil(4.0 * sigma_x_px)) + 1 if sigma_x_px > 0 else 1
    ksize_y = 2 * int(math.ceil(4.0 * sigma_y_px)) + 1 if sigma_y_px > 0 else 1
    return cv2.GaussianBlur(
        image, (ksize_x, ksize_y), sigmaX=max(sigma_x_px, 1e-9), sigmaY=max(sigma_y_px, 1e-9),
        borderType=cv2.BORDER_REFLECT,
    )


def apply_camera_model(
    image: np.ndarray,
    model: CameraModel = CameraModel(),
    rng: np.random.Generator | int | None = 0,
) -> np.ndarray:
    """Blur, add noise and quantise an ideal image in DN (0-255, any dtype) → uint8, same shape.

    Deterministic for a given seed or Generator state.
    """
    rng = np.random.default_rng(rng)
    signal = blur(np.asarray(image, dtype=np.float32), model.sigma_x_px, model.sigma_y_px)
    signal = np.clip(signal, 0.0, 255.0)
    variance = np.full(signal.shape, model.read_noise_dn**2, dtype=np.float32)
    if model.full_well_electrons is not None:
        variance += signal * (255.0 / model.full_well_electrons)
    noisy = signal + np.sqrt(variance) * rng.standard_normal(signal.shape, dtype=np.float32)
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
