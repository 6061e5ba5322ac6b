//! Click-cycling against `cast_ray_all` deduplicated by hand: per
//! instance its smallest `t`, instances ordered by (that `t`, id). Random
//! stacks of spheres along the view axis, with exact copies (equal `t`,
//! broken by id); restarts on a move beyond the tolerance, on an edit,
//! on a new camera.

use std::collections::BTreeMap;

use glam::{Affine3A, Vec3};
use raypick::select::{distinct_hits, SelectCycle};
use raypick::{Camera, InstanceId, Model, Projection, RayCastSettings, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;

fn order_by_hand(scene: &Scene, camera: &Camera, x: f32, y: f32) -> Vec<InstanceId> {
    let ray = camera.ray_through_pixel(x, y, 200, 100);
    let mut nearest: BTreeMap<InstanceId, f32> = BTreeMap::new();
    for h in scene.cast_ray_all(&ray, &RayCastSettings::default()) {
        let t = nearest.entry(h.instance).or_insert(f32::INFINITY);
        *t = t.min(h.t);
    }
    let mut v: Vec<_> = nearest.into_iter().collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    v.into_iter().map(|(id, _)| id).collect()
}

fn stack(seed: u64) -> (Scene, Camera) {
    let mut rng = Rng::new(seed);
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    for _ in 0..2 + rng.below(6) {
        let at = Vec3::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            -rng.range(0.0, 10.0),
        );
        let t =
            Affine3A::from_translation(at) * Affine3A::from_scale(Vec3::splat(rng.range(0.5, 1.5)));
        scene.add_instance(m, t).unwrap();
        if rng.f32() < 0.3 {
            scene.add_instance(m, t).unwrap(); // an exact copy: a tie in t
        }
    }
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 8.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.5 },
    )
    .unwrap();
    (scene, camera)
}

#[test]
fn repeated_clicks_walk_the_distinct_instances_nearest_first_and_wrap() {
    let mut ties = 0;
    for seed in 0..40 {
        let (scene, camera) = stack(seed);
        let (x, y) = (100.0 + (seed % 7) as f32, 50.0 - (seed % 5) as f32);
        let want = order_by_hand(&scene, &camera, x, y);
        assert!(
            !want.is_empty(),
            "seed {seed}: the stack is under the cursor"
        );
        let ray = camera.ray_through_pixel(x, y, 200, 100);
        let got: Vec<_> = distinct_hits(&scene, &ray, &RayCastSettings::default())
            .iter()
            .map(|h| h.ray_hit.instance)
            .collect();
        assert_eq!(got, want, "seed {seed}");
        ties += want
            .windows(2)
            .filter(|w| {
                scene.instance(w[0]).unwrap().world_from_local
                    == scene.instance(w[1]).unwrap().world_from_local
            })
            .count();
        let mut cycle = SelectCycle::new(2.0);
        for k in 0..2 * want.len() + 1 {
            // Jitter within the tolerance keeps the cycle going.
            let jitter = if k % 2 == 0 { 0.0 } else { 1.5 };
            let hit = cycle.click(
                &scene,
                &camera,
                x + jitter,
                y,
                200,
                100,
                &RayCastSettings::default(),
            );
            assert_eq!(
                hit.map(|h| h.instance),
                Some(want[k % want.len()]),
                "seed {seed} click {k}"
            );
        }
    }
    assert!(ties > 0, "no copies tied: the tie rule went untested");
}

#[test]
fn a_move_an_edit_or_a_new_camera_restarts_the_cycle() {
    let (mut scene, camera) = stack(3);
    let want = order_by_hand(&scene, &camera, 100.0, 50.0);
    assert!(want.len() >= 2);
    let s = RayCastSettings::default();
    let mut cycle = SelectCycle::new(2.0);
    let click = |c: &mut SelectCycle, scene: &Scene, camera: &Camera, x: f32| {
        c.click(scene, camera, x, 50.0, 200, 100, &s)
            .map(|h| h.instance)
    };
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[0]));
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[1]));
    // Beyond the tolerance (measured from the first click, so drifting
    // clicks do not creep along).
    assert_eq!(
        click(&mut cycle, &scene, &camera, 102.5),
        Some(order_by_hand(&scene, &camera, 102.5, 50.0)[0])
    );
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[0]));
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[1]));
    // Any edit, even one that changes nothing under the cursor.
    let far = scene.instances().last().unwrap().0;
    scene.set_mask(far, u32::MAX).unwrap();
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[0]));
    let moved = Camera::look_at(
        Vec3::new(0.0, 0.0, 8.5),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.5 },
    )
    .unwrap();
    assert_eq!(click(&mut cycle, &scene, &camera, 100.0), Some(want[1]));
    assert_eq!(
        click(&mut cycle, &scene, &moved, 100.0),
        Some(order_by_hand(&scene, &moved, 100.0, 50.0)[0])
    );
    // Nothing under the cursor.
    assert_eq!(click(&mut cycle, &scene, &camera, 0.5), None);
    cycle.reset();
    assert!(cycle.order().is_empty());
}
