//! A structure given as a closed triangle mesh (an STL file): a hull from the lines plan, a
//! platform leg, anything the parametric shapes do not cover.
//!
//! The exact-surface contact needs a signed distance and an outward normal at any point. Both
//! come from the closest point on the mesh, found through a bounding-volume hierarchy (median
//! split on the longest axis, at most [`LEAF_TRIANGLES`] triangles a leaf). The sign is that
//! of (p − q)·n with n the angle-weighted pseudo-normal of the feature (face, edge or vertex)
//! holding the closest point q: Bærentzen & Aanæs (2005) prove this sign correct for any point
//! of a closed, consistently oriented mesh, which a plain face normal is not near edges and
//! corners. So the mesh must be closed (every edge shared by exactly two triangles, traversed
//! in opposite directions); an open or inconsistently oriented mesh is refused with the count
//! and the first offending edge. A mesh wound inward (negative volume) is turned outward.

use super::Geometry;
use glam::DVec3;
use std::collections::HashMap;

/// Triangles per BVH leaf.
pub const LEAF_TRIANGLES: usize = 4;

/// What is wrong with a mesh file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("cannot read it: {0}")]
    Read(String),
    #[error("not an STL file: {0}")]
    Format(String),
    #[error("it has no triangles of non-zero area")]
    Empty,
    #[error(
        "the mesh is not closed: {count} edges are not shared by exactly two triangles (the first \
         between vertices at {a:?} and {b:?} m); close it (a hull open at its aft cut or deck \
         needs a face there)"
    )]
    Open {
        count: usize,
        a: [f64; 3],
        b: [f64; 3],
    },
    #[error(
        "the triangles are not consistently oriented: {count} edges are traversed in the same \
         direction by both their triangles (the first between vertices at {a:?} and {b:?} m)"
    )]
    Orientation {
        count: usize,
        a: [f64; 3],
        b: [f64; 3],
    },
    #[error("a coordinate is not finite")]
    NotFinite,
}

