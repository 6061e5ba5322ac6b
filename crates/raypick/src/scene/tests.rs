use super::*;
use crate::bvh::{self, to_obvhs};
use crate::mesh::Mesh;
use glam::Vec3;

/// A scene with one one-triangle model, and a seeded source of random
/// translations within a cube of the given size.
fn one_triangle_scene(seed: u64) -> (Scene, ModelId, impl FnMut(f32) -> Affine3A) {
    let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(mesh));
    let mut rng = raypick_eval::rng::Rng::new(seed);
    let random_place = move |scale: f32| {
        let p = Vec3::new(rng.f32(), rng.f32(), rng.f32());
        Affine3A::from_translation(p * scale)
    };
    (scene, m, random_place)
}

/// The property traversal needs of the built top level: every lane of
/// the 8-wide tree holds the world boxes of the instances beneath it,
/// recomputed from the instances (not from either tree).
fn lanes_hold_their_instances(scene: &Scene) -> Result<(), String> {
    let top = scene.top.get().ok_or("no top level")?;
    let leaf_box = |first: u32, count: u32| {
        let b = top
            .members(first, count)
            .iter()
            .map(|&i| world_box(scene.instances[i as usize].as_ref().unwrap(), &scene.models))
            .fold(Aabb::EMPTY, Aabb::union);
        to_obvhs(b)
    };
    top.wide.check_holds_leaves(&leaf_box)
}

#[test]
fn a_regular_row_of_instances_builds_a_shallow_top_level() {
    // Regression: equal boxes in a row tie PLOC's merge costs; one pair
    // merged per pass, ~n passes of O(n): 10^5 in a row took 38 s. Not a
    // timing assertion: obvhs records the pass count in `max_depth`
    // (= max(96, passes + 1)); a balanced build of 2·10^4 boxes needs a
    // few dozen passes, the tie chain about 10^4.
    let (mut scene, m, _) = one_triangle_scene(0);
    for i in 0..20_000 {
        let xf = Affine3A::from_translation(Vec3::X * (3 * i) as f32);
        scene.add_instance(m, xf).unwrap();
    }
    let top = scene.top_level();
    assert!(top.bvh.max_depth <= 96, "{} PLOC passes", top.bvh.max_depth);
    let depth = bvh::depth(&top.bvh);
    assert!(depth <= 96, "depth {depth}");
}

/// Additions to a queried tree are inserted, not rebuilt: after each,
/// the tree is still there, every live instance is in exactly one leaf,
/// and every lane holds the world boxes of the instances beneath it
/// (recomputed from the instances). Two additions with no query between
/// them (a bulk load) drop the tree for one rebuild instead.
#[test]
fn additions_to_a_queried_tree_are_inserted_and_bulk_loads_rebuild() {
    let (mut scene, m, mut random_place) = one_triangle_scene(5);
    for _ in 0..300 {
        scene.add_instance(m, random_place(100.0)).unwrap();
    }
    scene.commit();
    for k in 0..100 {
        scene.add_instance(m, random_place(130.0)).unwrap();
        let top = scene.top.get().expect("inserted, not dropped");
        let mut seen = top.members.clone();
        seen.sort_unstable();
        let live: Vec<u32> = (0..scene.instances.len() as u32).collect();
        assert_eq!(seen, live, "after addition {k}");
        if let Err(e) = lanes_hold_their_instances(&scene) {
            panic!("after addition {k}: {e}");
        }
        scene.commit(); // a query between additions
    }
    scene.add_instance(m, random_place(100.0)).unwrap();
    assert!(
        scene.top.get().is_some(),
        "the first of a burst is inserted"
    );
    scene.add_instance(m, random_place(100.0)).unwrap();
    assert!(scene.top.get().is_none(), "a burst rebuilds once");
}

/// Insertion into the smallest trees (a root that is itself a leaf, then
/// two and three leaves), each followed by picks that must find every
/// instance at its own place: the edge cases of obvhs's insertion.
#[test]
fn insertions_into_one_leaf_trees_keep_every_instance_pickable() {
    let (mut scene, m, _) = one_triangle_scene(0);
    let place = |k: usize| Affine3A::from_translation(Vec3::X * (3 * k) as f32);
    scene.add_instance(m, place(0)).unwrap();
    for k in 1..6 {
        scene.commit();
        let id = scene.add_instance(m, place(k)).unwrap();
        assert!(scene.top.get().is_some(), "addition {k} was inserted");
        lanes_hold_their_instances(&scene).unwrap();
        for j in 0..=k {
            let o = Vec3::new((3 * j) as f32 + 0.25, 0.25, 5.0);
            let ray = crate::query::Ray::new(o, -Vec3::Z);
            let hit = scene.cast_ray(&ray, &Default::default());
            assert_eq!(hit.map(|h| h.instance.0), Some(j as u32), "k {k} j {j}");
        }
        assert_eq!(id.0, k as u32);
    }
}

