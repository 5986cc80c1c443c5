#!/usr/bin/python3
"""Writes the demo field job's maps (config/fields/demo/*.geojson, WGS84) from plane geometry
in metres: a convex five-sided field with a pond, four rate zones, a 0-rate buffer along the
west edge, and a route: one headland round 12.1 m in (half the 24 m boom + 10 cm), then parallel passes
east-west, alternately at 2.0 and 2.8 m/s, with semicircle turns in the headland at 2.0 m/s.
The local plane is UTM 31N (EPSG:32631) around 5.00 E 52.00 N; ogr2ogr reprojects to WGS84.
Rerun: /usr/bin/python3 tools/fields/make_demo_field.py"""
import json, math, os, subprocess, sys, tempfile

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "config", "fields", "demo")
E0, N0 = 637300.0, 5762900.0
BOOM = 24.0
FIELD = [(0, 0), (230, -10), (245, 150), (40, 170), (-15, 90)]  # counter-clockwise
POND_C, POND_R = (115.0, 75.0), 9.0
BUFFER_M = 8.0
SPEEDS = (2.0, 2.8)
TURN_SPEED = 2.0

def inset(poly, d):
    """Convex polygon inset by d: offset each edge inward, intersect neighbours."""
    n = len(poly)
    lines = []
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        L = math.hypot(x1 - x0, y1 - y0)
        nx, ny = -(y1 - y0) / L, (x1 - x0) / L  # left of a CCW edge = inward
        lines.append(((x0 + d * nx, y0 + d * ny), (x1 - x0, y1 - y0)))
    out = []
    for i in range(n):
        (p, r), (q, s) = lines[i - 1], lines[i]
        den = r[0] * s[1] - r[1] * s[0]
        t = ((q[0] - p[0]) * s[1] - (q[1] - p[1]) * s[0]) / den
        out.append((p[0] + t * r[0], p[1] + t * r[1]))
    return out

def x_range(poly, y):
    xs = []
    n = len(poly)
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        if (y0 - y) * (y1 - y) <= 0 and y0 != y1:
            xs.append(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    return min(xs), max(xs)

def fillet(points, r, step=1.0):
    """Closed polyline with its corners rounded at radius r."""
    out = []
    n = len(points)
    for i in range(n):
        a, v, b = points[i - 1], points[i], points[(i + 1) % n]
        d1 = ((v[0] - a[0]), (v[1] - a[1])); l1 = math.hypot(*d1); d1 = (d1[0] / l1, d1[1] / l1)
        d2 = ((b[0] - v[0]), (b[1] - v[1])); l2 = math.hypot(*d2); d2 = (d2[0] / l2, d2[1] / l2)
        turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], d1[0] * d2[0] + d1[1] * d2[1])
        t = r * math.tan(abs(turn) / 2)
        p1 = (v[0] - t * d1[0], v[1] - t * d1[1])
        left = (-d1[1], d1[0]) if turn > 0 else (d1[1], -d1[0])
        c = (p1[0] + r * left[0], p1[1] + r * left[1])
        a0 = math.atan2(p1[1] - c[1], p1[0] - c[0])
        k = max(2, int(abs(turn) * r / step))
        for j in range(k + 1):
            ang = a0 + turn * j / k
            out.append((c[0] + r * math.cos(ang), c[1] + r * math.sin(ang)))
    return out

def circle(c, r, n=32):
    return [(c[0] + r * math.cos(2 * math.pi * k / n), c[1] + r * math.sin(2 * math.pi * k / n)) for k in range(n)]

def area(poly):
    return abs(sum(poly[i][0] * poly[(i + 1) % len(poly)][1] - poly[(i + 1) % len(poly)][0] * poly[i][1] for i in range(len(poly)))) / 2

def ring(pts, reverse=False):
    pts = list(reversed(pts)) if reverse else list(pts)
    r = [[round(E0 + x, 3), round(N0 + y, 3)] for x, y in pts]
    return r + [r[0]]

def write(name, features):
    fc = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": "EPSG:32631"}}, "features": features}
    with tempfile.NamedTemporaryFile("w", suffix=".geojson", delete=False) as f:
        json.dump(fc, f)
    dst = os.path.join(OUT, name)
    if os.path.exists(dst):
        os.remove(dst)
    subprocess.run(["ogr2ogr", "-f", "GeoJSON", "-t_srs", "EPSG:4326", "-lco", "RFC7946=YES",
                    "-lco", "COORDINATE_PRECISION=9", "-lco", "WRITE_NAME=NO", dst, f.name], check=True)
    os.remove(f.name)

def poly_feature(outer, holes=(), **props):
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "Polygon", "coordinates": [ring(outer)] + [ring(h, reverse=True) for h in holes]}}

def line_feature(pts, **props):
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "LineString", "coordinates": [[round(E0 + x, 3), round(N0 + y, 3)] for x, y in pts]}}

