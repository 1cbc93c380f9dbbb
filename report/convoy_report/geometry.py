"""The ground surface of a scenario's inclined platforms and the 3D figure's scale and view
(numpy only).

A platform is a record Header Platform (or anything with its fields): the rectangle [x_min_m,
x_max_m] x [y_min_m, y_max_m] seen from above (edges included, as in the plant), the ground
rising by tilt_rad in the direction uphill_heading_rad. Where platforms overlap, the first one
listed wins, as in the plant. The plant is planar (it only applies the slope's gravity pull);
the heights only place the paths on the surface they crossed in trajectories_3d.png.
"""
import math

import numpy as np

# trajectories_3d.png: the heights (~0.1 m over ~1 m of travel) are stretched so that the box's z
# side is about this fraction of its longer x-y side, by a factor in [1, MAX_Z_EXAGGERATION]
# taken from NICE_Z_EXAGGERATIONS (so the note can state it); x and y keep a common scale.
Z_BOX_FRACTION = 0.3
NICE_Z_EXAGGERATIONS = [1, 1.5, 2, 2.5, 3, 4, 5]
MAX_Z_EXAGGERATION = 5


def platform_owner(platforms, x, y):
    """Index of the platform under each (x, y) (numpy arrays, broadcast), -1 off every
    platform or where x or y is NaN. Where platforms overlap the first one listed wins, as in
    the plant."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    owner = np.full(x.shape, -1, dtype=int)
    for i, p in enumerate(platforms):
        inside = ((owner < 0) & (x >= p.x_min_m) & (x <= p.x_max_m) & (y >= p.y_min_m)
                  & (y <= p.y_max_m))
        owner[inside] = i
    return owner


def platform_plane(p, x, y):
    """Height [m] of platform p's plane at (x, y): tan(tilt_rad) times the distance along the
    uphill direction from the platform's low edge (the corner lowest on the plane), so the
    platform rises from the flat ground at z = 0. For tilt_rad >= 0 the low edge is where the
    projection on the uphill direction is smallest; a negative tilt falls along
    uphill_heading_rad, so its low edge is on the other side (heights stay >= 0)."""
    ux, uy = math.cos(p.uphill_heading_rad), math.sin(p.uphill_heading_rad)
    slope = math.tan(p.tilt_rad)
    low = min(slope * (cx * ux + cy * uy) for cx in (p.x_min_m, p.x_max_m)
              for cy in (p.y_min_m, p.y_max_m))
    return slope * (np.asarray(x, dtype=float) * ux + np.asarray(y, dtype=float) * uy) - low


def surface_height(platforms, x, y):
    """Height [m] of the ground surface at (x, y) (numpy arrays, broadcast): the plane of the
    platform under the point (the first listed where they overlap), 0 off every platform, NaN
    where x or y is NaN (a robot without a sample)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    owner = platform_owner(platforms, x, y)
    z = np.where(np.isnan(x) | np.isnan(y), np.nan, 0.0)
    for i, p in enumerate(platforms):
        on = owner == i
        z[on] = platform_plane(p, x[on], y[on])
    return z


def rect_minus(rect, other):
    """rect minus other, for axis-aligned rectangles (x0, x1, y0, y1): up to four pieces."""
    x0, x1, y0, y1 = rect
    ox0, ox1 = max(x0, other[0]), min(x1, other[1])
    oy0, oy1 = max(y0, other[2]), min(y1, other[3])
    if ox0 >= ox1 or oy0 >= oy1:
        return [rect]
    parts = [(x0, ox0, y0, y1), (ox1, x1, y0, y1), (ox0, ox1, y0, oy0), (ox0, ox1, oy1, y1)]
    return [r for r in parts if r[1] > r[0] and r[3] > r[2]]


def visible_rects(platforms, bounds):
    """Per platform, the rectangles where it is the surface (earlier platforms cut out, as
    they win), clipped to bounds (x0, x1, y0, y1)."""
    out = []
    for i, p in enumerate(platforms):
        rects = [(max(p.x_min_m, bounds[0]), min(p.x_max_m, bounds[1]),
                  max(p.y_min_m, bounds[2]), min(p.y_max_m, bounds[3]))]
        rects = [r for r in rects if r[1] > r[0] and r[3] > r[2]]
        for earlier in platforms[:i]:
            cut = (earlier.x_min_m, earlier.x_max_m, earlier.y_min_m, earlier.y_max_m)
            rects = [piece for r in rects for piece in rect_minus(r, cut)]
        out.append(rects)
    return out


def platform_key(p):
    return (p.x_min_m, p.x_max_m, p.y_min_m, p.y_max_m, p.tilt_rad, p.uphill_heading_rad)


def z_exaggeration(z_span_m, xy_span_m):
    """The factor applied to z in the 3D box (see Z_BOX_FRACTION)."""
    if z_span_m <= 0 or xy_span_m <= 0:
        return 1
    wanted = Z_BOX_FRACTION * xy_span_m / z_span_m
    nice = [k for k in NICE_Z_EXAGGERATIONS if k <= min(wanted, MAX_Z_EXAGGERATION)]
    return nice[-1] if nice else 1


def heading_name(heading_rad):
    """"+x", "+y", "−x", "−y" for the axis directions, else the angle from +x in degrees."""
    degrees = math.degrees(heading_rad) % 360.0
    for axis_deg, name in ((0.0, "+x"), (90.0, "+y"), (180.0, "−x"), (270.0, "−y"),
                           (360.0, "+x")):
        if abs(degrees - axis_deg) < 1e-6:
            return name
    return f"{degrees:.3g}° from +x"


def view_azimuth_deg(uphill_heading_rad):
    """The 3D view's azimuth: across the slope (perpendicular to the uphill direction, so the
    rise is seen in profile), from the side nearer matplotlib's default -60° (from -y, which
    looks like the plan view of trajectories.png tilted back), turned up to 25° towards -60° so
    that the other axis keeps some depth."""
    def wrap(a):
        return (a + 180.0) % 360.0 - 180.0
    candidates = [wrap(math.degrees(uphill_heading_rad) + side) for side in (90.0, -90.0)]
    best = min(candidates, key=lambda a: abs(wrap(a + 60.0)))
    return best + max(-25.0, min(25.0, wrap(-60.0 - best)))