/// Reads an STL file, binary or ASCII, into its triangles' corners (as written, no welding).
pub fn read_stl(bytes: &[u8]) -> Result<Vec<[DVec3; 3]>, MeshError> {
    // A binary file is exactly 84 + 50 n bytes for the n its header gives; an ASCII file starts
    // with "solid" (some binary exporters write "solid" into the header too, so the size
    // decides first).
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let f = |o: usize| {
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
            };
            return Ok((0..n)
                .map(|t| {
                    let base = 84 + 50 * t + 12; // skip the stored normal
                    std::array::from_fn(|v| {
                        let o = base + 12 * v;
                        DVec3::new(f(o), f(o + 4), f(o + 8))
                    })
                })
                .collect());
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        MeshError::Format(format!(
            "{} bytes, neither a binary STL (84 + 50 bytes a triangle) nor ASCII text",
            bytes.len()
        ))
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err(MeshError::Format(
            "an ASCII STL starts with `solid`, a binary one is 84 + 50 bytes a triangle".into(),
        ));
    }
    let mut corners = Vec::new();
    let mut words = text.split_ascii_whitespace();
    while let Some(w) = words.next() {
        if w == "vertex" {
            let mut c = [0.0; 3];
            for x in &mut c {
                let tok = words.next().unwrap_or("");
                *x = tok
                    .parse()
                    .map_err(|_| MeshError::Format(format!("`vertex` followed by `{tok}`")))?;
            }
            corners.push(DVec3::from_array(c));
        }
    }
    if corners.len() % 3 != 0 {
        return Err(MeshError::Format(format!(
            "{} vertices, not three a facet",
            corners.len()
        )));
    }
    Ok(corners.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Writes triangles as a binary STL (for exporting a shape, and for tests).
pub fn write_binary_stl(triangles: &[[DVec3; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * triangles.len());
    let mut header = [b' '; 80];
    header[..11].copy_from_slice(b"icepd mesh ");
    out.extend_from_slice(&header);
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        for v in std::iter::once(n).chain(t.iter().copied()) {
            for c in v.to_array() {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

#[derive(Debug, Clone, PartialEq)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle in `order`; inner: index of the second child (the first follows).
    first_or_right: u32,
    /// Leaf: number of triangles; inner: 0.
    count: u32,
}

/// Which feature of a triangle holds the closest point: its face, an edge (0: v0v1, 1: v1v2,
/// 2: v2v0) or a vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Feature {
    Face,
    Edge(usize),
    Vertex(usize),
}

/// A closed, outward-oriented triangle mesh with its BVH and pseudo-normals (body frame, m).
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    face_normals: Vec<DVec3>,
    /// Per triangle, the pseudo-normal of each edge (the sum of its two faces' normals).
    edge_normals: Vec<[DVec3; 3]>,
    /// Angle-weighted vertex pseudo-normals.
    vertex_normals: Vec<DVec3>,
    nodes: Vec<Node>,
    /// Triangles in BVH order.
    order: Vec<u32>,
    volume: f64,
    area: f64,
    flipped: bool,
}

impl TriMesh {
    /// Builds the mesh from triangle corners: welds coincident corners (within 10⁻⁹ of the
    /// box's diagonal), drops triangles of zero area, checks that the mesh is closed and
    /// consistently oriented, and turns it outward if its volume is negative.
    pub fn new(corners: &[[DVec3; 3]]) -> Result<TriMesh, MeshError> {
        if corners.iter().flatten().any(|v| !v.is_finite()) {
            return Err(MeshError::NotFinite);
        }
        let (lo, hi) = corners
            .iter()
            .flatten()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        if corners.is_empty() {
            return Err(MeshError::Empty);
        }
        let tol = 1e-9 * (hi - lo).length().max(1e-300);
        let mut index: HashMap<[i64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut triangles = Vec::with_capacity(corners.len());
        for tri in corners {
            let ids = tri.map(|v| {
                let key = ((v - lo) / tol).round().as_i64vec3().to_array();
                *index.entry(key).or_insert_with(|| {
                    vertices.push(v);
                    (vertices.len() - 1) as u32
                })
            });
            let [a, b, c] = ids.map(|i| vertices[i as usize]);
            if ids[0] != ids[1]
                && ids[1] != ids[2]
                && ids[2] != ids[0]
                && (b - a).cross(c - a).length() > 0.0
            {
                triangles.push(ids);
            }
        }
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        // Every undirected edge must have exactly two triangles, one each way.
        let mut edges: HashMap<(u32, u32), [i32; 2]> = HashMap::new();
        for tri in &triangles {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let e = edges.entry((a.min(b), a.max(b))).or_insert([0, 0]);
                e[usize::from(a > b)] += 1;
            }
        }
        let at = |(a, b): (u32, u32)| {
            (
                vertices[a as usize].to_array(),
                vertices[b as usize].to_array(),
            )
        };
        let mut sorted: Vec<_> = edges.iter().collect();
        sorted.sort_by_key(|(k, _)| **k);
        let open: Vec<_> = sorted
            .iter()
            .filter(|(_, n)| n[0] + n[1] != 2)
            .map(|(k, _)| **k)
            .collect();
        if let Some(&first) = open.first() {
            let (a, b) = at(first);
            return Err(MeshError::Open {
                count: open.len(),
                a,
                b,
            });
        }
        let same: Vec<_> = sorted
            .iter()
            .filter(|(_, n)| n[0] != 1)
            .map(|(k, _)| **k)
            .collect();
        if let Some(&first) = same.first() {
            let (a, b) = at(first);
            return Err(MeshError::Orientation {
                count: same.len(),
                a,
                b,
            });
        }
        let signed_volume = |tris: &[[u32; 3]]| -> f64 {
            tris.iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| vertices[i as usize]);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum()
        };
        let mut volume = signed_volume(&triangles);
        let flipped = volume < 0.0;
        if flipped {
            triangles.iter_mut().for_each(|t| t.swap(1, 2));
            volume = -volume;
        }
        let mut mesh = TriMesh {
            vertices,
            triangles,
            face_normals: Vec::new(),
            edge_normals: Vec::new(),
            vertex_normals: Vec::new(),
            nodes: Vec::new(),
            order: Vec::new(),
            volume,
            area: 0.0,
            flipped,
        };
        mesh.pseudo_normals();
        mesh.build_bvh();
        Ok(mesh)
    }

    fn corners(&self, t: usize) -> [DVec3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    fn pseudo_normals(&mut self) {
        let nt = self.triangles.len();
        self.face_normals = (0..nt)
            .map(|t| {
                let [a, b, c] = self.corners(t);
                (b - a).cross(c - a).normalize()
            })
            .collect();
        self.area = (0..nt)
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum();
        let mut edge_sum: HashMap<(u32, u32), DVec3> = HashMap::new();
        let mut vertex = vec![DVec3::ZERO; self.vertices.len()];
        for t in 0..nt {
            let tri = self.triangles[t];
            let p = self.corners(t);
            let n = self.face_normals[t];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                *edge_sum.entry((a.min(b), a.max(b))).or_insert(DVec3::ZERO) += n;
                // The angle at corner k weights the face's normal at that vertex.
                let u = (p[(k + 1) % 3] - p[k]).normalize();
                let v = (p[(k + 2) % 3] - p[k]).normalize();
                vertex[tri[k] as usize] += u.dot(v).clamp(-1.0, 1.0).acos() * n;
            }
        }
        self.edge_normals = self
            .triangles
            .iter()
            .map(|tri| {
                std::array::from_fn(|k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    edge_sum[&(a.min(b), a.max(b))].normalize_or_zero()
                })
            })
            .collect();
        self.vertex_normals = vertex.into_iter().map(|v| v.normalize_or_zero()).collect();
    }

    fn build_bvh(&mut self) {
        let centroid: Vec<DVec3> = (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                (a + b + c) / 3.0
            })
            .collect();
        self.order = (0..self.triangles.len() as u32).collect();
        self.nodes.clear();
        let mut order = std::mem::take(&mut self.order);
        self.build_node(&mut order, 0, &centroid);
        self.order = order;
    }

    /// Builds the node over `order[..]` (starting at `first` in the full order) and returns
    /// its index.
    fn build_node(&mut self, order: &mut [u32], first: usize, centroid: &[DVec3]) -> usize {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &t in order.iter() {
            for v in self.corners(t as usize) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let me = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            first_or_right: first as u32,
            count: order.len() as u32,
        });
        if order.len() <= LEAF_TRIANGLES {
            return me;
        }
        let (clo, chi) = order
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &t| {
                (l.min(centroid[t as usize]), h.max(centroid[t as usize]))
            });
        let e = chi - clo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |a, b| {
            centroid[*a as usize][axis]
                .total_cmp(&centroid[*b as usize][axis])
                .then(a.cmp(b))
        });
        let (left, right) = order.split_at_mut(mid);
        self.build_node(left, first, centroid);
        let r = self.build_node(right, first + mid, centroid);
        self.nodes[me].first_or_right = r as u32;
        self.nodes[me].count = 0;
        me
    }

    /// The closest point of the mesh to `p`, the triangle and the feature holding it.
    fn closest(&self, p: DVec3) -> (DVec3, usize, Feature) {
        let mut best = (f64::INFINITY, DVec3::ZERO, 0usize, Feature::Face);
        let mut stack = Vec::with_capacity(64);
        stack.push(0usize);
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            if box_distance2(p, node.lo, node.hi) >= best.0 {
                continue;
            }
            if node.count > 0 {
                let first = node.first_or_right as usize;
                for &t in &self.order[first..first + node.count as usize] {
                    let (q, f) = closest_on_triangle(p, self.corners(t as usize));
                    let d2 = (p - q).length_squared();
                    if d2 < best.0 || (d2 == best.0 && (t as usize) < best.2) {
                        best = (d2, q, t as usize, f);
                    }
                }
            } else {
                let (a, b) = (n + 1, node.first_or_right as usize);
                let da = box_distance2(p, self.nodes[a].lo, self.nodes[a].hi);
                let db = box_distance2(p, self.nodes[b].lo, self.nodes[b].hi);
                // The nearer child is searched first.
                if da <= db {
                    stack.push(b);
                    stack.push(a);
                } else {
                    stack.push(a);
                    stack.push(b);
                }
            }
        }
        (best.1, best.2, best.3)
    }

    fn pseudo_normal(&self, t: usize, f: Feature) -> DVec3 {
        match f {
            Feature::Face => self.face_normals[t],
            Feature::Edge(k) => self.edge_normals[t][k],
            Feature::Vertex(k) => self.vertex_normals[self.triangles[t][k] as usize],
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    /// Enclosed volume (m³).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// Surface area (m²).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The bounding box's corners (m), as arrays (for callers without glam).
    pub fn bounding_box_m(&self) -> ([f64; 3], [f64; 3]) {
        let (lo, hi) = self.bounding_box();
        (lo.to_array(), hi.to_array())
    }

    /// Whether the file's triangles were wound inward and have been turned outward.
    pub fn was_flipped(&self) -> bool {
        self.flipped
    }

    /// The triangles' corners, outward-oriented.
    pub fn triangles(&self) -> Vec<[DVec3; 3]> {
        (0..self.triangles.len()).map(|t| self.corners(t)).collect()
    }
}

/// A mesh as a structure: the mesh and the waterline entrance length the engaged window uses.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshBody {
    pub mesh: TriMesh,
    /// Length from the foremost point aft over which the waterline reaches its full breadth
    /// (m): as given, else the mesh's length along x.
    pub waterline_entrance_m: f64,
}

