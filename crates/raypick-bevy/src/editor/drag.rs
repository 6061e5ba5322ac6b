//! The trackball drag of the selection: one rotation, composed over the
//! gesture, applied to every selected entity about the selection's centre.

use bevy_ecs::prelude::*;
use bevy_math::{Affine3A, DVec3, Vec2, Vec3};
use raypick::trackball::{rotate_about_origin, Trackball, TrackballDrag};

/// One drag gesture of the selection. For each entity the new world
/// transform is `T_c · R · T_c⁻¹ · M_start`: the linear part becomes
/// `R · L_start` ([`rotate_about_origin`]) and the origin `c + R·(t − c)`
/// (in f64), where `c` is the mean of the selected origins and `R` the
/// gesture's rotation so far ([`TrackballDrag`], normalised after every
/// move). A selection of one turns about its own origin, exactly
/// `T_w · R · R_w` of [`Trackball::drag`].
#[derive(Clone, Debug)]
pub struct SelectionDrag {
    trackball: Trackball,
    rotation: TrackballDrag,
    centre: DVec3,
    starts: Vec<(Entity, Affine3A)>,
}

impl SelectionDrag {
    /// A gesture on entities with these world transforms at mouse down,
    /// seen through `trackball`. `None` for no entities.
    pub fn new(trackball: Trackball, starts: Vec<(Entity, Affine3A)>) -> Option<Self> {
        if starts.is_empty() {
            return None;
        }
        let sum: DVec3 = starts
            .iter()
            .map(|(_, m)| Vec3::from(m.translation).as_dvec3())
            .sum();
        let centre = sum / starts.len() as f64;
        Some(Self {
            trackball,
            rotation: TrackballDrag::new(Affine3A::IDENTITY),
            centre,
            starts,
        })
    }

    /// Composes the drag from pixel `from` to pixel `to` (viewport pixels).
    pub fn update(&mut self, from: Vec2, to: Vec2) {
        self.rotation.update(&self.trackball, from, to);
    }

    /// The centre the selection turns about (world space).
    pub fn centre(&self) -> Vec3 {
        self.centre.as_vec3()
    }

    /// The rotation so far (world axes, unit quaternion).
    pub fn rotation(&self) -> bevy_math::Quat {
        self.rotation.rotation()
    }

    /// The trackball the gesture is seen through.
    pub fn trackball(&self) -> &Trackball {
        &self.trackball
    }

    /// Each entity's world transform now.
    pub fn transforms(&self) -> impl Iterator<Item = (Entity, Affine3A)> + '_ {
        let r = self.rotation.rotation().as_dquat();
        self.starts.iter().map(move |&(entity, start)| {
            let mut m = rotate_about_origin(start, self.rotation.rotation());
            let t = Vec3::from(start.translation).as_dvec3();
            m.translation = (self.centre + r * (t - self.centre)).as_vec3().into();
            (entity, m)
        })
    }
}
