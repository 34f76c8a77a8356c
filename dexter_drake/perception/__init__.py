"""Perception of Sec. VI from pixels: stereo localization, the camera model, barcode patterns, the
reader, the interval-string classifier, the Code 39 decoder and the read-distance decision.

Pure numpy / OpenCV / zxing-cpp: images come in as arrays and cameras as plain numbers, findings
go out as dataclasses; nothing here renders, reads the simulator or keeps files of its own.

    from dexter_drake.perception import read_barcode
    reading = read_barcode(image)              # find, rectify, measure, decode
"""

from dexter_drake.perception.barcodes import (
    Pattern,
    candidate_pool,
    candidates,
    code39_pattern,
    label_pattern,
    pattern_by_name,
    pattern_names,
)
from dexter_drake.perception.camera_model import CameraModel, apply_camera_model
from dexter_drake.perception.classifier import Classification, classify_barcode
from dexter_drake.perception.decision import (
    StageChoice,
    choose_stage,
    reliable_px_per_period,
    required_distance,
)
from dexter_drake.perception.decoder import decode_code39
from dexter_drake.perception.reader import Reading, find_barcode, find_barcodes, read_barcode, read_barcodes
from dexter_drake.perception.stereo import BoxPoseFit, StereoFix, fit_box_pose, localize, triangulate

__all__ = [
    "BoxPoseFit",
    "CameraModel",
    "Classification",
    "Pattern",
    "Reading",
    "StageChoice",
    "StereoFix",
    "apply_camera_model",
    "candidate_pool",
    "candidates",
    "choose_stage",
    "classify_barcode",
    "code39_pattern",
    "decode_code39",
    "find_barcode",
    "find_barcodes",
    "fit_box_pose",
    "label_pattern",
    "localize",
    "pattern_by_name",
    "pattern_names",
    "read_barcode",
    "read_barcodes",
    "reliable_px_per_period",
    "required_distance",
    "triangulate",
]
