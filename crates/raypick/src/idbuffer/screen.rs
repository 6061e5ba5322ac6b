//! The camera of one image as linear functions of a point: homogeneous
//! pixel coordinates, a depth along the pixel's ray and a view depth for the
//! near plane. What the rasteriser draws with, the same for every
//! projection (the fov and height forms, and any `clip_from_view` matrix:
//! OpenGL or DirectX depth ranges, finite, infinite or reverse-Z far planes),
//! because it never uses clip `z`.

use glam::{DAffine3, DVec2, DVec3, DVec4, Vec3};

pub(crate) use crate::camera::lines::cross;
use crate::camera::lines::{Centre, PixelLines};
use crate::camera::Camera;
use crate::query::Ray;
use crate::scene::Instance;

/// One vertex as the rasteriser sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Corner {
    /// Homogeneous pixel coordinates `(x·w, y·w, w)`: the pixel is
    /// `(x, y)` (origin at the image's top-left corner, `y` down) and
    /// `w > 0` in front of the camera.
    pub h: DVec3,
    /// `(x, y)` when `w > 0`, else NaN.
    pub pixel: DVec2,
    /// Depth along the pixel's ray: on one pixel's ray, a nearer point has a
    /// smaller depth. Linear in the point, so it interpolates with the
    /// perspective-correct weights.
    pub depth: f64,
    /// View depth: distance in front of the eye (perspective) or of the
    /// camera plane `z = 0` (orthographic), tested against the near plane.
    pub forward: f64,
}

impl Corner {
    /// Whether the point is in front of the near plane at view depth
    /// `near` and projects (`w > 0`).
    #[inline]
    pub fn in_front(&self, near: f64) -> bool {
        self.forward >= near && self.h.z > 0.0
    }
}

/// The five linear functions of a point `(p, 1)` that make a [`Corner`]:
/// `x·w`, `y·w`, `w`, depth, view depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rows([DVec4; 5]);

impl Rows {
    /// The corner of point `p` (in the space these rows take).
    #[inline]
    pub fn corner(&self, p: DVec3) -> Corner {
        let p = p.extend(1.0);
        let [x, y, w, depth, forward] = self.0.map(|r| r.dot(p));
        let pixel = if w > 0.0 {
            DVec2::new(x / w, y / w)
        } else {
            DVec2::NAN
        };
        Corner {
            h: DVec3::new(x, y, w),
            pixel,
            depth,
            forward,
        }
    }

    /// The corner of a model-space vertex.
    #[inline]
    pub fn local_corner(&self, p: Vec3) -> Corner {
        self.corner(p.as_dvec3())
    }

    /// The linear function `a·(x·w) + b·(y·w) + c·w` of a point: positive
    /// in front of the camera exactly where the pixel line `a·x + b·y + c`
    /// is (`w > 0`), so a half-plane of pixels becomes a half-space of
    /// points, as a plane `(n, d)` of `n·p + d`.
    #[inline]
    pub fn pixel_plane(&self, a: f64, b: f64, c: f64) -> DVec4 {
        self.0[0] * a + self.0[1] * b + self.0[2] * c
    }

    /// The view depth ([`Corner::forward`]) as a plane `(n, d)` of `n·p + d`.
    #[inline]
    pub fn forward_plane(&self) -> DVec4 {
        self.0[4]
    }

    /// These rows composed with `affine` (which maps into their space).
    fn after(&self, affine: &DAffine3) -> Self {
        let m = affine.matrix3;
        Self(self.0.map(|r| {
            let xyz = r.truncate();
            DVec4::new(
                xyz.dot(m.x_axis),
                xyz.dot(m.y_axis),
                xyz.dot(m.z_axis),
                xyz.dot(affine.translation) + r.w,
            )
        }))
    }
}

/// The camera of a `width × height` image, for the rasteriser.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Screen {
    /// View space to [`Corner`].
    view: Rows,
    /// The pixel rows and where they meet, for the rays.
    lines: PixelLines,
    /// The sign of `det[h0, h1, h2]` of a triangle whose front faces the
    /// camera (its world winding's normal against the ray): +1 or −1.
    front_sign: f64,
    view_from_world: DAffine3,
    world_from_view: DAffine3,
}

/// `det[a, b, c]` as columns.
pub(crate) fn det3(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(cross(b, c))
}

