//! The normal a [`HitData`](bevy_picking::backend::HitData) carries.

use raypick::glam::{Vec3, Vec3A};
use raypick::{Hit, Scene};

/// The unit world normal at `hit`, pointing out of the surface as the mesh
/// defines "out" (not flipped toward the ray): the interpolated vertex
/// normal when the mesh has normals, else the triangle's normal, either
/// through the inverse transpose of the instance's linear part.
///
/// This is the normal Bevy's backend reports, made right for non-uniform
/// scale (Bevy moves normals by the linear part itself, which tilts them
/// off the surface) and unit. Unlike raypick's `geometric_normal`, which
/// follows the world winding, it keeps its side under a mirroring
/// transform, as the interpolated normals do.
pub fn surface_normal(scene: &Scene, hit: &Hit) -> Vec3 {
    if let Some(frame) = hit.frame {
        return frame.normal;
    }
    let instance = scene.instance(hit.instance);
    let mirrored = instance.is_some_and(|i| i.is_mirrored());
    let flat = if mirrored {
        -hit.geometric_normal
    } else {
        hit.geometric_normal
    };
    let (Some(instance), Some(model)) = (instance, scene.model(hit.model)) else {
        return flat;
    };
    let mesh = model.mesh();
    let (Some(normals), Some(&[a, b, c])) =
        (mesh.normals(), mesh.triangles().get(hit.triangle as usize))
    else {
        return flat;
    };
    let [na, nb, nc] = [a, b, c].map(|i| normals[i as usize]);
    let local = (1.0 - hit.u - hit.v) * na + hit.u * nb + hit.v * nc;
    Vec3::from(instance.normal_matrix * Vec3A::from(local))
        .try_normalize()
        .unwrap_or(flat)
}
