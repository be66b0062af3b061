#!/usr/bin/env python3
"""OpenCV's side of tests/charuco_opencv.rs: draws a ChArUco board with OpenCV, or detects one
with cv2.aruco.CharucoDetector. Needs opencv-python (or opencv-python-headless).

    opencv_charuco.py probe
        exits 0 when cv2 with CharucoDetector can be imported.
    opencv_charuco.py board DICT SQUARES_X SQUARES_Y SQUARE_PX MARKER_PX OUT.png
        writes CharucoBoard((SQUARES_X, SQUARES_Y), SQUARE_PX, MARKER_PX).generateImage at
        SQUARE_PX pixels a square, no margin, a marker border of one cell.
    opencv_charuco.py detect DICT SQUARES_X SQUARES_Y SQUARE_M MARKER_M IMAGE...
        prints one JSON object: {"opencv": version, "frames": [{"image", "ids", "corners",
        "markers"}]}, corners in OpenCV's pixel convention (the centre of pixel (0, 0) at (0, 0)).
"""
import json
import sys

import cv2


def board(name, sx, sy, square, marker):
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    return cv2.aruco.CharucoBoard((sx, sy), square, marker, dictionary)


def main():
    cmd = sys.argv[1]
    if cmd == "probe":
        assert hasattr(cv2.aruco, "CharucoDetector")
        print(cv2.__version__)
    elif cmd == "board":
        name, sx, sy, square_px, marker_px, out = sys.argv[2:8]
        b = board(name, int(sx), int(sy), float(square_px), float(marker_px))
        size = (int(sx) * int(square_px), int(sy) * int(square_px))
        img = b.generateImage(size, marginSize=0, borderBits=1)
        cv2.imwrite(out, img)
    elif cmd == "detect":
        name, sx, sy, square_m, marker_m = sys.argv[2:7]
        detector = cv2.aruco.CharucoDetector(board(name, int(sx), int(sy), float(square_m), float(marker_m)))
        frames = []
        for path in sys.argv[7:]:
            gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
            corners, ids, _, marker_ids = detector.detectBoard(gray)
            frames.append(
                {
                    "image": path,
                    "ids": [] if ids is None else [int(i) for i in ids.ravel()],
                    "corners": [] if corners is None else corners.reshape(-1, 2).tolist(),
                    "markers": 0 if marker_ids is None else len(marker_ids),
                }
            )
        print(json.dumps({"opencv": cv2.__version__, "frames": frames}))
    else:
        sys.exit(f"unknown command {cmd}")


if __name__ == "__main__":
    main()
