"""Procedural meshes for the paper's figures.

Every function returns a :class:`dirac.Mesh`. Closed surfaces are oriented
outward (signed bending angles, hence mean curvature, positive on convex
edges); open ones are oriented as their docstrings say. Random shapes take a
``seed`` for :func:`numpy.random.default_rng`. Lengths are in the units of
the radii or sizes passed in (the unit sphere has radius 1).

==========================  ==============================================
:func:`icosphere`           Loop-subdivided icosahedron (Fig. 2, Sec. 4.3)
:func:`uv_sphere`           latitude/longitude sphere, planar quads (Fig. 10)
:func:`random_sphere`       convex hull of random points on the sphere
                            (optionally with a minimum spacing, Fig. 4)
:func:`invert`              Moebius inversion of a mesh (Fig. 2)
:func:`inversion_centre`    a centre outside a mesh, at a given distance
                            (Fig. 2)
:func:`noisy_sphere`        icosphere with radial noise
:func:`flipped_icosphere`   icosphere with flipped edges (Sec. 5.4 inset)
:func:`torus`               round or figure-eight torus (Figs. 2, 5)
:func:`folded_plane`        square grid folded isometrically along grid lines
:func:`poisson_patch`       irregular Delaunay disk whose chords are chains
                            of edges (Figs. 6, 11)
:func:`fold`                isometric folding of a flat mesh along such
                            chords (Figs. 6, 11)
:func:`spherical_cap`       irregular triangulation of a spherical cap
                            (Fig. 3)
:func:`catenoid_patch`      disk on the catenoid (Fig. 3)
:func:`helicoid_patch`      its conjugate piece of the helicoid (Fig. 3)
:func:`bumpy_plane`         square with an outward and an inward bump,
                            optionally bent (Figs. 3, 12)
==========================  ==============================================
"""

import numbers

import igl
import numpy as np
from scipy.spatial import ConvexHull, Delaunay, cKDTree

from .checks import check_choice, check_int, check_mesh, check_number
from .mesh import Mesh

__all__ = [
    "icosphere", "uv_sphere", "random_sphere", "noisy_sphere",
    "flipped_icosphere", "invert", "inversion_centre", "torus", "folded_plane",
    "poisson_patch", "fold",
    "spherical_cap", "catenoid_patch", "helicoid_patch", "bumpy_plane", "poisson_disk",
]


