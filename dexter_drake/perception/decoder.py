"""A real Code 39 decoder (zxing-cpp) beside the paper's interval-string classifier (Sec. VI-C).

The paper classifies by least MSE among known candidates; a decoder instead reads the text with no
candidates, and fails rather than guesses. FACTS §7 measured where zxing-cpp reads a 1 mm module.
"""

from __future__ import annotations

import numpy as np
import zxingcpp

from dexter_drake.perception.camera_model import luma


def decode_code39(
    image: np.ndarray, region: tuple[float, float, float, float] | None = None
) -> str | None:
    """The text of the first Code 39 symbol zxing-cpp finds, or None.

    `image` is RGB(A) or grayscale; `region` = (u_min, v_min, u_max, v_max) in px crops it first.
    """
    gray = luma(image)
    if region is not None:
        u0, v0, u1, v1 = region
        height, width = gray.shape
        gray = gray[
            max(int(np.floor(v0)), 0) : min(int(np.ceil(v1)) + 1, height),
            max(int(np.floor(u0)), 0) : min(int(np.ceil(u1)) + 1, width),
        ]
        if gray.size == 0:
            return None
    gray = np.ascontiguousarray(np.clip(np.rint(gray), 0, 255).astype(np.uint8))
    for result in zxingcpp.read_barcodes(gray, formats=zxingcpp.BarcodeFormat.Code39):
        if result.valid:
            return result.text
    return None
