//! Selection honours masks, filters and removed instances in every mode,
//! also for instances taken whole under a top-level box inside the region
//! (a grid of a few hundred instances, most of them under such boxes):
//! the oracle is the same selection on a copy of the scene from which the
//! instances the settings reject were removed (ids are kept).

use glam::{Affine3A, Vec2, Vec3};
use raypick::select::{Region, SelectMode, SelectSettings};
use raypick::{Camera, InstanceId, Model, Projection, Scene, Scoped};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;

const W: u32 = 160;
const H: u32 = 120;

fn grid(side: usize) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(1, 0.4, Vec3::ZERO)));
    for i in 0..side * side {
        let (x, z) = ((i % side) as f32, (i / side) as f32);
        scene
            .add_instance(m, Affine3A::from_translation(Vec3::new(x, 0.0, z)))
            .unwrap();
    }
    scene
}

#[test]
fn masks_filters_and_removals_hold_for_instances_taken_whole() {
    let side = 20;
    let camera = Camera::look_at(
        Vec3::new(9.5, 25.0, 9.6),
        Vec3::new(9.5, 0.0, 9.5),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.9 },
    )
    .unwrap();
    let regions = [
        Region::rect(Vec2::new(10.0, 10.0), Vec2::new(150.0, 110.0)).unwrap(),
        Region::rect(Vec2::new(40.0, 30.0), Vec2::new(100.0, 70.0)).unwrap(),
        Region::lasso(&[
            Vec2::new(20.0, 10.0),
            Vec2::new(150.0, 20.0),
            Vec2::new(80.0, 60.0),
            Vec2::new(140.0, 110.0),
            Vec2::new(10.0, 100.0),
        ])
        .unwrap(),
    ];
    let mut rng = Rng::new(7);
    let mut scene = grid(side);
    let mut masks = vec![0u32; side * side];
    for (i, m) in masks.iter_mut().enumerate() {
        *m = [0, 1, 2, 3][rng.below(4)];
        scene.set_mask(InstanceId(i as u32), *m).unwrap();
    }
    let removed: Vec<u32> = (0..side * side).step_by(7).map(|i| i as u32).collect();
    for &i in &removed {
        scene.remove_instance(InstanceId(i)).unwrap();
    }
    let filter = |id: InstanceId| id.0 % 5 != 1;
    let settings = SelectSettings::default().with_mask(1).with_filter(&filter);
    // The oracle scene: only what the settings accept.
    let mut kept = grid(side);
    for i in 0..(side * side) as u32 {
        if removed.contains(&i) || masks[i as usize] & 1 == 0 || !filter(InstanceId(i)) {
            kept.remove_instance(InstanceId(i)).unwrap();
        }
    }
    let mut nonempty = 0;
    for region in &regions {
        for mode in [
            SelectMode::Touching,
            SelectMode::Enclosed,
            SelectMode::Visible,
        ] {
            let got = scene.select(&camera, W, H, region, &settings.with_mode(mode));
            let want = kept.select(
                &camera,
                W,
                H,
                region,
                &SelectSettings::default().with_mode(mode),
            );
            assert_eq!(got, want, "{mode:?}");
            nonempty += !want.is_empty() as usize;
            // Nothing rejected comes back.
            assert!(got
                .iter()
                .all(|id| masks[id.0 as usize] & 1 != 0 && filter(*id)));
        }
    }
    assert_eq!(nonempty, 9);
    // The unfiltered selection does see rejected instances there.
    let all = scene.select(&camera, W, H, &regions[0], &SelectSettings::default());
    assert!(all.iter().any(|id| masks[id.0 as usize] & 1 == 0));
    assert!(all.iter().any(|id| !filter(*id)));
}