def _grid_faces(nx, ny, wrap_x=False, wrap_y=False, quads=False):
    """Faces of an nx x ny vertex grid whose vertex (x, y) has index x + nx*y.

    Counter-clockwise in the (x, y) parameter plane; triangles split every
    cell along its (x+1, y)-(x, y+1) diagonal (libigl's triangulated_grid).
    With wrap_x / wrap_y the grid is periodic in that direction.
    """
    gx, gy = nx + wrap_x, ny + wrap_y
    F = igl.quad_grid(gx, gy)[1] if quads else igl.triangulated_grid(gx, gy)[1]
    return F % gx % nx + nx * (F // gx % ny)


def icosphere(level=4):
    """Loop-subdivided icosahedron projected to the unit sphere.

    Parameters
    ----------
    level : int, >= 0
        Number of Loop subdivisions (libigl ``loop``) of the icosahedron.

    Returns
    -------
    Mesh
        20 * 4**level triangles, 10 * 4**level + 2 vertices on the unit
        sphere, outward oriented. ``level=4`` (5120 faces) is the mesh on
        which the paper shows the face problem's spurious modes (Sec. 4.3).
    """
    level = check_int("level", level, 0)
    V, F = igl.icosahedron()
    if level:
        V, F = igl.loop(V, F, level)
    return Mesh(V / np.linalg.norm(V, axis=1, keepdims=True), F)


def uv_sphere(n_lat=16, n_lon=32, quads=False):
    """Latitude/longitude unit sphere.

    Parameters
    ----------
    n_lat : int, >= 2
        Number of latitude bands from pole to pole; the vertices lie on
        ``n_lat - 1`` circles of latitude at polar angles pi k / n_lat, plus
        the two poles.
    n_lon : int, >= 3
        Number of meridians (vertices per circle of latitude).
    quads : bool
        If True, the faces between two circles of latitude are quads: planar
        isosceles trapezoids (their 4 vertices lie on two parallel circles,
        symmetric about a meridian plane), so the mesh is a classical net.
        If False, each of them is split into two triangles. The polar caps
        are triangle fans either way.

    Returns
    -------
    Mesh
        ``(n_lat - 1) * n_lon + 2`` vertices on the unit sphere, outward
        oriented; ``2 n_lon`` cap triangles and ``(n_lat - 2) n_lon`` quads
        (or twice as many triangles).
    """
    n_lat = check_int("n_lat", n_lat, 2)
    n_lon = check_int("n_lon", n_lon, 3)
    theta = np.pi * np.arange(1, n_lat)[:, None] / n_lat   # polar angle
    phi = 2 * np.pi * np.arange(n_lon)[None, :] / n_lon     # longitude
    rings = np.stack(np.broadcast_arrays(np.sin(theta) * np.cos(phi),
                                         np.sin(theta) * np.sin(phi),
                                         np.cos(theta)), axis=-1).reshape(-1, 3)
    n_ring = rings.shape[0]
    V = np.vstack([rings, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    j = np.arange(n_lon)
    k = (j + 1) % n_lon
    last = n_ring - n_lon
    caps = np.vstack([
        np.stack([np.full(n_lon, n_ring), j, k], axis=1),
        np.stack([np.full(n_lon, n_ring + 1), last + k, last + j], axis=1)])
    quads = quads and n_lat > 2             # n_lat = 2: the two caps only
    # counter-clockwise in (longitude, polar angle) faces inward: reverse
    band = _grid_faces(n_lon, n_lat - 1, wrap_x=True, quads=quads)[:, ::-1]
    F = [*caps, *band] if quads else np.vstack([caps, band])
    return Mesh(V, F)


def poisson_disk(P, radius):
    """Indices of a dart-throwing subset of the points P (in their order):
    every point is kept unless an earlier kept point lies within radius.

    Vectorised random sequential adsorption in rounds: a live candidate is
    accepted when no earlier live candidate is within radius; its (later)
    live neighbours are then discarded. Equals the sequential result.

    Parameters
    ----------
    P : (p, d) float array
        Candidate points, in the order of the dart throws.
    radius : float
        Smallest distance between kept points.

    Returns
    -------
    (q,) int array
        Indices of the kept points, ascending.
    """
    i, j = cKDTree(P).query_pairs(radius, output_type="ndarray").T   # i < j
    alive = np.ones(len(P), dtype=bool)
    keep = np.zeros(len(P), dtype=bool)
    while alive.any():
        live = alive[i] & alive[j]
        blocked = np.zeros(len(P), dtype=bool)
        blocked[j[live]] = True                      # an earlier live neighbour
        new = alive & ~blocked
        near = np.zeros(len(P), dtype=bool)
        near[j[live & new[i]]] = True                # later live neighbours of new points
        keep |= new
        alive &= ~(new | near)
    return np.flatnonzero(keep)


def random_sphere(n=500, seed=None, min_spacing=None, oversample=20):
    """Convex hull of random points on the unit sphere.

    Parameters
    ----------
    n : int, >= 4
        Number of points. Without ``min_spacing`` all n are hull vertices;
        with it, n sets the spacing scale and the candidate count, and the
        result has fewer vertices (about 0.93 n at ``min_spacing=0.75``).
    seed : int or numpy.random.Generator, optional
        Seed for :func:`numpy.random.default_rng`.
    min_spacing : float, in (0, 1], optional
        If given, the points are thinned by dart throwing (random sequential
        adsorption) so that no two are closer (in R^3) than
        ``min_spacing * d_n``, where ``d_n = sqrt(8 pi / (sqrt(3) n))`` is
        the edge length of a hexagonal lattice of n points covering the
        unit sphere's area. ``oversample * n`` uniform candidates are
        thrown. This removes the slivers of the uniform hull: at 0.75 the
        smallest triangle angle is about 25 degrees.
    oversample : int, >= 1
        Candidates per requested point when ``min_spacing`` is given.

    Returns
    -------
    Mesh
        Closed genus-0 triangle mesh with 2 V - 4 faces (V vertices),
        outward oriented, vertices on the unit sphere. Without
        ``min_spacing`` the triangles are irregular (slivers).
    """
    n = check_int("n", n, 4)
    rng = np.random.default_rng(seed)
    if min_spacing is None:
        P = rng.standard_normal((n, 3))
    else:
        if not 0 < min_spacing <= 1:
            raise ValueError(f"min_spacing must be in (0, 1], got {min_spacing!r}")
        oversample = check_int("oversample", oversample, 1)
        P = rng.standard_normal((oversample * n, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    if min_spacing is not None:
        radius = min_spacing * np.sqrt(8 * np.pi / (np.sqrt(3) * n))
        P = P[poisson_disk(P, radius)]
        if len(P) < 4:
            raise ValueError(f"only {len(P)} points survive min_spacing={min_spacing}; "
                             f"increase n")
    hull = ConvexHull(P)
    F = hull.simplices
    normal = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    inward = np.sum(normal * hull.equations[:, :3], axis=1) < 0
    F[inward] = F[inward, ::-1]
    return Mesh(P, F)


def invert(mesh, centre):
    """Moebius inversion in the unit sphere about centre.

    x -> c + (x - c) / |x - c|^2. An inversion is conformal and reverses
    orientation, so the faces are reversed as well: a closed surface not
    enclosing c stays outward oriented. The Willmore energy is invariant
    in the smooth setting (Sec. 4.3, Fig. 2).

    Parameters
    ----------
    mesh : Mesh
    centre : (3,) array_like
        Centre of inversion; must not be a vertex.

    Returns
    -------
    Mesh
        Same number of vertices, faces with reversed corner order (polygons
        are allowed).
    """
    check_mesh(mesh)
    c = np.asarray(centre, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be a finite (3,) point, got {centre!r}")
    x = mesh.vertices - c
    r2 = np.sum(x * x, axis=1, keepdims=True)
    if np.any(r2 == 0):
        raise ValueError("the centre of inversion coincides with a vertex")
    F = mesh.faces
    F = F[:, ::-1] if isinstance(F, np.ndarray) else [f[::-1] for f in F]
    return Mesh(c + x / r2, F)


def inversion_centre(mesh, distance, axis, sign=1):
    """A centre of inversion outside a mesh, at a given distance from it.

    The extreme vertex of the mesh in the direction ``sign * e_axis``, moved
    ``distance`` bounding-box diagonals further along it: an inversion about
    it is far from a similarity when distance is small (Fig. 2 uses 0.05),
    and close to one when it is large.

    Parameters
    ----------
    mesh : Mesh
    distance : float > 0
        In units of the bounding-box diagonal.
    axis : {0, 1, 2}
        The coordinate axis.
    sign : {1, -1}
        Which side along it.

    Returns
    -------
    (3,) float array
    """
    check_mesh(mesh)
    distance = check_number("distance", distance, 0, closed=(False, True))
    axis = check_int("axis", axis, 0, 2)
    sign = check_choice("sign", sign, (1, -1))
    V = mesh.vertices
    c = V[np.argmax(sign * V[:, axis])].copy()
    c[axis] += sign * distance * np.linalg.norm(np.ptp(V, axis=0))
    return c


def noisy_sphere(level=3, noise=0.05, seed=None):
    """Icosphere with radially perturbed vertices.

    Vertex v of :func:`icosphere` (``level``) moves to ``(1 + noise * xi) v``
    with xi uniform in [-1, 1], independently per vertex. The perturbation
    is purely radial: the connectivity and the directions of the vertices
    stay those of the icosphere.

    Parameters
    ----------
    level : int, >= 0
        Subdivision level of the underlying icosphere.
    noise : float, in [0, 1)
        Relative amplitude of the radial perturbation.
    seed : int or numpy.random.Generator, optional
        Seed for :func:`numpy.random.default_rng`.

    Returns
    -------
    Mesh
        Closed genus-0 triangle mesh, outward oriented, with vertex radii in
        [1 - noise, 1 + noise].
    """
    if not 0 <= noise < 1:
        raise ValueError(f"noise must be in [0, 1), got {noise!r}")
    sphere = icosphere(level)
    xi = np.random.default_rng(seed).uniform(-1.0, 1.0, sphere.n_vertices)
    return sphere.with_vertices(sphere.vertices * (1 + noise * xi)[:, None])


def flipped_icosphere(level=3, fraction=0.2, seed=None):
    """Icosphere inscribed in the unit sphere with some of its edges flipped.

    The second mesh of the Sec. 5.4 inset: same vertices as
    :func:`icosphere` (so still inscribed in the unit sphere), different
    triangles. The flipped edges are pairwise non-adjacent (no two share a
    face), i.e. a matching of the face-adjacency graph, chosen by rounds of
    random-priority greedy selection (an edge wins a round if its priority
    is the largest among the free edges of both its faces). Edge ab with
    faces (a, b, c) and (b, a, d) becomes cd with faces (a, d, c) and
    (d, b, c), which keeps the orientation.

    Parameters
    ----------
    level : int, >= 0
        Subdivision level of the icosphere.
    fraction : float, in [0, 1/3]
        Fraction of all edges to flip (rounded to an integer count). A
        matching has at most |F|/2 = |E|/3 edges; the greedy one saturates
        at 0.27-0.31 |E| (about 0.29 for level >= 3), beyond which a
        ValueError is raised; up to 0.25 is safe.
    seed : int or numpy.random.Generator, optional
        Seed for :func:`numpy.random.default_rng`.

    Returns
    -------
    Mesh
        Closed genus-0 triangle mesh with 20 * 4**level faces, outward
        oriented, vertices on the unit sphere.
    """
    if not 0 <= fraction <= 1 / 3:
        raise ValueError(f"fraction must be in [0, 1/3], got {fraction!r}")
    sphere = icosphere(level)
    F = np.array(sphere.faces)
    uE, _, EF, EI = igl.edge_flaps(F)
    target = int(round(fraction * uE.shape[0]))
    rng = np.random.default_rng(seed)
    used = np.zeros(F.shape[0], dtype=bool)
    flips = np.zeros(0, dtype=np.int64)
    while flips.size < target:
        free = ~used[EF].any(axis=1)
        if not free.any():
            raise ValueError(
                f"only {flips.size} of {uE.shape[0]} edges (fraction "
                f"{flips.size / uE.shape[0]:.3f}) could be flipped without "
                f"conflicts; ask for a smaller fraction than {fraction}")
        priority = np.where(free, rng.random(free.size), -1.0)
        best = np.full(F.shape[0], -1.0)
        np.maximum.at(best, EF[:, 0], priority)
        np.maximum.at(best, EF[:, 1], priority)
        win = np.flatnonzero(free & (priority == best[EF[:, 0]])
                             & (priority == best[EF[:, 1]]))
        win = win[np.argsort(-priority[win])][:target - flips.size]
        used[EF[win]] = True
        flips = np.concatenate([flips, win])
    f0, f1 = EF[flips].T
    a, b = uE[flips].T
    c = F[f0, EI[flips, 0]]
    d = F[f1, EI[flips, 1]]
    F[f0] = np.stack([a, d, c], axis=1)
    F[f1] = np.stack([d, b, c], axis=1)
    return Mesh(sphere.vertices, F)


def _figure_eight(t, perimeter):
    """Lemniscate of Gerono (sin(2s)/2, sin s), at arc-length fractions t.

    Returns the (radial, axial) coordinates of the points at arc length
    ``t * perimeter`` from the double point, t in periods (any real), for the
    curve scaled to the given perimeter.
    """
    s = np.linspace(0.0, 2 * np.pi, 1 << 14)
    curve = np.stack([np.sin(2 * s) / 2, np.sin(s)], axis=1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    s_at = np.interp(np.mod(t, 1.0) * arc[-1], arc, s)
    return perimeter / arc[-1] * np.stack([np.sin(2 * s_at) / 2, np.sin(s_at)], axis=-1)


def torus(R=1.0, r=0.5, n_major=48, n_minor=24, twist=0, cross_section="circle"):
    """Torus swept by a closed cross-section curve around a circle of radius R.

    Vertex (i, j) sits at angle u_i = 2 pi i / n_major around the z axis and
    at arc-length fraction t_ij = (j + 1/4) / n_minor + twist * i / n_major
    along the cross-section, drawn in the (radial, z) half-plane at distance
    R from the axis; the grid is triangulated and closed periodically in
    both directions.

    Parameters
    ----------
    R : float, > r
        Radius of the circle swept by the cross-section's centre.
    r : float, > 0
        Size of the cross-section: its radius for the circle; for the figure
        eight the curve is scaled so that its perimeter is 2 pi r, as the
        circle's (its half-width is then about 0.52 r).
    n_major, n_minor : int, >= 3
        Number of vertices around the big circle and along the cross-section.
    twist : int
        Shear of the parametrisation (u, t) -> (u, t + twist u / 2 pi): the
        cross-section samples turn ``twist`` times around the section while
        going once around the big circle. This re-meshes the **same**
        surface; it cannot change the spin structure (the immersion fixes
        it), so the Dirac and Laplace spectra must not change beyond
        discretisation error. Useful as a control for Fig. 5.
    cross_section : {"circle", "figure8"}
        ``"circle"``: the embedded torus of revolution, oriented outward.
        ``"figure8"``: the lemniscate of Gerono (sin(2s)/2, sin s), lobes
        stacked along z, sampled equally in arc length: an immersed,
        self-intersecting torus (the two sheets cross along the circle of
        double points but share no vertices). Locally it is the same flat
        cylinder of circumference 2 pi r and length 2 pi R as the round
        torus, so the two are approximately isometric for R >> r (their
        Laplace spectra agree) and have the same area 4 pi^2 R r. The
        figure eight has rotation index 0 instead of 1, so the meridian
        carries the other spin structure (periodic instead of antiperiodic
        spinors): the pair of tori of Fig. 5. For R >> r the intrinsic
        Dirac eigenvalues of the figure eight approach +-(k + 1/2) / R,
        while those of the round torus stay above about 1 / (2 r). There is
        no outward side; the faces are oriented consistently, by the same
        rule as the circle's.

    Returns
    -------
    Mesh
        Closed genus-1 triangle mesh with n_major * n_minor vertices and
        2 n_major n_minor faces.

    Notes
    -----
    The quarter-step offset in t keeps the samples off the figure eight's
    double point (t = 0, 1/2), so without twist no two vertices coincide.
    """
    n_major = check_int("n_major", n_major, 3)
    n_minor = check_int("n_minor", n_minor, 3)
    if not isinstance(twist, numbers.Integral):
        raise ValueError(f"twist must be an integer (turns), got {twist!r}")
    if cross_section not in ("circle", "figure8"):
        raise ValueError(f'cross_section must be "circle" or "figure8", '
                         f'got {cross_section!r}')
    if not 0 < r < R:
        raise ValueError(f"need 0 < r < R, got R = {R!r}, r = {r!r}")
    u = 2 * np.pi * np.arange(n_major)[None, :] / n_major
    t = (np.arange(n_minor)[:, None] + 0.25) / n_minor + twist * u / (2 * np.pi)
    if cross_section == "circle":
        section = r * np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], axis=-1)
    else:
        section = _figure_eight(t, 2 * np.pi * r)
    rho = R + section[..., 0]
    V = np.stack([rho * np.cos(u), rho * np.sin(u), section[..., 1]], axis=-1)
    F = _grid_faces(n_major, n_minor, wrap_x=True, wrap_y=True)
    return Mesh(V.reshape(-1, 3), F)


def folded_plane(n=17, folds=2, angle=(np.pi / 2, -np.pi / 3), size=1.0):
    """Square grid in the plane z = 0, folded isometrically along grid lines.

    The flat mesh is the n x n vertex grid on [-size/2, size/2]^2 with every
    cell split along the same diagonal, (x+1, y)-(x, y+1) (libigl's
    triangulated_grid). The fold lines are the grid lines x = const nearest
    to equal spacing, so they consist of mesh edges; the part beyond each
    fold line (larger x) is rotated rigidly about that line. Edge lengths,
    faces and face shapes are exactly those of the flat grid: the
    edge-length-preserving deformation of Fig. 6.

    Parameters
    ----------
    n : int, >= folds + 2
        Vertices per side.
    folds : int, >= 0
        Number of fold lines.
    angle : float or sequence of float, radians
        Fold angle of each fold line, from small to large x; a sequence is
        cycled to length ``folds``, a float used for all. Positive angles lift
        the part beyond the line towards +z, the side the normals point to,
        so the edges of that fold get bending angle -angle; all other edges
        stay flat.
    size : float
        Side length of the square.

    Returns
    -------
    Mesh
        Open triangle mesh (a disk) with n^2 vertices and 2 (n-1)^2 faces,
        normals +z before folding. ``folds=0`` or ``angle=0`` gives the flat
        grid.
    """
    folds = check_int("folds", folds, 0)
    n = check_int("n", n, folds + 2)
    angles = np.resize(np.asarray(angle, dtype=float), folds)
    P, F = igl.triangulated_grid(n, n)
    V = np.column_stack([(P - 0.5) * size, np.zeros(n * n)])
    column = np.arange(n * n) % n
    lines = np.rint(np.arange(1, folds + 1) * (n - 1) / (folds + 1)).astype(int)
    for line, a in zip(lines[::-1], angles[::-1]):
        beyond = column > line
        x0 = V[line, 0]
        dx, dz = V[beyond, 0] - x0, V[beyond, 2]
        V[beyond, 0] = x0 + np.cos(a) * dx - np.sin(a) * dz
        V[beyond, 2] = np.sin(a) * dx + np.cos(a) * dz
    return Mesh(V, F)


def _chords(lines):
    """Validated chords ``(distance, angle)`` of the unit disk as arrays
    (distance (c,), unit normal u (c, 2), unit direction w (c, 2))."""
    lines = np.asarray(lines, dtype=float).reshape(-1, 2) if len(lines) else np.zeros((0, 2))
    if not np.all(np.isfinite(lines)):
        raise ValueError(f"lines must be finite (distance, angle) pairs, got {lines.tolist()}")
    c, a = lines.T
    if np.any((c <= 0) | (c >= 1)):
        raise ValueError("each line's distance from the centre must be in (0, 1) (a chord "
                         f"of the unit disk, the centre on its fixed side), got {c.tolist()}")
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    return c, u, np.stack([-u[:, 1], u[:, 0]], axis=1)


def poisson_patch(spacing=0.1, lines=(), seed=None, oversample=30):
    """Irregular Delaunay triangulation of the unit disk (Figs. 6, 11).

    Vertices: points on the unit circle and on the chords ``lines``, evenly
    spaced at most 1.2 ``spacing`` apart, and random points (uniform
    candidates thinned by dart throwing, :func:`poisson_disk`) at least
    ``spacing`` from every other vertex; faces: their Delaunay triangulation.
    Each chord is a chain of mesh edges: a point at least ``spacing`` from
    both ends of a chord segment of length h < sqrt(2) spacing lies outside
    the circle on that segment as diameter, so the segment is a Gabriel edge,
    hence a Delaunay edge (checked). A mesh to fold along its chords
    (:func:`fold`) without moving any face out of shape. The faces do not
    form a bipartite graph (interior vertices of odd valence close odd
    cycles of faces), unlike those of a triangulated grid.

    Parameters
    ----------
    spacing : float, in (0, 0.5]
        Smallest distance between vertices (the disk has radius 1); about
        2.2 / spacing^2 vertices and twice as many faces.
    lines : sequence of (distance, angle)
        Chords ``{x : x . (cos angle, sin angle) = distance}`` with distance
        in (0, 1); they must not meet inside the disk nor come closer than
        ``spacing`` to each other.
    seed : int or numpy.random.Generator, optional
        Seed for the random points.
    oversample : int, >= 1
        Random candidates per expected vertex.

    Returns
    -------
    Mesh
        Open triangle mesh (a disk) in the plane z = 0, normals +z; the
        vertices on the circle come first (counter-clockwise), then those of
        each chord in turn, then the random ones.

    Raises
    ------
    ValueError
        For a spacing out of range, chords that meet or crowd each other.
    """
    spacing = check_number("spacing", spacing, 0.0, 0.5, closed=(False, True))
    oversample = check_int("oversample", oversample, 1)
    c, u, w = _chords(lines)
    step = 1.2 * spacing
    half = np.sqrt(1 - c ** 2)
    chords = [ci * ui + np.linspace(-h, h, int(np.ceil(2 * h / step)) + 1)[:, None] * wi
              for ci, ui, wi, h in zip(c, u, w, half)]
    ends = np.mod(np.concatenate([np.arctan2(p[[0, -1], 1], p[[0, -1], 0]) for p in chords]
                                 or [[0.0]]), 2 * np.pi)
    ends = np.sort(ends)
    gaps = np.diff(np.append(ends, ends[0] + 2 * np.pi))
    counts = np.maximum(np.ceil(gaps / step).astype(int), 1)
    t = np.concatenate([e + g * np.arange(k) / k for e, g, k in zip(ends, gaps, counts)])
    circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    if chords:
        circle = circle[cKDTree(np.vstack(chords)).query(circle)[0] > 1e-9 * spacing]
    for i, j in zip(*np.triu_indices(len(chords), 1)):
        if cKDTree(chords[i]).query(chords[j])[0].min() < spacing or \
                _segments_cross(chords[i][[0, -1]], chords[j][[0, -1]]):
            raise ValueError(f"lines {i} and {j} meet or come closer than the spacing "
                             f"{spacing:g} inside the disk; move them apart")
    fixed = np.vstack([circle, *chords])
    rng = np.random.default_rng(seed)
    candidates = rng.uniform(-1.0, 1.0, (int(oversample / spacing ** 2), 2))
    candidates = candidates[np.sum(candidates ** 2, axis=1) < 1.0]
    candidates = candidates[cKDTree(fixed).query(candidates)[0] > spacing]
    P = np.vstack([fixed, candidates[poisson_disk(candidates, spacing)]])
    F = Delaunay(P).simplices
    d1, d2 = P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]
    clockwise = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0
    F[clockwise] = F[clockwise, ::-1]
    mesh = Mesh(np.column_stack([P, np.zeros(len(P))]), F)
    _beyond(mesh, c, u)          # every chord a chain of edges
    return mesh


def _segments_cross(p, q):
    """Whether the open segments p (2, 2) and q (2, 2) intersect."""
    def side(a, b, x):
        return np.sign((b[0] - a[0]) * (x[1] - a[1]) - (b[1] - a[1]) * (x[0] - a[0]))
    return (side(*p, q[0]) * side(*p, q[1]) < 0) and (side(*q, p[0]) * side(*q, p[1]) < 0)


def _beyond(mesh, c, u):
    """Vertex masks (c, n) of the sides beyond each line (x . u > c) of a
    flat mesh; ValueError if a face has vertices strictly on both sides."""
    offset = mesh.vertices[:, :2] @ u.T - c                       # (n, c)
    tol = 1e-9 * np.abs(mesh.vertices).max()
    side = np.where(offset > tol, 1, np.where(offset < -tol, -1, 0))
    F = mesh.triangles
    for k in range(c.size):
        s = side[F, k]
        cut = np.flatnonzero((s.max(axis=1) > 0) & (s.min(axis=1) < 0))
        if cut.size:
            raise ValueError(f"line {k} cuts through faces {cut[:5].tolist()} ({cut.size} in "
                             "all): a fold line must be a chain of mesh edges, e.g. the "
                             "lines of poisson_patch(lines=...)")
    return (side > 0).T


def fold(mesh, lines, angles):
    """Fold a flat mesh isometrically along lines made of its edges (Figs. 6, 11).

    The part beyond each line ``{x : x . (cos a, sin a) = distance}`` (the
    side away from the origin) turns rigidly about the line by its fold
    angle, positive angles lifting it towards +z, the side the normals point
    to (the fold's edges then bend by -angle). Folds whose parts are nested
    are applied innermost first, each about its line in the plane, so every
    face moves rigidly and every edge keeps its length to round-off: the
    edge-length preserving deformation of Thm 4.3. Unlike mapping the
    vertices onto a curved surface, which changes the edge lengths, and
    unlike folds along the grid lines of :func:`folded_plane`, the lines may
    run at any angle across an irregular mesh (:func:`poisson_patch`).

    Parameters
    ----------
    mesh : Mesh
        A mesh in the plane z = 0 with every line a chain of its edges.
    lines : sequence of (distance, angle)
        As in :func:`poisson_patch` (distance > 0: the origin stays fixed).
    angles : float or sequence of float, radians
        Fold angle of each line, in (-pi, pi); a float is used for all.

    Returns
    -------
    Mesh
        Same faces, folded vertices.

    Raises
    ------
    ValueError
        For a mesh off the plane z = 0, a line that cuts through faces, lines
        whose parts beyond overlap without nesting (they cross in the mesh),
        or angles of the wrong number or range.
    """
    check_mesh(mesh)
    c, u, w = _chords(lines)
    angles = np.broadcast_to(np.asarray(angles, dtype=float), c.shape)
    if not np.all(np.abs(angles) < np.pi):
        raise ValueError(f"angles must be in (-pi, pi), got {angles.tolist()}")
    V = mesh.vertices.copy()
    if np.abs(V[:, 2]).max() > 1e-12 * np.abs(V).max():
        raise ValueError("fold needs a flat mesh in the plane z = 0")
    beyond = _beyond(mesh, c, u)
    overlap = (beyond.astype(int) @ beyond.T.astype(int))
    size = beyond.sum(axis=1)
    tangled = (overlap > 0) & (overlap < np.minimum(size[:, None], size[None, :]))
    if np.any(tangled):
        i, j = np.argwhere(tangled)[0]
        raise ValueError(f"lines {i} and {j} cross inside the mesh; fold lines must not meet")
    for k in np.argsort(size, kind="stable"):
        axis_point = np.append(c[k] * u[k], 0.0)
        d = V[beyond[k]] - axis_point
        along_u, along_w, up = d @ np.append(u[k], 0.0), d @ np.append(w[k], 0.0), d[:, 2]
        cos, sin = np.cos(angles[k]), np.sin(angles[k])
        V[beyond[k]] = (axis_point + along_w[:, None] * np.append(w[k], 0.0)
                        + (cos * along_u - sin * up)[:, None] * np.append(u[k], 0.0)
                        + (sin * along_u + cos * up)[:, None] * np.array([0.0, 0.0, 1.0]))
    return mesh.with_vertices(V)


def spherical_cap(spacing=0.1, angle=np.pi / 3, seed=None):
    """Irregular triangulation of a cap of the unit sphere (Fig. 3).

    :func:`poisson_patch` (no lines) mapped to the sphere by the azimuthal
    equidistant map: the point at radius r and azimuth t of the unit disk
    goes to polar angle ``r * angle`` and azimuth t. A net that is not
    minimal (H_i > 0 on the faces off the boundary, about A_i): an input of
    :func:`dirac.minimal_surface`. The faces are the disk's Delaunay
    triangles, not the sphere's, so a few edges bend slightly inward.

    Parameters
    ----------
    spacing : float
        Vertex spacing of the disk (on the sphere: up to ``angle`` times it).
    angle : float, in (0, pi)
        Angular radius of the cap (pi / 2: a hemisphere).
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    Mesh
        Open triangle mesh on the unit sphere around the pole (0, 0, 1),
        normals outward (away from the centre).
    """
    angle = check_number("angle", angle, 0.0, np.pi, closed=(False, False))
    disk = poisson_patch(spacing, seed=seed)
    x, y = disk.vertices[:, :2].T
    polar, azimuth = angle * np.hypot(x, y), np.arctan2(y, x)
    V = np.stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                  np.cos(polar)], axis=1)
    return disk.with_vertices(V)


def _bent(V, angle, half_width):
    """Points (x, y, h) of a height field over the plane, the plane bent about
    the y axis: the strip |x| <= half_width onto a cylinder arc of total angle
    2 angle, the rest turned rigidly with it; h along the new normal."""
    x, y, h = V.T
    radius = half_width / angle
    s = np.clip(x, -half_width, half_width)
    t = s / radius
    beyond = x - s
    along = radius * np.sin(t) + beyond * np.cos(t) - h * np.sin(t)
    up = radius * (1 - np.cos(t)) + beyond * np.sin(t) + h * np.cos(t)
    return np.stack([along, y, up], axis=1)


def _conformal_domain(n_u, n_v, u_max, v_max):
    """Grid (u, v) on [-u_max, u_max] x [-v_max, v_max] with its faces,
    counter-clockwise in the (v, u) plane."""
    n_u = check_int("n_u", n_u, 2)
    n_v = check_int("n_v", n_v, 2)
    if not 0 < v_max < np.pi:
        raise ValueError(f"v_max must be in (0, pi) so the patch is a disk, got {v_max!r}")
    if not u_max > 0:
        raise ValueError(f"u_max must be positive, got {u_max!r}")
    u = np.repeat(np.linspace(-u_max, u_max, n_u), n_v)
    v = np.tile(np.linspace(-v_max, v_max, n_v), n_u)
    return u, v, _grid_faces(n_v, n_u)


def catenoid_patch(n_u=21, n_v=41, u_max=1.0, v_max=0.75 * np.pi):
    """Simply connected piece of the catenoid (Fig. 3).

    X(u, v) = (cosh u cos v, cosh u sin v, u) on the grid
    [-u_max, u_max] x [-v_max, v_max] (u along the axis, v the angle), a
    conformal parametrisation with metric cosh^2 u (du^2 + dv^2). With
    v_max < pi the patch does not close up: it is a disk. Its associated
    family is cos(theta) X + sin(theta) X* with X* = :func:`helicoid_patch`
    on the same grid and faces, so that
    ``cat.with_vertices(np.cos(t) * cat.vertices + np.sin(t) * hel.vertices)``
    is the member at angle t, all isometric and minimal.

    Parameters
    ----------
    n_u, n_v : int, >= 2
        Grid vertices along u and v. Equal steps 2 u_max / (n_u - 1) and
        2 v_max / (n_v - 1) give nearly isosceles right triangles.
    u_max : float, > 0
        Half-height of the patch along the axis (the waist radius is 1).
    v_max : float, in (0, pi)
        Half-angle of the patch around the axis.

    Returns
    -------
    Mesh
        Open triangle mesh with n_u n_v vertices, 2 (n_u-1)(n_v-1) faces,
        normals pointing away from the axis, mean curvature 0 in the limit.
    """
    u, v, F = _conformal_domain(n_u, n_v, u_max, v_max)
    V = np.stack([np.cosh(u) * np.cos(v), np.cosh(u) * np.sin(v), u], axis=1)
    return Mesh(V, F)


def helicoid_patch(n_u=21, n_v=41, u_max=1.0, v_max=0.75 * np.pi):
    """Piece of the helicoid conjugate to :func:`catenoid_patch` (Fig. 3).

    X*(u, v) = (sinh u sin v, -sinh u cos v, v), the conjugate minimal
    surface (X_u = X*_v, X_v = -X*_u), on the same grid and with the same
    faces as the catenoid patch; the two are isometric with the same Gauss
    map. Here v is the height along the axis and sinh u the signed distance
    from it.

    Parameters
    ----------
    n_u, n_v : int, >= 2
        Grid vertices along u and v.
    u_max : float, > 0
        The patch spans distances up to sinh(u_max) from the axis.
    v_max : float, in (0, pi)
        The patch spans heights in [-v_max, v_max].

    Returns
    -------
    Mesh
        Open triangle mesh with the vertices and faces indexed as in
        :func:`catenoid_patch`.
    """
    u, v, F = _conformal_domain(n_u, n_v, u_max, v_max)
    V = np.stack([np.sinh(u) * np.sin(v), -np.sinh(u) * np.cos(v), v], axis=1)
    return Mesh(V, F)


def bumpy_plane(n=33, size=2.0, amplitude=0.3, width=0.2, jitter=0.0,
                seed=None, rotation=None, centre=None, bend=0.0):
    """Square height field with one outward and one inward Gaussian bump.

    z = amplitude (g(p - c) - g(p + c)) over [-size/2, size/2]^2, with
    g(p) = exp(-|p|^2 / (2 width^2)) and c = (size/4, 0) by default: the
    bumps are mirror images, intrinsically alike (p -> -p is an isometry,
    since z and -z have the same metric) but of opposite mean curvature with
    the normals pointing to +z (Fig. 12). A second, differently meshed copy
    of the same surface comes from another ``n`` or ``jitter``/``seed``.

    Unbent, the surface is symmetric under the point reflection
    x -> -x, which swaps the bumps; a descriptor that cannot see the
    orientation of space cannot tell them apart there. ``bend`` removes every
    Euclidean symmetry that swaps them while keeping the intrinsic one: the
    halves x > w and x < -w (w = size / 20) turn rigidly about the y axis,
    each by ``bend``, joined by a cylindrical strip |x| <= w, the points
    moved along the strip's normal by their height. The halves keep their
    shape exactly; only the strip is bent, where the bumps have decayed to
    ``exp(-(|c_x| - w)^2 / (2 width^2))`` of their height, so the two bumps
    stay isometric up to the strip's curvature (bend / w) times that
    height. With ``centre`` off the x axis the mirror y -> -y goes too.

    Parameters
    ----------
    n : int, >= 2
        Vertices per side of the parameter grid (triangulated as in
        :func:`folded_plane`).
    size : float
        Side length of the square.
    amplitude, width : float
        Height and standard deviation of the bumps.
    jitter : float, in [0, 1/4)
        Interior grid vertices move in the parameter plane by independent
        uniform offsets in [-jitter h, jitter h]^2, h = size / (n - 1),
        before the lift to the height field; the bound keeps every
        triangle positively oriented. Boundary vertices stay.
    seed : int or numpy.random.Generator, optional
        Seed for the jitter.
    rotation : (3, 3) array_like, optional
        Rotation matrix applied to the vertices at the end.
    centre : (2,) array_like, optional
        Centre c of the outward bump (the inward one is at -c); default
        (size / 4, 0).
    bend : float, in (-pi/2, pi/2)
        Angle (radians) by which each half turns about the y axis, upwards
        (towards the normals) for positive values: a valley; 0 keeps the
        square flat.

    Returns
    -------
    Mesh
        Open triangle mesh with n^2 vertices and 2 (n-1)^2 faces, normals
        towards +z before the bend and the rotation.
    """
    n = check_int("n", n, 2)
    if not 0 <= jitter < 0.25:
        raise ValueError(f"jitter must be in [0, 1/4), got {jitter!r}")
    bend = check_number("bend", bend, -np.pi / 2, np.pi / 2, closed=(False, False))
    c = np.array([size / 4, 0.0]) if centre is None else np.asarray(centre, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be a finite (2,) point, got {centre!r}")
    P, F = igl.triangulated_grid(n, n)
    P = (P - 0.5) * size
    column, row = np.arange(n * n) % n, np.arange(n * n) // n
    inner = (column > 0) & (column < n - 1) & (row > 0) & (row < n - 1)
    offset = np.random.default_rng(seed).uniform(-jitter, jitter, (inner.sum(), 2))
    P[inner] += offset * size / (n - 1)
    outward = np.exp(-np.sum((P - c) ** 2, axis=1) / (2 * width ** 2))
    inward = np.exp(-np.sum((P + c) ** 2, axis=1) / (2 * width ** 2))
    V = np.column_stack([P, amplitude * (outward - inward)])
    if bend:
        V = _bent(V, bend, size / 20)
    if rotation is not None:
        Q = np.asarray(rotation, dtype=float)
        if Q.shape != (3, 3) or not np.allclose(Q @ Q.T, np.eye(3), atol=1e-9) \
                or np.linalg.det(Q) < 0:
            raise ValueError("rotation must be a (3, 3) rotation matrix "
                             "(orthogonal, determinant +1)")
        V = V @ Q.T
    return Mesh(V, F)
