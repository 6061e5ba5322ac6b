//! Right-handed view and projection matrices written out by hand, for tests
//! that must build at both ends of the glam range (glam 0.34 has
//! `camera::rh`, glam 0.33 has `Mat4::perspective_*`; neither has both).
//! Each is the textbook matrix for its convention: view space looks down
//! −z with +y up; clip-space depth is [−1, 1] for OpenGL and [0, 1] for
//! DirectX and Vulkan; Vulkan's clip space has +y down.
// Each test file uses a subset of these.
#![allow(dead_code)]

use glam::{Mat4, Vec3, Vec4};

/// The view matrix of a camera at `eye` looking at `target`, `up` roughly up.
pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

fn focal(fov_y: f32) -> f32 {
    1.0 / (0.5 * fov_y).tan()
}

/// OpenGL conventions: depth in [−1, 1].
pub mod gl {
    use super::*;

    /// A finite perspective, `near` mapped to −1 and `far` to +1.
    pub fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
            Vec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
        )
    }

    /// An infinite perspective, `near` mapped to −1 and infinity to +1.
    pub fn perspective_infinite(fov_y: f32, aspect: f32, near: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0, -1.0),
            Vec4::new(0.0, 0.0, -2.0 * near, 0.0),
        )
    }

    /// An orthographic box, `near` mapped to −1 and `far` to +1.
    pub fn orthographic(l: f32, r: f32, b: f32, t: f32, near: f32, far: f32) -> Mat4 {
        Mat4::from_cols(
            Vec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
            Vec4::new(0.0, 2.0 / (t - b), 0.0, 0.0),
            Vec4::new(0.0, 0.0, -2.0 / (far - near), 0.0),
            Vec4::new(
                -(r + l) / (r - l),
                -(t + b) / (t - b),
                -(far + near) / (far - near),
                1.0,
            ),
        )
    }
}

/// DirectX conventions: depth in [0, 1].
pub mod dx {
    use super::*;

    /// A finite perspective, `near` mapped to 0 and `far` to 1.
    pub fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, far / (near - far), -1.0),
            Vec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        )
    }

    /// A finite reverse-Z perspective, `near` mapped to 1 and `far` to 0.
    pub fn perspective_reverse(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
        perspective(fov_y, aspect, far, near)
    }

    /// An infinite perspective, `near` mapped to 0 and infinity to 1.
    pub fn perspective_infinite(fov_y: f32, aspect: f32, near: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0, -1.0),
            Vec4::new(0.0, 0.0, -near, 0.0),
        )
    }

    /// An infinite reverse-Z perspective (Bevy's default): `near` mapped to
    /// depth 1, infinity to 0.
    pub fn perspective_infinite_reverse(fov_y: f32, aspect: f32, near: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 0.0, -1.0),
            Vec4::new(0.0, 0.0, near, 0.0),
        )
    }

    /// An orthographic box, `near` mapped to 0 and `far` to 1 (pass
    /// `near > far` for reversed depth).
    pub fn orthographic(l: f32, r: f32, b: f32, t: f32, near: f32, far: f32) -> Mat4 {
        Mat4::from_cols(
            Vec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
            Vec4::new(0.0, 2.0 / (t - b), 0.0, 0.0),
            Vec4::new(0.0, 0.0, 1.0 / (near - far), 0.0),
            Vec4::new(
                -(r + l) / (r - l),
                -(t + b) / (t - b),
                near / (near - far),
                1.0,
            ),
        )
    }
}

/// Vulkan conventions: depth in [0, 1], clip-space +y down.
pub mod vulkan {
    use super::*;

    /// An infinite perspective, `near` mapped to depth 0, infinity to 1.
    pub fn perspective_infinite(fov_y: f32, aspect: f32, near: f32) -> Mat4 {
        let f = focal(fov_y);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0, -1.0),
            Vec4::new(0.0, 0.0, -near, 0.0),
        )
    }
}