impl MeshBody {
    pub fn new(mesh: TriMesh, waterline_entrance_m: Option<f64>) -> MeshBody {
        let (lo, hi) = mesh.bounding_box();
        MeshBody {
            waterline_entrance_m: waterline_entrance_m.unwrap_or(hi.x - lo.x),
            mesh,
        }
    }
}

/// Cuts a triangle into cells at most `size` across, strips parallel to its longest edge,
/// each cut along that edge, and pushes each cell's candidate: a point inside the cell (on its
/// mid-line, halfway up its height there) and the cell's exact area.
fn cell_candidates(corners: [DVec3; 3], size: f64, out: &mut Vec<(DVec3, f64)>) {
    let [p0, p1, p2] = corners;
    let (a, b, c) = [(p0, p1, p2), (p1, p2, p0), (p2, p0, p1)]
        .into_iter()
        .max_by(|x, y| {
            (x.1 - x.0)
                .length_squared()
                .total_cmp(&(y.1 - y.0).length_squared())
        })
        .expect("three edges");
    // The triangle's own coordinates: x along the longest edge from a, y towards the apex,
    // which stands at x = foot (on that edge, 0 ≤ foot ≤ length), y = height.
    let length = (b - a).length();
    let along = (b - a) / length;
    let foot = (c - a).dot(along).clamp(0.0, length);
    let up = c - a - along * foot;
    let height = up.length();
    let up = up / height;
    // The triangle's top at x; its two sides are the lines from (0, 0) and (length, 0) to the
    // apex.
    let left = |y: f64| foot * y / height;
    let right = |y: f64| length - (length - foot) * y / height;
    let top = |x: f64| {
        if x < foot {
            height * x / foot
        } else if x > foot {
            height * (length - x) / (length - foot)
        } else {
            height
        }
    };
    let strips = ((height / size).ceil() as usize).max(1);
    let strip = height / strips as f64;
    for j in 0..strips {
        let (y0, y1) = (j as f64 * strip, (j + 1) as f64 * strip);
        let part = |x: f64| top(x).min(y1) - y0;
        let (x0, x1) = (left(y0), right(y0));
        let cells = (((x1 - x0) / size).ceil() as usize).max(1);
        let width = (x1 - x0) / cells as f64;
        for i in 0..cells {
            let (xa, xb) = (x0 + i as f64 * width, x0 + (i + 1) as f64 * width);
            // part(x) is linear between its kinks (the apex, and where the top meets y1):
            // the trapezoid rule between them is exact.
            let mut xs = vec![xa, xb];
            xs.extend(
                [foot, left(y1), right(y1)]
                    .into_iter()
                    .filter(|&x| x > xa && x < xb),
            );
            xs.sort_by(f64::total_cmp);
            let cell_area: f64 = xs
                .windows(2)
                .map(|w| 0.5 * (w[1] - w[0]) * (part(w[0]) + part(w[1])))
                .sum();
            if cell_area > 0.0 {
                let x = 0.5 * (xa + xb);
                out.push((a + along * x + up * (y0 + 0.5 * part(x)), cell_area));
            }
        }
    }
}