impl Screen {
    /// The camera's projection as homogeneous pixel rows of `(p_view, 1)`
    /// (the camera's own, [`PixelLines`]), with the depth along a pixel's
    /// ray and the view depth. `None` for a projection that maps to no
    /// image (all rows degenerate).
    pub fn new(camera: &Camera, width: u32, height: u32) -> Option<Self> {
        let lines = PixelLines::new(camera.projection(), width, height)?;
        let PixelLines { px, py, pw: rw, .. } = lines;
        let (depth, forward) = match lines.centre {
            // Perspective: w vanishes at the eye and grows along every ray
            // into the image, so w over |∇w| is the distance in front of
            // the eye along the view axis: depth and view depth at once.
            Centre::Eye(_) => {
                let depth = rw / rw.truncate().length();
                (depth, depth)
            }
            Centre::Parallel(dir) => (dir.extend(0.0), DVec4::new(0.0, 0.0, -1.0, 0.0)),
        };
        let view = Rows([px, py, rw, depth, forward]);
        let world_from_view = camera.world_from_view();
        let mut screen = Self {
            view,
            lines,
            front_sign: 1.0,
            view_from_world: world_from_view.inverse(),
            world_from_view,
        };
        screen.front_sign = screen.facing_sign()?;
        Some(screen)
    }

    /// The sign of `det[h0, h1, h2]` for a small triangle in front of the
    /// camera whose winding's normal points back along the rays: such a
    /// triangle is a front face (`dot(direction, normal) < 0`). For a
    /// perspective camera the determinant is a constant times
    /// `det[(P0,1), (P1,1), (P2,1), (eye,1)]`, for an orthographic one a
    /// constant times `normal · direction`, so its sign tells front from
    /// back for every triangle alike.
    fn facing_sign(&self) -> Option<f64> {
        let (at, along) = match self.lines.centre {
            Centre::Eye(eye) => {
                let axis = self.view.0[2].truncate().normalize();
                (eye + axis, axis)
            }
            Centre::Parallel(dir) => (dir, dir),
        };
        let (mut u, mut v) = along.any_orthonormal_pair();
        if cross(u, v).dot(along) > 0.0 {
            std::mem::swap(&mut u, &mut v);
        }
        let [a, b, c] = [at, at + u * 0.25, at + v * 0.25].map(|p| self.view.corner(p).h);
        let d = det3(a, b, c);
        (d != 0.0 && d.is_finite()).then_some(d.signum())
    }

    /// The sign of `det[h0, h1, h2]` of a front face.
    pub fn front_sign(&self) -> f64 {
        self.front_sign
    }

    /// The rows of `instance`'s model-space vertices: `view_from_world ·
    /// world_from_local` composed in f64 (the large translations cancel
    /// there before anything is rounded to a pixel), then the projection.
    pub fn rows_for(&self, instance: &Instance) -> Rows {
        let a = instance.world_from_local;
        let world_from_local = DAffine3 {
            matrix3: a.matrix3.as_dmat3(),
            translation: DVec3::from(Vec3::from(a.translation)),
        };
        self.view.after(&(self.view_from_world * world_from_local))
    }

    /// The rows of world-space points.
    pub fn world_rows(&self) -> Rows {
        self.view.after(&self.view_from_world)
    }

    /// The corner of a world-space point.
    #[cfg(test)]
    pub fn world_corner(&self, p: DVec3) -> Corner {
        self.view.corner(self.view_from_world.transform_point3(p))
    }

    /// The world-space ray through pixel position `(x, y)` (pixel centres
    /// at `+0.5`, `y` down), in f32 for the BVHs: from the eye, or for an
    /// orthographic camera from the plane of view depth 0, along the line
    /// the rows map onto `(x, y)`, unit direction into the image. `None`
    /// for a non-finite position.
    pub fn world_ray(&self, x: f64, y: f64) -> Option<Ray> {
        let (origin, dir) = self.lines.view_ray(x, y);
        let origin = self.world_from_view.transform_point3(origin);
        let dir = self.world_from_view.transform_vector3(dir).normalize();
        let ray = Ray::new(origin.as_vec3(), dir.as_vec3());
        ray.is_valid().then_some(ray)
    }
}

#[cfg(test)]
#[path = "../../tests/support/projections.rs"]
mod projections;

#[cfg(test)]
mod tests {
    use super::projections::{dx, gl, look_at, vulkan};
    use super::*;
    use crate::camera::Projection;
    use glam::{Mat4, Vec3};