/// What an instance caches from its transform, after every move, judged
/// by properties rather than formulas: the normal matrix keeps normals
/// perpendicular to transformed tangent directions, and `is_mirrored`
/// is the orientation of the transformed axes (triple product in f64).
#[test]
fn cached_normal_matrix_and_mirror_follow_every_move() {
    let (mut scene, m, _) = one_triangle_scene(0);
    let id = scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    let mut rng = raypick_eval::rng::Rng::new(3);
    let mut v = || Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
    let mut mirrored_seen = [false; 2];
    for k in 0..500 {
        let (a, b, c) = (v(), v(), v());
        if a.cross(b).dot(c).abs() < 0.05 {
            continue; // too close to singular to judge in f32
        }
        scene
            .set_transform(
                id,
                Affine3A::from_cols(a.into(), b.into(), c.into(), v().into()),
            )
            .unwrap();
        let inst = scene.instance(id).unwrap();
        let det = a.as_dvec3().cross(b.as_dvec3()).dot(c.as_dvec3());
        assert_eq!(inst.is_mirrored(), det < 0.0, "move {k}");
        mirrored_seen[inst.is_mirrored() as usize] = true;
        let n = v().normalize();
        let t = n.any_orthonormal_vector();
        let (wn, wt) = (
            inst.normal_matrix * n,
            inst.world_from_local.transform_vector3(t),
        );
        let cos = wn.dot(wt) / (wn.length() * wt.length());
        assert!(cos.abs() < 1e-4, "move {k}: cos {cos}");
    }
    assert_eq!(mirrored_seen, [true, true]);
}

/// Refits change the BVH2's boxes in place and copy each into the lane
/// of the 8-wide tree queries walk; after every move each lane must
/// still hold the world boxes of all instances beneath it (recomputed
/// from the instances, not from either tree).
#[test]
fn refits_keep_every_lane_holding_its_instances() {
    let (mut scene, m, mut random_place) = one_triangle_scene(8);
    let ids: Vec<_> = (0..500)
        .map(|_| scene.add_instance(m, random_place(100.0)).unwrap())
        .collect();
    scene.commit();
    for (k, &id) in ids.iter().cycle().step_by(7).take(100).enumerate() {
        scene.set_transform(id, random_place(120.0)).unwrap();
        assert!(scene.top.get().is_some(), "refitted in place, not dropped");
        if let Err(e) = lanes_hold_their_instances(&scene) {
            panic!("after move {k}: {e}");
        }
    }
}

/// A replaced model is what every instance of it hits from then on: after
/// the swap, seeded rays hit exactly as in a scene built with the new
/// model from the start (the oracle), grown instances stay in their
/// lanes of the refitted top level, the old model's geometry is gone, and an unknown id is refused
/// with the scene unchanged.
#[test]
fn replaced_models_are_hit_as_if_built_with_them() {
    let small = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
    let big = Mesh::new(
        vec![
            Vec3::splat(-2.0),
            Vec3::new(3.0, -2.0, 0.0),
            Vec3::new(-2.0, 3.0, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let place = |scene: &mut Scene, m: ModelId| {
        let mut rng = raypick_eval::rng::Rng::new(21);
        for _ in 0..40 {
            let p = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 40.0;
            scene
                .add_instance(m, Affine3A::from_translation(p))
                .unwrap();
        }
    };
    let mut edited = Scene::new();
    let m = edited.add_model(Model::new(small));
    let other = edited.add_model(Model::new(big.clone()));
    place(&mut edited, m);
    edited.commit();
    let mut oracle = Scene::new();
    oracle.add_model(Model::new(big.clone()));
    let m2 = oracle.add_model(Model::new(big));
    place(&mut oracle, m2);

    let old = edited.replace_model(
        m,
        Model::new(edited.models[other.0 as usize].mesh().clone()),
    );
    assert_eq!(old.unwrap().mesh().triangles().len(), 1);
    // Forty refits do not wear the tree: it is refitted, not dropped.
    assert!(edited.top.get().is_some(), "refitted in place");
    lanes_hold_their_instances(&edited).unwrap();

    let mut rng = raypick_eval::rng::Rng::new(7);
    let settings = crate::RayCastSettings::default();
    let mut hits = 0;
    for _ in 0..2000 {
        let o = Vec3::new(rng.f32() * 44.0 - 2.0, rng.f32() * 44.0 - 2.0, 100.0);
        let ray = crate::Ray::new(o, -Vec3::Z);
        let got = edited.cast_ray(&ray, &settings).map(|h| (h.instance, h.t));
        let want = oracle.cast_ray(&ray, &settings).map(|h| (h.instance, h.t));
        assert_eq!(got, want, "ray from {o}");
        hits += got.is_some() as usize;
    }
    assert!(hits > 200, "{hits} hits: the big triangles must be seen");

    assert_eq!(
        edited
            .replace_model(ModelId(9), Model::new(edited.models[0].mesh().clone()))
            .err(),
        Some(SceneError::UnknownModel(ModelId(9)))
    );
    assert_eq!(edited.models().len(), 2);
}
