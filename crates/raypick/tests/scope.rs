//! The three settings types that carry an `InstanceScope` (ray casts,
//! region selection, ID buffers) take the same instances for the same mask
//! and filter, and keep their own defaults. The oracle is the rule in plain
//! code: an instance counts when its mask shares a bit with the scope's and
//! the filter, if any, keeps its id. The scene is a row of spheres apart
//! from each other, every one in full view, so each query sees exactly the
//! instances it takes.

use std::collections::BTreeSet;

use glam::{Affine3A, Vec2, Vec3};
use raypick::idbuffer::IdBufferSettings;
use raypick::query::InstanceFilter;
use raypick::select::{Region, SelectMode, SelectSettings};
use raypick::{
    Backfaces, Camera, InstanceId, Kernel, Model, Projection, Ray, RayCastSettings, Scene, Scoped,
};
use raypick_eval::meshes::icosphere;

const W: u32 = 320;
const H: u32 = 240;
const COUNT: u32 = 12;
/// The instances' masks: none, single bits, several bits, the top bit, all.
const MASKS: [u32; COUNT as usize] = [0, 1, 2, 3, 4, 0b101, 1 << 31, u32::MAX, 0b110, 1, 0, 0b1000];

fn centre(i: u32) -> Vec3 {
    Vec3::new(i as f32 - (COUNT - 1) as f32 / 2.0, 0.0, 0.0)
}

fn row() -> Scene {
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(1, 0.4, Vec3::ZERO)));
    for i in 0..COUNT {
        let id = scene
            .add_instance(model, Affine3A::from_translation(centre(i)))
            .unwrap();
        scene.set_mask(id, MASKS[i as usize]).unwrap();
    }
    scene
}

/// Which instance ids a filter keeps.
type Keep = fn(u32) -> bool;

/// The oracle: the ids the scope `(mask, keep)` takes.
fn taken(mask: u32, keep: Option<Keep>) -> BTreeSet<u32> {
    (0..COUNT)
        .filter(|&i| MASKS[i as usize] & mask != 0)
        .filter(|&i| match keep {
            None => true,
            Some(keep) => keep(i),
        })
        .collect()
}

/// `S::default()` with the scope's mask and filter, through the shared
/// builders.
fn scoped<'a, S: Scoped<'a> + Default>(mask: u32, filter: Option<InstanceFilter<'a>>) -> S {
    let s = S::default().with_mask(mask);
    match filter {
        Some(f) => s.with_filter(f),
        None => s,
    }
}

fn ids(v: impl IntoIterator<Item = InstanceId>) -> BTreeSet<u32> {
    v.into_iter().map(|id| id.0).collect()
}