/// Gathers area-carrying candidate points into cubes of side `spacing` (the grid from
/// `origin`) and keeps about one per spacing² of area: each cube in raster order owes its area
/// / spacing² points plus the fraction carried from the cubes before it. A cube takes its
/// candidates in order of distance from its area centroid, skipping any closer than
/// spacing / 2 to a point already taken (in it or in the cubes around it); if all are that
/// close, the one farthest from them. So the points keep apart where a surface crosses the
/// cubes' faces.
fn thin_out(candidates: Vec<(DVec3, f64)>, spacing: f64, origin: DVec3) -> Vec<DVec3> {
    type Cube = [i64; 3];
    let cube_of = |p: DVec3| ((p - origin) / spacing).floor().as_i64vec3().to_array();
    let raster = |k: Cube| (k[2], k[1], k[0]);
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by_key(|&i| raster(cube_of(candidates[i].0)));
    let mut taken: HashMap<Cube, Vec<DVec3>> = HashMap::new();
    let mut out = Vec::new();
    let mut owed = 0.5;
    let min_apart2 = 0.25 * spacing * spacing;
    let mut start = 0;
    while start < order.len() {
        let here = cube_of(candidates[order[start]].0);
        let end = start
            + order[start..]
                .iter()
                .position(|&i| cube_of(candidates[i].0) != here)
                .unwrap_or(order.len() - start);
        let mut cube: Vec<(DVec3, f64)> =
            order[start..end].iter().map(|&i| candidates[i]).collect();
        start = end;
        let area: f64 = cube.iter().map(|c| c.1).sum();
        owed += area / (spacing * spacing);
        let k = (owed.floor() as usize).min(cube.len());
        owed -= owed.floor();
        if k == 0 {
            continue;
        }
        let centroid = cube.iter().map(|c| c.0 * c.1).sum::<DVec3>() / area;
        cube.sort_by(|p, q| {
            (p.0 - centroid)
                .length_squared()
                .total_cmp(&(q.0 - centroid).length_squared())
        });
        for _ in 0..k {
            let nearest_taken = |p: DVec3, taken: &HashMap<Cube, Vec<DVec3>>| {
                let mut best = f64::INFINITY;
                for d in 0..27 {
                    let k = [
                        here[0] + d % 3 - 1,
                        here[1] + (d / 3) % 3 - 1,
                        here[2] + d / 9 - 1,
                    ];
                    for q in taken.get(&k).into_iter().flatten() {
                        best = best.min((*q - p).length_squared());
                    }
                }
                best
            };
            let pick = cube
                .iter()
                .map(|c| c.0)
                .find(|p| nearest_taken(*p, &taken) >= min_apart2)
                .unwrap_or_else(|| {
                    cube.iter()
                        .map(|c| c.0)
                        .max_by(|p, q| {
                            nearest_taken(*p, &taken).total_cmp(&nearest_taken(*q, &taken))
                        })
                        .expect("a cube has a candidate")
                });
            taken.entry(here).or_default().push(pick);
            out.push(pick);
        }
    }
    out
}

