//! Generators and oracles shared by the integration tests. The oracles never
//! call the code under test's traversal or kernels: they brute-force every
//! triangle of every instance in f64.
#![allow(dead_code)]

use glam::{Affine3A, DAffine3, DVec3, Quat, Vec3};
use raypick::{Backfaces, InstanceId, Mesh, Ray, RayCastSettings, Scene};

/// splitmix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    pub fn unit_vec3(&mut self) -> Vec3 {
        loop {
            let v = self.vec3(-1.0, 1.0);
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
    pub fn quat(&mut self) -> Quat {
        Quat::from_axis_angle(self.unit_vec3(), self.range(0.0, std::f32::consts::TAU))
    }
    /// A general affine transform: rotation, non-uniform scale (possibly
    /// mirrored), shear, translation within `spread`.
    pub fn transform(&mut self, spread: f32) -> Affine3A {
        let mut scale = self.vec3(0.2, 3.0);
        if self.f32() < 0.3 {
            scale.x = -scale.x;
        }
        let shear = if self.f32() < 0.5 {
            Affine3A::from_cols_array(&[
                1.0,
                self.range(-0.5, 0.5),
                0.0,
                0.0,
                1.0,
                self.range(-0.5, 0.5),
                self.range(-0.5, 0.5),
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
            ])
        } else {
            Affine3A::IDENTITY
        };
        Affine3A::from_scale_rotation_translation(scale, self.quat(), self.vec3(-spread, spread))
            * shear
    }
}

/// Subdivided icosahedron: closed, every edge shared by two triangles.
pub fn icosphere(subdivisions: u32, radius: f32, center: Vec3) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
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
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for [a, b, c] in tris {
            let mut m = |i: u32, j: u32| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    p.push(((p[i as usize] + p[j as usize]) * 0.5).normalize());
                    p.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let positions = p
        .iter()
        .map(|v| (*v * radius as f64 + center.as_dvec3()).as_vec3())
        .collect();
    Mesh::new(positions, tris).expect("icosphere is valid")
}

/// A random triangle soup in [-1, 1]^3 (some slivers, some degenerate).
pub fn soup(rng: &mut Rng, n: usize) -> Mesh {
    let mut positions = Vec::new();
    let mut tris = Vec::new();
    for i in 0..n {
        let c = rng.vec3(-1.0, 1.0);
        let size = rng.range(0.05, 0.6);
        for _ in 0..3 {
            positions.push(c + rng.vec3(-size, size));
        }
        if i % 17 == 0 {
            positions[3 * i + 2] = positions[3 * i]; // degenerate
        }
        tris.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
    }
    Mesh::new(positions, tris).expect("soup is valid")
}

/// An oracle hit: f64 Möller–Trumbore on world-space corners.
#[derive(Clone, Copy, Debug)]
pub struct OracleHit {
    pub instance: InstanceId,
    pub triangle: u32,
    pub t: f64,
    pub u: f64,
    pub v: f64,
    /// Smallest barycentric: near 0 means the ray passes near an edge.
    pub edge_distance: f64,
    pub front_face: bool,
}

/// f64 Möller–Trumbore, no epsilon. Returns (t, u, v, det).
pub fn mt64(o: DVec3, d: DVec3, v: [DVec3; 3]) -> Option<(f64, f64, f64, f64)> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let s = o - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && w >= 0.0 && u + w <= 1.0).then_some((t, u, w, det))
}

/// World corners of a triangle of an instance, in f64.
pub fn world_corners(scene: &Scene, id: InstanceId, triangle: u32) -> [DVec3; 3] {
    let inst = scene.instance(id).expect("live");
    let m = DAffine3 {
        matrix3: inst.world_from_local.matrix3.as_dmat3(),
        translation: inst.world_from_local.translation.as_dvec3(),
    };
    let mesh = scene.model(inst.model).expect("model").mesh();
    mesh.triangle_positions(triangle as usize)
        .map(|p| m.transform_point3(p.as_dvec3()))
}

/// Every hit of the ray on every live instance, sorted by (t, instance,
/// triangle), honouring t range, mask, backfaces and `filter`.
pub fn oracle_all(
    scene: &Scene,
    ray: &Ray,
    settings: &RayCastSettings,
    filter: impl Fn(InstanceId) -> bool,
) -> Vec<OracleHit> {
    let o = ray.origin.as_dvec3();
    let d = ray.direction.as_dvec3();
    let mut hits = Vec::new();
    for (id, inst) in scene.instances() {
        if inst.mask & settings.mask == 0 || !filter(id) {
            continue;
        }
        let n = scene.model(inst.model).unwrap().mesh().triangles().len();
        for tri in 0..n as u32 {
            let c = world_corners(scene, id, tri);
            if let Some((t, u, v, det)) = mt64(o, d, c) {
                let front_face = det > 0.0;
                if t < settings.t_min as f64 || t > settings.t_max as f64 {
                    continue;
                }
                if settings.backfaces == Backfaces::Cull && !front_face {
                    continue;
                }
                hits.push(OracleHit {
                    instance: id,
                    triangle: tri,
                    t,
                    u,
                    v,
                    edge_distance: u.min(v).min(1.0 - u - v),
                    front_face,
                });
            }
        }
    }
    hits.sort_by(|a, b| {
        a.t.total_cmp(&b.t)
            .then((a.instance, a.triangle).cmp(&(b.instance, b.triangle)))
    });
    hits
}

/// Whether the engine's closest hit (instance, triangle, t) agrees with the
/// oracle. A *tie* is accepted: the oracle's best and the engine's answer
/// are within `1e-5` relative in `t`, and the engine's triangle is one the
/// oracle also hits, or the oracle's best lies within `1e-5` (barycentric) of
/// an edge, where f32 rounding decides which side the ray passes.
pub fn agrees(engine: Option<(InstanceId, u32, f32)>, oracle: &[OracleHit]) -> Result<(), String> {
    let near_edge = |h: &OracleHit| h.edge_distance < 1e-5;
    match (engine, oracle.first()) {
        (None, None) => Ok(()),
        (None, Some(best)) if near_edge(best) && oracle.iter().all(near_edge) => Ok(()),
        (None, Some(best)) => Err(format!("engine missed, oracle hit {best:?}")),
        (Some(e), None) => Err(format!("engine hit {e:?}, oracle missed")),
        (Some((inst, tri, t)), Some(best)) => {
            let rel = (t as f64 - best.t).abs() / best.t.abs().max(1e-30);
            if inst == best.instance && tri == best.triangle {
                return if rel <= 1e-5 {
                    Ok(())
                } else {
                    Err(format!("t {t} vs {}", best.t))
                };
            }
            let tie = rel <= 1e-5
                && (oracle
                    .iter()
                    .any(|h| h.instance == inst && h.triangle == tri)
                    || near_edge(best));
            if tie {
                Ok(())
            } else {
                Err(format!(
                    "engine ({inst:?}, {tri}, t={t}) vs oracle best {best:?}"
                ))
            }
        }
    }
}