#[test]
fn the_three_settings_take_the_same_instances_for_the_same_scope() {
    let scene = row();
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 20.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.9 },
    )
    .unwrap();
    let image = Region::rect(Vec2::ZERO, Vec2::new(W as f32, H as f32)).unwrap();
    // A pixel of each instance the default scope takes (a nonzero mask),
    // from the ID buffer that draws them all.
    let everything = scene.render_ids(&camera, W, H, &IdBufferSettings::default());
    let pixels: Vec<(u32, u32)> = (0..COUNT)
        .filter_map(|i| {
            (0..W * H)
                .map(|p| (p % W, p / W))
                .find(|&(x, y)| everything.get(x, y).is_some_and(|h| h.instance.0 == i))
        })
        .collect();
    assert_eq!(pixels.len(), taken(u32::MAX, None).len());
    let even: Keep = |i| i % 2 == 0;
    let not_three: Keep = |i| i != 3;
    let cases: [(&str, Option<Keep>); 3] = [
        ("none", None),
        ("even ids", Some(even)),
        ("ids but 3", Some(not_three)),
    ];
    let mut sizes = BTreeSet::new();
    for mask in [u32::MAX, 0, 1, 2, 0b101, 1 << 31, 0b1110] {
        for (name, keep) in cases {
            let want = taken(mask, keep);
            sizes.insert(want.len());
            let closure = keep.map(|keep| move |id: InstanceId| keep(id.0));
            let filter = closure.as_ref().map(|f| f as InstanceFilter);
            let what = format!("mask {mask:#x}, filter {name}");

            let rays: RayCastSettings = scoped(mask, filter);
            let mut hit = BTreeSet::new();
            for i in 0..COUNT {
                let ray = Ray::new(centre(i) + Vec3::Z * 10.0, -Vec3::Z);
                let got = scene.cast_ray(&ray, &rays).map(|h| h.instance.0);
                assert!(
                    got.is_none() || got == Some(i),
                    "{what}: ray {i} hit {got:?}"
                );
                assert_eq!(scene.intersects(&ray, &rays), got.is_some(), "{what}");
                hit.extend(got);
            }
            assert_eq!(hit, want, "ray casts, {what}");

            let select: SelectSettings = scoped(mask, filter);
            for mode in [
                SelectMode::Touching,
                SelectMode::Enclosed,
                SelectMode::Visible,
            ] {
                let got = scene.select(&camera, W, H, &image, &select.with_mode(mode));
                assert_eq!(ids(got), want, "select {mode:?}, {what}");
            }

            let id_buffer: IdBufferSettings = scoped(mask, filter);
            let got = scene.render_ids(&camera, W, H, &id_buffer).instances();
            assert_eq!(ids(got), want, "ID buffer, {what}");
            let picked: BTreeSet<u32> = pixels
                .iter()
                .filter_map(|&(x, y)| {
                    let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
                    scene.pick_id(&camera, x, y, W, H, &id_buffer)
                })
                .map(|h| h.instance.0)
                .collect();
            assert_eq!(picked, want, "ID-buffer picks, {what}");
        }
    }
    // The cases reach from nothing taken to everything with a nonzero mask.
    assert!(sizes.contains(&0) && sizes.contains(&10), "{sizes:?}");
}

#[test]
fn each_settings_type_keeps_its_defaults() {
    for scope in [
        RayCastSettings::default().scope,
        SelectSettings::default().scope,
        IdBufferSettings::default().scope,
    ] {
        assert_eq!(scope.backfaces, Backfaces::Include);
        assert_eq!(scope.mask, u32::MAX);
        assert!(scope.filter.is_none());
    }
    let rays = RayCastSettings::default();
    assert_eq!((rays.t_min, rays.t_max), (0.0, f32::INFINITY));
    assert_eq!(rays.kernel, Kernel::Watertight);
    let select = SelectSettings::default();
    assert_eq!((select.mode, select.near), (SelectMode::Touching, 1e-3));
    let id_buffer = IdBufferSettings::default();
    assert_eq!((id_buffer.near, id_buffer.barycentrics), (0.0, true));
}

#[test]
fn the_builders_set_only_the_scope() {
    let keep = |id: InstanceId| id.0 == 4;
    let s = RayCastSettings::default()
        .with_t_min(1.0)
        .with_kernel(Kernel::MollerTrumbore)
        .with_backfaces(Backfaces::Cull)
        .with_mask(0b10)
        .with_filter(&keep);
    assert_eq!(
        (s.t_min, s.t_max, s.kernel),
        (1.0, f32::INFINITY, Kernel::MollerTrumbore)
    );
    assert_eq!((s.scope.backfaces, s.scope.mask), (Backfaces::Cull, 0b10));
    let f = s.scope.filter.expect("a filter");
    assert!(f(InstanceId(4)) && !f(InstanceId(5)));
    // A whole scope carries over from one settings type to another.
    let i = IdBufferSettings::default()
        .with_near(2.0)
        .with_scope(s.scope);
    assert_eq!(
        (i.near, i.scope.mask, i.scope.backfaces),
        (2.0, 0b10, Backfaces::Cull)
    );
    assert!(i
        .scope
        .filter
        .is_some_and(|f| f(InstanceId(4)) && !f(InstanceId(3))));
}