os.makedirs(OUT, exist_ok=True)
pond = circle(POND_C, POND_R)
write("boundary.geojson", [poly_feature(FIELD, [pond], name="demo field")])

# Buffer: a band BUFFER_M wide inside the west edge (-15,90)->(0,0), reaching 6 m outside it and
# far along it (what lies outside the boundary is not sprayed anyway). The west zone starts where
# the band ends, on the same line.
(ax, ay), (bx, by) = (-15.0, 90.0), (0.0, 0.0)
L = math.hypot(bx - ax, by - ay); tx, ty = (bx - ax) / L, (by - ay) / L
nx, ny = -ty, tx  # left of (-15,90)->(0,0), i.e. into the field
def along(s, off):
    return (ax + s * tx + off * nx, ay + s * ty + off * ny)
s_lo, s_hi = -120.0, L + 60.0
buffer = [along(s_lo, -6), along(s_hi, -6), along(s_hi, BUFFER_M), along(s_lo, BUFFER_M)]
def x_on_line(y):  # x of the band's inner line at y
    (x0, y0), (x1, y1) = along(s_lo, BUFFER_M), along(s_hi, BUFFER_M)
    return x0 + (y - y0) * (x1 - x0) / (y1 - y0)
y_min, y_max = along(s_hi, BUFFER_M)[1], along(s_lo, BUFFER_M)[1]
west = [along(s_hi, BUFFER_M), (90, y_min), (90, y_max), along(s_lo, BUFFER_M)]
zones = [
    poly_feature(buffer, name="buffer (ditch)", rate_lpha=0.0),
    poly_feature(west, name="west", rate_lpha=160.0),
    poly_feature([(90, y_min), (170, y_min), (170, 80), (90, 80)], name="centre-south", rate_lpha=200.0),
    poly_feature([(90, 80), (170, 80), (170, y_max), (90, y_max)], name="centre-north", rate_lpha=240.0),
    poly_feature([(170, y_min), (300, y_min), (300, y_max), (170, y_max)], name="east", rate_lpha=180.0),
]
write("prescription.geojson", zones)

# Route. Lead-in from 20 m south of the headland round's start.
# 12.1 m in: the boom's outer end 10 cm inside the boundary, clear of RTK noise (a boom end on
# the line would flicker its section with the "either" rule).
head = fillet(inset(FIELD, BOOM / 2 + 0.1), 8.0)
start = min(range(len(head)), key=lambda i: math.hypot(head[i][0] - 30, head[i][1] - 12))
head = head[start:] + head[:start + 1]
lead_in = [(head[0][0], head[0][1] - 25), head[0]]
legs = [line_feature(lead_in, speed_mps=SPEEDS[0], name="lead-in"),
        line_feature(head, speed_mps=SPEEDS[0], name="headland")]
inner = inset(FIELD, BOOM)
ends = inset(FIELD, BOOM * 0.75)  # passes run 6 m into the headland, turns beyond
ylo, yhi = min(p[1] for p in inner), max(p[1] for p in inner)
ys = []
y = ylo + BOOM / 2
while y < yhi - BOOM / 2 + 1e-6:
    ys.append(y); y += BOOM
if not ys or ys[-1] < yhi - BOOM / 2 - 1e-6:
    ys.append(yhi - BOOM / 2)  # the last pass overlaps the one before, as a driver would
# Each pass between the 18-m inset's ends at its y; first pass eastward.
prev_end = head[-1]
for k, y in enumerate(ys):
    xl, xr = x_range(ends, y)
    east = k % 2 == 0
    a, b = ((xl, y), (xr, y)) if east else ((xr, y), (xl, y))
    if k > 0:
        # Semicircle turn from the previous pass end to this pass start, beyond the further end.
        (px, py) = prev_end
        xt = max(px, a[0]) if not east else min(px, a[0])
        r = (y - py) / 2
        pts = [prev_end, (xt, py)]
        sign = 1 if not east else -1  # turn outward, east end: +x
        for j in range(1, 24):
            ang = -math.pi / 2 + math.pi * j / 24
            pts.append((xt + sign * r * math.cos(ang), py + r + r * math.sin(ang)))
        pts += [(xt, y), a]
        legs.append(line_feature(pts, speed_mps=TURN_SPEED, name=f"turn {k}"))
    else:
        legs.append(line_feature([prev_end, a], speed_mps=TURN_SPEED, name="to pass 1"))
    legs.append(line_feature([a, b], speed_mps=SPEEDS[k % 2], name=f"pass {k + 1}"))
    prev_end = b
write("route.geojson", legs)
print(f"field {area(FIELD) / 1e4:.2f} ha (pond {math.pi * POND_R**2:.0f} m²), {len(ys)} passes at y = "
      + ", ".join(f"{y:.0f}" for y in ys))