/// A vertical prism of `sides` faces around the z axis, its corners on the circle of radius r,
/// its caps at z = ±height/2: long slivers on its sides, fans of slivers on its caps (a CAD
/// cylinder).
pub fn prism(r: f64, height: f64, sides: usize) -> Vec<[DVec3; 3]> {
    let c = |k: usize, z: f64| {
        let a = std::f64::consts::TAU * (k % sides) as f64 / sides as f64;
        DVec3::new(r * a.cos(), r * a.sin(), z)
    };
    let (zb, zt) = (-0.5 * height, 0.5 * height);
    let mut t = Vec::new();
    for k in 0..sides {
        let (b0, b1, t0, t1) = (c(k, zb), c(k + 1, zb), c(k, zt), c(k + 1, zt));
        t.push([b0, b1, t1]);
        t.push([b0, t1, t0]);
        t.push([DVec3::new(0.0, 0.0, zb), b1, b0]);
        t.push([DVec3::new(0.0, 0.0, zt), t0, t1]);
    }
    t
}

/// An icosphere: the icosahedron's faces split `levels` times, corners pushed onto the
/// sphere of radius r.
pub fn icosphere(r: f64, levels: usize) -> Vec<[DVec3; 3]> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| DVec3::from_array(*p).normalize())
    .collect();
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[DVec3; 3]> = f.iter().map(|t| t.map(|i| v[i])).collect();
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (
                    (a + b).normalize(),
                    (b + c).normalize(),
                    (c + a).normalize(),
                );
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    tris.into_iter().map(|t| t.map(|p| p * r)).collect()
}

/// The 12 triangles of the box [lo, hi], outward.
pub fn box_triangles(lo: DVec3, hi: DVec3) -> Vec<[DVec3; 3]> {
    let c = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    // Quads (counter-clockwise seen from outside).
    let quads = [
        [0, 2, 3, 1], // z = lo
        [4, 5, 7, 6], // z = hi
        [0, 1, 5, 4], // y = lo
        [2, 6, 7, 3], // y = hi
        [0, 4, 6, 2], // x = lo
        [1, 3, 7, 5], // x = hi
    ];
    quads
        .iter()
        .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
        .collect()
}

fn box_distance2(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - p).max(DVec3::ZERO).max(p - hi);
    d.length_squared()
}

