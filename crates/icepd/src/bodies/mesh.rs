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

    /// Each triangle cut into n² similar triangles, n = round(√A / spacing) and at least 1 (so
    /// about one point per spacing² of area, the density of the other shapes), one point at
    /// each one's centroid: none falls on an edge, so neighbouring triangles never give the
    /// same point.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        assert!(
            spacing.is_finite() && spacing > 0.0,
            "surface spacing must be positive, got {spacing}"
        );
        let mut out = Vec::new();
        for t in 0..self.triangles.len() {
            let [a, b, c] = self.corners(t);
            let area = 0.5 * (b - a).cross(c - a).length();
            let n = ((area.sqrt() / spacing).round() as usize).max(1);
            let (u, v) = ((b - a) / n as f64, (c - a) / n as f64);
            for i in 0..n {
                for j in 0..n - i {
                    let (fi, fj) = (i as f64, j as f64);
                    out.push(a + u * (fi + 1.0 / 3.0) + v * (fj + 1.0 / 3.0));
                    if i + j + 1 < n {
                        out.push(a + u * (fi + 2.0 / 3.0) + v * (fj + 2.0 / 3.0));
                    }
                }
            }
        }
        out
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
        // On the surface, about one per spacing²: the 2 × 1 faces' halves (1 m²) take 10² points,
        // the 1 × 1 faces' halves (0.5 m²) 7².
        assert!(pts.iter().all(|p| m.signed_distance(*p).abs() < 1e-12));
        assert_eq!(pts.len(), 8 * 100 + 4 * 49);
        let per_area = pts.len() as f64 / m.area();
        assert!((per_area * s * s - 1.0).abs() < 0.03, "{per_area}");
        // No point twice.
        let mut keys: Vec<[i64; 3]> = pts
            .iter()
            .map(|p| (*p * 1e9).round().as_i64vec3().to_array())
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), pts.len());
    }
}
