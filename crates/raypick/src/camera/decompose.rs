//! Rigid poses from matrices: the check that a view matrix is one, and the
//! pose of a camera given only its `clip_from_world` (the camera-centre and
//! principal-axis decomposition of a projective camera, Hartley and
//! Zisserman, *Multiple View Geometry*, 2nd ed., §6.2).

use glam::{DAffine3, DMat3, DMat4, DVec3, DVec4};

use super::lines::{centre_of, cross, Centre};
use super::{CameraError, ClipDepth, RIGID_TOLERANCE};

/// `Ok` when `view` is a rotation and a translation within
/// [`RIGID_TOLERANCE`].
pub(super) fn check_rigid(view: &DMat4) -> Result<(), CameraError> {
    let r = DMat3::from_mat4(*view);
    let gram = r.transpose() * r - DMat3::IDENTITY;
    let last = view.row(3) - DVec4::W;
    let deviation = gram
        .to_cols_array()
        .iter()
        .chain(last.to_array().iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let mirrored = r.determinant() < 0.0;
    if deviation > RIGID_TOLERANCE || mirrored {
        return Err(CameraError::NotRigid {
            deviation,
            mirrored,
        });
    }
    Ok(())
}

/// `world_from_view` of the camera whose `clip_from_world` is `m` (with
/// inverse `inv`): right-handed, looking down its `−z`, `+x` along the
/// image's right. The origin is the eye (perspective) or the centre of the
/// near plane (orthographic). `None` when the rows map to no image.
pub(super) fn pose_of(m: &DMat4, inv: &DMat4, depth: ClipDepth) -> Option<DAffine3> {
    let (rx, ry, rw) = (m.row(0), m.row(1), m.row(3));
    let (forward, origin) = match centre_of(rx, ry, rw)? {
        Centre::Eye(eye) => (rw.truncate().try_normalize()?, eye),
        Centre::Parallel(_) => {
            // Right-handed with clip +y up: right × up = back.
            let forward = -cross(rx.truncate(), ry.truncate()).try_normalize()?;
            let [a, b] = depth
                .ends()
                .map(|z| inv.project_point3(DVec3::new(0.0, 0.0, z)));
            let origin = if a.dot(forward) <= b.dot(forward) {
                a
            } else {
                b
            };
            (forward, origin)
        }
    };
    let x = rx.truncate();
    let right = (x - forward * x.dot(forward)).try_normalize()?;
    let back = -forward;
    let up = cross(back, right);
    let pose = DAffine3::from_cols(right, up, back, origin);
    pose.is_finite().then_some(pose)
}