/// Closest point on triangle `[a, b, c]` to `p` (Ericson, *Real-Time Collision Detection*,
/// 5.1.5), and the feature that holds it.
fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> (DVec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

impl Geometry for TriMesh {
    fn signed_distance(&self, p: DVec3) -> f64 {
        self.distance_and_normal(p).0
    }

    fn outward_normal(&self, p: DVec3) -> DVec3 {
        self.distance_and_normal(p).1
    }

    /// One closest-point query gives both: d = ±|p − q| with the pseudo-normal's sign, and the
    /// normal (p − q)/d, the distance's gradient (the pseudo-normal on the surface itself).
    fn distance_and_normal(&self, p: DVec3) -> (f64, DVec3) {
        let (q, t, f) = self.closest(p);
        let n = self.pseudo_normal(t, f);
        let r = p - q;
        let sign = if r.dot(n) < 0.0 { -1.0 } else { 1.0 };
        let d = r.length();
        let normal = if d > 1e-12 * (1.0 + p.length()) {
            r * (sign / d)
        } else {
            n
        };
        (sign * d, normal)
    }

    /// About one point per spacing² of area, the density of the other shapes, however the
    /// faces are cut: CAD meshes bring long slivers, fans and triangles far smaller than
    /// spacing², and each point stands for spacing² of hull in the particle contact. Every
    /// triangle is cut into cells at most spacing / 4 across, each a candidate point carrying
    /// its area ([`cell_candidates`]); the candidates are gathered into cubes of side
    /// spacing, from half a spacing below the mesh's box, and thinned to area / spacing²
    /// points per cube, at least spacing / 2 apart ([`thin_out`]). So a face gives the same
    /// points to within a cube whatever its triangles, and an axis-aligned face one point per
    /// cube. On the test meshes (a box cut into 12 to 76,800 triangles, 192- and 1000-sided
    /// prisms, icospheres) the density is 1.000 per spacing² and no point of the surface is
    /// more than 1.15 spacing from a point.
    ///
    /// Every point lies inside its triangle, so neighbouring triangles never give the same
    /// point. Deterministic.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        assert!(
            spacing.is_finite() && spacing > 0.0,
            "surface spacing must be positive, got {spacing}"
        );
        let mut candidates = Vec::new();
        for t in 0..self.triangles.len() {
            cell_candidates(self.corners(t), 0.25 * spacing, &mut candidates);
        }
        let (lo, _) = self.bounding_box();
        thin_out(candidates, spacing, lo - DVec3::splat(0.5 * spacing))
    }

    fn bounding_box(&self) -> (DVec3, DVec3) {
        (self.nodes[0].lo, self.nodes[0].hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_sdf(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
        let c = 0.5 * (lo + hi);
        let h = 0.5 * (hi - lo);
        let q = (p - c).abs() - h;
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
    }

    /// A small deterministic generator for test points.
    fn points(n: usize, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| lo + (hi - lo) * DVec3::new(next(), next(), next()))
            .collect()
    }

    #[test]
    fn a_box_mesh_has_the_box_s_exact_signed_distance() {
        let (lo, hi) = (DVec3::new(-1.0, -0.5, -2.0), DVec3::new(2.0, 0.5, 1.0));
        let m = TriMesh::new(&box_triangles(lo, hi)).unwrap();
        assert_eq!((m.triangle_count(), m.vertex_count()), (12, 8));
        assert!((m.volume() - 9.0).abs() < 1e-12, "{}", m.volume());
        assert!((m.area() - 2.0 * (3.0 + 9.0 + 3.0)).abs() < 1e-12);
        assert!(!m.was_flipped());
        assert_eq!(m.bounding_box(), (lo, hi));
        for p in points(2000, lo - 1.5, hi + 1.5) {
            let (d, n) = m.distance_and_normal(p);
            let want = box_sdf(p, lo, hi);
            assert!((d - want).abs() < 1e-12, "{p}: {d} vs {want}");
            // The normal is the distance's gradient: a small step along it moves d by the step.
            let h = 1e-6;
            let moved = box_sdf(p + n * h, lo, hi) - want;
            assert!((moved - h).abs() < 1e-9, "{p}: normal {n}, moved {moved}");
        }
        // On the surface: the face normal.
        let (d, n) = m.distance_and_normal(DVec3::new(0.3, 0.5, 0.2));
        assert!(
            d.abs() < 1e-12 && (n - DVec3::Y).length() < 1e-12,
            "{d} {n}"
        );
    }

    #[test]
    fn an_inward_mesh_is_turned_outward_and_open_or_twisted_ones_are_refused() {
        let (lo, hi) = (DVec3::ZERO, DVec3::ONE);
        let inward: Vec<_> = box_triangles(lo, hi)
            .into_iter()
            .map(|[a, b, c]| [a, c, b])
            .collect();
        let m = TriMesh::new(&inward).unwrap();
        assert!(m.was_flipped());
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert!(m.signed_distance(DVec3::splat(0.5)) < 0.0);
        assert!((m.signed_distance(DVec3::new(2.0, 0.5, 0.5)) - 1.0).abs() < 1e-12);

        let mut open = box_triangles(lo, hi);
        open.pop();
        match TriMesh::new(&open) {
            Err(MeshError::Open { count: 3, .. }) => {}
            other => panic!("{other:?}"),
        }
        let mut twisted = box_triangles(lo, hi);
        let [a, b, c] = twisted[0];
        twisted[0] = [a, c, b];
        match TriMesh::new(&twisted) {
            Err(MeshError::Orientation { count: 3, .. }) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(TriMesh::new(&[]), Err(MeshError::Empty));
        let mut nan = box_triangles(lo, hi);
        nan[3][1].x = f64::NAN;
        assert_eq!(TriMesh::new(&nan), Err(MeshError::NotFinite));
    }

    #[test]
    fn an_icosphere_is_a_sphere_to_within_its_sagitta_with_the_right_sign_everywhere() {
        let r = 2.0;
        let m = TriMesh::new(&icosphere(r, 4)).unwrap();
        assert_eq!(m.triangle_count(), 20 * 4usize.pow(4));
        // The largest gap between a flat face and the sphere: r (1 − cos θ), θ the angle the
        // largest face's circumradius subtends at the centre.
        let circumradius = m
            .triangles()
            .iter()
            .map(|&[a, b, c]| {
                let (x, y, z) = ((b - c).length(), (c - a).length(), (a - b).length());
                x * y * z / (4.0 * 0.5 * (b - a).cross(c - a).length())
            })
            .fold(0.0, f64::max);
        let sagitta = r * (1.0 - (circumradius / r).asin().cos());
        assert!(sagitta < 2e-3 * r, "{sagitta}");
        for p in points(3000, DVec3::splat(-3.0), DVec3::splat(3.0)) {
            let (d, n) = m.distance_and_normal(p);
            let want = p.length() - r;
            assert!((d - want).abs() <= sagitta, "{p}: {d} vs {want}");
            if want.abs() > sagitta {
                assert_eq!(d.signum(), want.signum(), "{p}");
                assert!(n.dot(p.normalize()) > 0.99, "{p}: normal {n}");
            }
        }
        // Volume and area approach the sphere's from below.
        let (v, a) = (
            4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
            4.0 * std::f64::consts::PI * r * r,
        );
        assert!(m.volume() < v && m.volume() > 0.99 * v, "{}", m.volume());
        assert!(m.area() < a && m.area() > 0.99 * a, "{}", m.area());
    }

    #[test]
    fn points_next_to_edges_and_corners_get_the_right_sign() {
        // Just off the box's edges and corners, inside and out: where a face normal alone
        // gives the wrong sign for one of the two faces.
        let (lo, hi) = (DVec3::ZERO, DVec3::ONE);
        let m = TriMesh::new(&box_triangles(lo, hi)).unwrap();
        let e = 1e-7;
        for p in [
            DVec3::new(1.0 + e, 1.0 + e, 0.5),
            DVec3::new(1.0 - e, 1.0 - e, 0.5),
            DVec3::new(1.0 + e, 1.0 + e, 1.0 + e),
            DVec3::new(1.0 - e, 1.0 - e, 1.0 - e),
            DVec3::new(-e, 0.5, -e),
            DVec3::new(e, 0.5, e),
        ] {
            let want = box_sdf(p, lo, hi);
            let d = m.signed_distance(p);
            assert!((d - want).abs() < 1e-12, "{p}: {d} vs {want}");
        }
    }

    #[test]
    fn binary_and_ascii_stl_read_back_the_same_mesh() {
        let tris = box_triangles(DVec3::new(-1.0, -2.0, -3.0), DVec3::new(1.0, 2.0, 0.5));
        let bin = write_binary_stl(&tris);
        assert_eq!(bin.len(), 84 + 50 * 12);
        let back = read_stl(&bin).unwrap();
        assert_eq!(back, tris, "binary (the coordinates are exact in f32)");
        let mut ascii = String::from("solid cube\n");
        for t in &tris {
            ascii.push_str("  facet normal 0 0 0\n    outer loop\n");
            for v in t {
                ascii.push_str(&format!("      vertex {} {} {}\n", v.x, v.y, v.z));
            }
            ascii.push_str("    endloop\n  endfacet\n");
        }
        ascii.push_str("endsolid cube\n");
        assert_eq!(read_stl(ascii.as_bytes()).unwrap(), tris);
        assert!(matches!(
            read_stl(b"solid x\n vertex 1 2 oops\n"),
            Err(MeshError::Format(_))
        ));
        assert!(matches!(read_stl(b"hello"), Err(MeshError::Format(_))));
        assert!(matches!(read_stl(&[0xff; 90]), Err(MeshError::Format(_))));
    }

    #[test]
    fn surface_points_cover_the_faces_at_the_spacing() {
        let (lo, hi) = (DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0));
        let m = TriMesh::new(&box_triangles(lo, hi)).unwrap();
        let s = 0.1;
        let pts = m.surface_points(s);
        // On the surface, one per spacing²: the faces lie on the cubes' mid-planes, so each
        // cube of the 10 m² takes one point.
        assert!(pts.iter().all(|p| m.signed_distance(*p).abs() < 1e-12));
        assert_eq!(pts.len(), 1000);
        // No point twice.
        let mut keys: Vec<[i64; 3]> = pts
            .iter()
            .map(|p| (*p * 1e9).round().as_i64vec3().to_array())
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), pts.len());
        // The cells' areas add up to the triangle's, slivers included.
        for corners in [
            [DVec3::ZERO, DVec3::X * 4.0, DVec3::new(3.9, 0.01, 0.0)],
            [DVec3::ZERO, DVec3::X * 0.01, DVec3::new(0.002, 0.003, 0.0)],
            [
                DVec3::ZERO,
                DVec3::new(1.0, 0.2, 0.3),
                DVec3::new(0.1, 0.9, -0.4),
            ],
        ] {
            let mut cells = Vec::new();
            cell_candidates(corners, 0.025, &mut cells);
            let [a, b, c] = corners;
            let area = 0.5 * (b - a).cross(c - a).length();
            let sum: f64 = cells.iter().map(|c| c.1).sum();
            assert!((sum / area - 1.0).abs() < 1e-12, "{sum} vs {area}");
        }
    }

    /// A box with each face cut into m × m cells of two triangles each.
    fn fine_box(lo: DVec3, hi: DVec3, m: usize) -> Vec<[DVec3; 3]> {
        let mut out = Vec::new();
        for [a, b, c, d] in box_triangles(lo, hi)
            .chunks(2)
            .map(|q| [q[0][0], q[0][1], q[0][2], q[1][2]])
        {
            // Each face comes as two triangles (a, b, c) and (a, c, d) of the quad a b c d.
            let at = |i: usize, j: usize| {
                let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                a + (b - a) * u + (d - a) * v + (c - d - b + a) * (u * v)
            };
            for i in 0..m {
                for j in 0..m {
                    out.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    out.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
        }
        out
    }

    /// The surface points' density, how near two come, and the largest distance from a point
    /// of the surface to the nearest of them.
    struct Coverage {
        points: usize,
        /// Points per spacing² of area.
        density: f64,
        /// The nearest two points, in spacings.
        min_apart: f64,
        /// The largest distance from the surface to a point, in spacings.
        hole: f64,
    }

    fn coverage(m: &TriMesh, spacing: f64) -> Coverage {
        let pts = m.surface_points(spacing);
        let key = |p: DVec3| (p / spacing).floor().as_i64vec3().to_array();
        let mut cells: HashMap<[i64; 3], Vec<DVec3>> = HashMap::new();
        for p in &pts {
            cells.entry(key(*p)).or_default().push(*p);
        }
        let nearest = |p: DVec3| {
            let k = key(p);
            let mut best = 2.0 * spacing;
            for dx in -2..=2 {
                for dy in -2..=2 {
                    for dz in -2..=2 {
                        if let Some(v) = cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            for q in v {
                                best = best.min((*q - p).length());
                            }
                        }
                    }
                }
            }
            best
        };
        let mut hole: f64 = 0.0;
        // The reference: every triangle's corners and edge midpoints, and uniformly random
        // points in it, 16 per spacing² of its area (at least one).
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for t in 0..m.triangle_count() {
            let [a, b, c] = m.corners(t);
            for p in [a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)] {
                hole = hole.max(nearest(p));
            }
            let area = 0.5 * (b - a).cross(c - a).length();
            for _ in 0..((16.0 * area / (spacing * spacing)).ceil() as usize) {
                let (mut u, mut v) = (uniform(), uniform());
                if u + v > 1.0 {
                    (u, v) = (1.0 - u, 1.0 - v);
                }
                hole = hole.max(nearest(a + (b - a) * u + (c - a) * v));
            }
        }
        let mut min_nn = f64::INFINITY;
        for (i, p) in pts.iter().enumerate() {
            let k = key(*p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(v) = cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            for q in v {
                                if q != &pts[i] {
                                    min_nn = min_nn.min((*q - *p).length());
                                }
                            }
                        }
                    }
                }
            }
        }
        Coverage {
            points: pts.len(),
            density: pts.len() as f64 * spacing * spacing / m.area(),
            min_apart: min_nn / spacing,
            hole: hole / spacing,
        }
    }

    #[test]
    fn surface_points_keep_their_density_and_cover_slivers_fans_and_small_triangles() {
        let s = 0.1;
        let (lo, hi) = (DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0));
        let cases = [
            ("box", TriMesh::new(&box_triangles(lo, hi)).unwrap()),
            (
                "box, 0.05 m cells",
                TriMesh::new(&fine_box(lo, hi, 40)).unwrap(),
            ),
            (
                "box, 0.025 m cells",
                TriMesh::new(&fine_box(lo, hi, 80)).unwrap(),
            ),
            (
                "prism, 192 sides",
                TriMesh::new(&prism(0.8, 4.0, 192)).unwrap(),
            ),
            (
                "prism, 1000 sides",
                TriMesh::new(&prism(0.8, 1.0, 1000)).unwrap(),
            ),
            (
                "icosphere r = 1, 4 levels",
                TriMesh::new(&icosphere(1.0, 4)).unwrap(),
            ),
            (
                "icosphere r = 1, 6 levels",
                TriMesh::new(&icosphere(1.0, 6)).unwrap(),
            ),
        ];
        for (name, m) in &cases {
            let c = coverage(m, s);
            println!(
                "{name:26} {:6} triangles: {:5} points, {:.3} per spacing², nearest two {:.3}, \
                 largest hole {:.3} spacing",
                m.triangle_count(),
                c.points,
                c.density,
                c.min_apart,
                c.hole
            );
            assert!(
                (c.density - 1.0).abs() < 0.01,
                "{name}: density {}",
                c.density
            );
            assert!(c.min_apart >= 0.5 - 1e-9, "{name}: {} apart", c.min_apart);
            assert!(c.hole < 1.25, "{name}: hole {}", c.hole);
        }
    }
}
