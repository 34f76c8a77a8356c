"""dexter_drake: Hart & Grupen's conditioning-based control of the bimanual humanoid Dexter, in Drake."""

import os as _os

from dexter_drake.files import MAX_IMAGE_PIXELS as _MAX_IMAGE_PIXELS

__version__ = "0.2.0"

# OpenCV reads its decoding limit once, when cv2 is first imported: set it here, before any module
# of the package can import cv2 (a value the user set is kept).
_os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(_MAX_IMAGE_PIXELS))
