#!/usr/bin/env python3
"""In-run baseline for bench_vision: a straightforward Python/OpenCV implementation of
the same steps (ROI, adaptive gamma, blur, Canny, HoughP, extreme-slope selection, floor
homography, BEV width variance) on the same rendered frames. Prints median/p99 per stage
as CSV. Not a reference implementation of the method: the C++ core is."""
import math
import sys
import time

import cv2
import numpy as np

from composite_nav import _core


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def process(img, p, H_img_from_floor, T):
    t0 = time.perf_counter()
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    h, w = gray.shape
    y0 = int(p.roi_top * h)
    roi = gray[y0:, :]
    mean = float(roi.mean())
    sat = float((roi >= p.saturation_level).mean())
    t1 = time.perf_counter()
    g = min(max(math.log10(0.5) / math.log10(mean / 255.0), p.gamma_min), p.gamma_max)
    lut = np.clip(255.0 * (np.arange(256) / 255.0) ** g + 0.5, 0, 255).astype(np.uint8)
    corr = cv2.LUT(roi, lut)
    t2 = time.perf_counter()
    edges = cv2.Canny(cv2.GaussianBlur(corr, (p.blur_kernel, p.blur_kernel), 0), p.canny_low, p.canny_high)
    t3 = time.perf_counter()
    lines = cv2.HoughLinesP(edges, p.hough_rho, math.radians(p.hough_theta_deg), p.hough_threshold,
                            minLineLength=p.hough_min_length, maxLineGap=p.hough_max_gap)
    t4 = time.perf_counter()
    left, right = [], []
    for l in (lines if lines is not None else []):
        x1, y1, x2, y2 = [float(v) for v in l[0]]
        y1 += y0
        y2 += y0
        if y1 < y2:
            x1, y1, x2, y2 = x2, y2, x1, y1
        du, dv = x2 - x1, y2 - y1
        ang = math.degrees(math.atan2(abs(dv), abs(du)))
        if math.hypot(du, dv) < p.hough_min_length or not (p.min_angle_deg <= ang <= p.max_angle_deg) or du == 0:
            continue
        if du > 0 and x1 < w * (0.5 + p.side_margin):
            left.append((dv / du, (x1, y1, x2, y2)))
        elif du < 0 and x1 > w * (0.5 - p.side_margin):
            right.append((dv / du, (x1, y1, x2, y2)))
    t5 = time.perf_counter()
    var = float("nan")
    if left and right:
        L = min(left)[1]
        R = max(right)[1]
        Hinv = np.linalg.inv(H_img_from_floor)

        def floor(u, v):
            q = Hinv @ np.array([u, v, 1.0])
            return q[:2] / q[2]
        pl = [floor(L[0], L[1]), floor(L[2], L[3])]
        pr = [floor(R[0], R[1]), floor(R[2], R[3])]
        bev = cv2.warpPerspective(corr, T, (int(2 * p.bev_y_half / p.bev_resolution),
                                            int((p.bev_x_max - p.bev_x_min) / p.bev_resolution)),
                                  flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        ref = float(np.median(bev[:, bev.shape[1] // 3: 2 * bev.shape[1] // 3]))
        widths = []
        c = bev.shape[1] // 2
        for row in bev:
            floor_px = np.abs(row.astype(np.int16) - ref) <= p.floor_tolerance
            lo = c
            while lo > 0 and floor_px[lo - 1]:
                lo -= 1
            hi = c
            while hi < len(row) - 1 and floor_px[hi + 1]:
                hi += 1
            widths.append((hi - lo + 1) * p.bev_resolution)
        var = float(np.var(widths))
        _ = (pl, pr, sat)
    t6 = time.perf_counter()
    ms = lambda a, b: 1000.0 * (b - a)
    return [ms(t0, t1), ms(t1, t2), ms(t2, t3), ms(t3, t4), ms(t4, t5), ms(t5, t6), ms(t0, t6)], var


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    cv2.setNumThreads(1)
    cam = _core.CameraModel()
    p = _core.VisionParams()
    frames = []
    for i in range(20):
        a = _core.SyntheticAisle()
        a.robot_y = -0.2 + 0.02 * i
        a.robot_yaw = math.radians(-5.0 + 0.5 * i)
        a.glare = 0.8 if i % 5 == 0 else 0.0
        a.seed = i + 1
        frames.append(_core.render_synthetic_aisle(cam, a))
    H = np.array(cam.floor_to_image())
    y0 = int(p.roi_top * cam.height)
    Tfb = np.array([[0, -p.bev_resolution, p.bev_x_max], [-p.bev_resolution, 0, p.bev_y_half], [0, 0, 1]])
    Troi = np.array([[1, 0, 0], [0, 1, -y0], [0, 0, 1.0]])
    T = Troi @ H @ Tfb
    for i in range(20):
        process(frames[i], p, H, T)
    cols = [[] for _ in range(7)]
    for i in range(n):
        t, _ = process(frames[i % 20], p, H, T)
        for k in range(7):
            cols[k].append(t[k])
    names = ["preprocess", "gamma", "canny", "hough", "select", "geometry+reliability", "total"]
    print("stage,median_ms,p99_ms")
    for k, name in enumerate(names):
        print(f"{name},{pct(cols[k], 0.5):.4f},{pct(cols[k], 0.99):.4f}")


if __name__ == "__main__":
    main()