    fn cameras() -> Vec<(&'static str, Camera)> {
        let (eye, target, up) = (Vec3::new(1.0, 2.0, 6.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y);
        let view = look_at(eye, target, up);
        let aspect = 4.0 / 3.0;
        let matrices: [(&str, Mat4); 6] = [
            ("gl", gl::perspective(0.8, aspect, 0.1, 100.0)),
            ("dx", dx::perspective(0.8, aspect, 0.1, 100.0)),
            (
                "reverse-z infinite",
                dx::perspective_infinite_reverse(0.8, aspect, 0.1),
            ),
            (
                "vulkan infinite, y down",
                vulkan::perspective_infinite(0.8, aspect, 0.1),
            ),
            (
                "gl ortho",
                gl::orthographic(-4.0, 4.0, -3.0, 3.0, 0.1, 100.0),
            ),
            (
                "dx ortho reversed depth",
                dx::orthographic(-4.0, 4.0, -3.0, 3.0, 100.0, 0.1),
            ),
        ];
        let mut all = vec![
            (
                "fov",
                Camera::look_at(eye, target, up, Projection::Perspective { fov_y: 0.8 }).unwrap(),
            ),
            (
                "height",
                Camera::look_at(eye, target, up, Projection::Orthographic { height: 6.0 }).unwrap(),
            ),
        ];
        for (name, m) in matrices {
            all.push((name, Camera::from_matrices(view, m).unwrap()));
        }
        all
    }

    #[test]
    fn every_projection_maps_a_point_to_the_pixel_project_gives() {
        // Oracle: Camera::project (clip x, y over w for matrices; the fov and
        // height formulas otherwise).
        let points = [
            Vec3::new(0.3, 0.7, -0.2),
            Vec3::new(-1.5, 0.0, 1.0),
            Vec3::new(2.0, 1.5, -3.0),
        ];
        for (name, camera) in cameras() {
            let screen = Screen::new(&camera, 800, 600).expect(name);
            let rows = screen.view.after(&camera.view_from_world());
            for p in points {
                let expected = camera.project(p, 800, 600).expect(name).as_dvec2();
                let c = rows.local_corner(p);
                assert!(c.h.z > 0.0, "{name}: {p} not in front");
                assert!(
                    c.pixel.distance(expected) < 1e-3,
                    "{name}: {} vs {expected}",
                    c.pixel
                );
                assert!(c.forward > 0.0, "{name}");
            }
        }
    }

    #[test]
    fn the_ray_through_a_pixel_runs_through_what_maps_there_nearest_first() {
        // Oracle: the rows themselves. Points along the ray map back onto
        // the pixel, and their depth grows along it, for every projection
        // (reverse-Z included, whose clip z runs the other way).
        for (name, camera) in cameras() {
            let screen = Screen::new(&camera, 800, 600).expect(name);
            let rows = screen.view.after(&camera.view_from_world());
            for (x, y) in [(400.5, 300.5), (10.5, 590.5), (799.0, 0.25)] {
                let ray = screen.world_ray(x, y).expect(name);
                let mut last = f64::NEG_INFINITY;
                for t in [1.0f32, 3.0, 6.0, 9.0] {
                    let c = rows.local_corner(ray.at(t));
                    assert!(
                        c.pixel.distance(DVec2::new(x, y)) < 2e-3,
                        "{name} ({x}, {y}) t {t}: {}",
                        c.pixel
                    );
                    assert!(c.depth > last, "{name}: depth does not grow along the ray");
                    last = c.depth;
                }
            }
        }
    }

    #[test]
    fn a_triangle_facing_the_eye_has_the_front_sign() {
        // Oracle: the triangle's winding normal against the ray direction.
        for (name, camera) in cameras() {
            let screen = Screen::new(&camera, 800, 600).expect(name);
            let rows = screen.view.after(&camera.view_from_world());
            let ray = screen.world_ray(400.5, 300.5).unwrap();
            let at = ray.at(5.0);
            let (u, v) = ray.direction.any_orthonormal_pair();
            for (tri, front) in [
                ([at, at + u, at + v], u.cross(v).dot(ray.direction) < 0.0),
                ([at, at + v, at + u], v.cross(u).dot(ray.direction) < 0.0),
            ] {
                let [a, b, c] = tri.map(|p| rows.local_corner(p).h);
                let d = det3(a, b, c);
                assert_eq!(d.signum() == screen.front_sign(), front, "{name}");
            }
        }
    }
}
