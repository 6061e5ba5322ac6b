//! Every real model in `../shared/models` (see its MANIFEST.md) loads with
//! the MANIFEST's triangle counts; picks on mirrored and rotated glTF scenes
//! agree with an f64 brute force over the loaded world triangles; glTF
//! strips and fans come out in the specification's vertex order.
//!
//! The models are not part of the repository: where the folder is absent
//! each test prints a notice and passes.
#![cfg(all(feature = "obj", feature = "gltf"))]

use glam::Vec3;
use raypick::{Camera, Projection, RayCastSettings, Scene, Source};
use raypick_eval::oracle::{agrees, oracle_all};

use raypick_eval::models::{load_model as load, models_dir};

fn unique_triangles(scene: &Scene) -> usize {
    scene
        .models()
        .iter()
        .map(|m| m.mesh().triangles().len())
        .sum()
}

/// (file, unique triangles, triangles in scene, instances where the MANIFEST
/// states them).
const MANIFEST: &[(&str, usize, usize, Option<usize>)] = &[
    ("obj/teapot_uv/teapot.obj", 15_704, 15_704, None),
    (
        "obj/stanford_bunny/stanford-bunny.obj",
        69_451,
        69_451,
        None,
    ),
    (
        "obj/stanford_dragon/dragon_vrip_res2.obj",
        202_520,
        202_520,
        None,
    ),
    ("obj/spot/spot_triangulated.obj", 5_856, 5_856, None),
    ("obj/cornell_box/CornellBox-Original.obj", 36, 36, Some(8)),
    (
        "gltf/NormalTangentTest/NormalTangentTest.glb",
        7_774,
        7_774,
        None,
    ),
    (
        "gltf/NormalTangentMirrorTest/NormalTangentMirrorTest.glb",
        5_240,
        5_240,
        None,
    ),
    ("gltf/WaterBottle/WaterBottle.gltf", 4_510, 4_510, None),
    ("gltf/Avocado/Avocado.gltf", 682, 682, None),
    ("gltf/Suzanne/Suzanne.gltf", 3_936, 3_936, None),
    (
        "gltf/SimpleInstancing/SimpleInstancing.glb",
        12,
        1_500,
        Some(125),
    ),
    (
        "gltf/NegativeScaleTest/NegativeScaleTest.glb",
        1_324,
        7_724,
        None,
    ),
    ("gltf/OrientationTest/OrientationTest.glb", 524, 524, None),
    (
        "gltf/MeshPrimitiveModes/MeshPrimitiveModes.gltf",
        16,
        16,
        None,
    ),
    (
        "gltf/CesiumMilkTruck/CesiumMilkTruck.glb",
        2_856,
        3_624,
        None,
    ),
    (
        "gltf/TextureCoordinateTest/TextureCoordinateTest.glb",
        10,
        10,
        None,
    ),
    ("gltf/SimpleMeshes/SimpleMeshes.gltf", 1, 2, Some(2)),
];

#[test]
fn every_model_loads_with_the_manifest_counts() {
    if models_dir().is_none() {
        return;
    }
    for &(file, unique, in_scene, instances) in MANIFEST {
        let loaded = load(file).unwrap();
        let s = &loaded.scene;
        println!(
            "{file}: {} models, {} instances, {} unique / {} instanced triangles, notes {:?}, {:?}",
            s.models().len(),
            s.instances().count(),
            unique_triangles(s),
            s.instanced_triangles(),
            loaded.notes,
            loaded.timings
        );
        assert_eq!(unique_triangles(s), unique, "{file} unique triangles");
        assert_eq!(
            s.instanced_triangles(),
            in_scene,
            "{file} triangles in scene"
        );
        if let Some(n) = instances {
            assert_eq!(s.instances().count(), n, "{file} instances");
        }
    }
}

/// Camera rays framing the scene's world bounds from `direction`, on a
/// `w × h` grid, checked against the f64 brute force; front faces too (the
/// mirrored nodes of NegativeScaleTest flip winding).
fn picks_agree(file: &str, min_hits: usize) {
    let Some(loaded) = load(file) else { return };
    let scene = &loaded.scene;
    let bounds = scene.world_bounds();
    let center = bounds.center();
    let radius = (bounds.max - bounds.min).length() * 0.5;
    let settings = RayCastSettings::default();
    let (w, h) = (48, 36);
    let mut hits = 0;
    for direction in [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(-1.0, 0.7, 0.4)] {
        let eye = center + direction.normalize() * radius * 3.0;
        let up = if direction.cross(Vec3::Y).length() > 1e-3 {
            Vec3::Y
        } else {
            Vec3::X
        };
        let fov_y = 2.0 * (1.2f32 / 3.0).atan();
        let camera = Camera::look_at(eye, center, up, Projection::Perspective { fov_y }).unwrap();
        for py in 0..h {
            for px in 0..w {
                let ray = camera.ray_through_pixel(px as f32 + 0.5, py as f32 + 0.5, w, h);
                let engine = scene.cast_ray(&ray, &settings);
                let oracle = oracle_all(scene, &ray, &settings, |_| true);
                agrees(
                    engine.map(|hit| (hit.instance, hit.triangle, hit.t)),
                    &oracle,
                )
                .unwrap_or_else(|e| panic!("{file} from {direction} pixel ({px}, {py}): {e}"));
                if let (Some(hit), Some(best)) = (engine, oracle.first()) {
                    hits += 1;
                    if (hit.instance, hit.triangle) == (best.instance, best.triangle)
                        && best.edge_distance > 1e-4
                    {
                        assert_eq!(hit.front_face, best.front_face, "{file} pixel ({px}, {py})");
                    }
                }
            }
        }
    }
    println!("{file}: {hits} hits");
    assert!(
        hits >= min_hits,
        "{file}: only {hits} hits, the test would prove little"
    );
}

#[test]
fn negative_scale_test_picks_agree_with_brute_force() {
    picks_agree("gltf/NegativeScaleTest/NegativeScaleTest.glb", 800);
}

#[test]
fn orientation_test_picks_agree_with_brute_force() {
    picks_agree("gltf/OrientationTest/OrientationTest.glb", 1000);
}

#[test]
fn negative_scale_nodes_are_mirrored_instances() {
    let Some(loaded) = load("gltf/NegativeScaleTest/NegativeScaleTest.glb") else {
        return;
    };
    // Node 4 has scale (-1, -1, -1): determinant < 0. Node 10 (scale -1)
    // holds node 9 (scale -1): mirrored twice, not mirrored.
    let mirrored = |node: usize| {
        let (_, inst) = loaded
            .scene
            .instances()
            .find(|(_, i)| matches!(i.source, Source::Gltf { node: n, .. } if n == node))
            .unwrap();
        inst.is_mirrored()
    };
    assert!(mirrored(4));
    assert!(!mirrored(3));
    assert!(!mirrored(9));
    assert!(mirrored(8));
}

#[test]
fn strips_and_fans_are_triangulated_in_specification_order() {
    let Some(loaded) = load("gltf/MeshPrimitiveModes/MeshPrimitiveModes.gltf") else {
        return;
    };
    let scene = &loaded.scene;
    let triangles = |node: usize| {
        let (_, inst) = scene
            .instances()
            .find(|(_, i)| i.source == Source::Gltf { node, primitive: 0 })
            .unwrap_or_else(|| panic!("no instance for node {node}"));
        scene.model(inst.model).unwrap().mesh().triangles().to_vec()
    };
    // TRIANGLE_STRIP indices [2, 3, 1, 4, 6, 5] (buffer.bin, by hand):
    // triangle i = (v_i, v_{i+1+i%2}, v_{i+2−i%2}).
    assert_eq!(
        triangles(5),
        vec![[2, 3, 1], [3, 4, 1], [1, 4, 6], [4, 5, 6]]
    );
    // TRIANGLE_FAN indices [0, 1, 2, 3, 4, 5, 6, 1]:
    // triangle i = (v_{i+1}, v_{i+2}, v_0).
    assert_eq!(
        triangles(6),
        vec![
            [1, 2, 0],
            [2, 3, 0],
            [3, 4, 0],
            [4, 5, 0],
            [5, 6, 0],
            [6, 1, 0]
        ]
    );
    assert_eq!(triangles(4).len(), 6);
    // Points and the three line modes load as line and point models, in
    // the specification's order (indices read from buffer.bin by hand).
    assert_eq!(scene.instances().count(), 7);
    let mesh = |node: usize| {
        let (_, inst) = scene
            .instances()
            .find(|(_, i)| i.source == Source::Gltf { node, primitive: 0 })
            .unwrap_or_else(|| panic!("no instance for node {node}"));
        scene.model(inst.model).unwrap().mesh().clone()
    };
    assert_eq!(mesh(0).points(), &[0, 1, 2, 3, 4, 5, 6]);
    let fan: Vec<[u32; 2]> = (1..7).map(|i| [0, i]).collect();
    assert_eq!(mesh(1).lines(), fan.as_slice());
    let strip: Vec<[u32; 2]> = (0..6).map(|i| [i, i + 1]).collect();
    assert_eq!(mesh(3).lines(), strip.as_slice());
    let mut lp = strip.clone();
    lp.push([6, 0]);
    assert_eq!(mesh(2).lines(), lp.as_slice());
    for node in 0..4 {
        assert!(mesh(node).triangles().is_empty(), "node {node}");
    }
}

#[test]
fn a_mesh_used_by_two_nodes_is_one_shared_model() {
    let Some(loaded) = load("gltf/CesiumMilkTruck/CesiumMilkTruck.glb") else {
        return;
    };
    let model_of = |node: usize| {
        loaded
            .scene
            .instances()
            .find(|(_, i)| matches!(i.source, Source::Gltf { node: n, .. } if n == node))
            .map(|(_, i)| i.model)
            .unwrap()
    };
    // Nodes 0 and 2 both reference mesh 0 (Wheels).
    assert_eq!(model_of(0), model_of(2));
    assert_eq!(loaded.scene.models().len(), 4);
}

#[test]
fn obj_models_are_identity_instances_in_tobj_order() {
    let Some(loaded) = load("obj/cornell_box/CornellBox-Original.obj") else {
        return;
    };
    for (k, (_, inst)) in loaded.scene.instances().enumerate() {
        assert_eq!(inst.source, Source::Model { model: k });
        assert_eq!(inst.world_from_local, glam::Affine3A::IDENTITY);
    }
    let Some(teapot) = load("obj/teapot_uv/teapot.obj") else {
        return;
    };
    // Two groups (Base, Top). Unified indices: 7,850 positions with 8,334
    // UVs become 8,334 vertices over the two models.
    let models = teapot.scene.models();
    assert_eq!(models.len(), 2);
    assert_eq!(
        models
            .iter()
            .map(|m| m.mesh().positions().len())
            .sum::<usize>(),
        8_334
    );
    assert!(models.iter().all(|m| m.mesh().uvs().is_some()));
    // Unreferenced vertices are dropped: 35,947 `v` lines, 34,834 used.
    let Some(bunny) = load("obj/stanford_bunny/stanford-bunny.obj") else {
        return;
    };
    assert_eq!(bunny.scene.models()[0].mesh().positions().len(), 34_834);
}

#[test]
fn attributes_match_the_manifest() {
    // TANGENT handedness as supplied: w = −1 on 80 (NormalTangentMirrorTest)
    // and 82 (WaterBottle) vertices; the loader negates w into raypick's
    // convention (bitangent along +∂P/∂v), so those are the w > 0 ones here.
    for (file, mirrored) in [
        (
            "gltf/NormalTangentMirrorTest/NormalTangentMirrorTest.glb",
            80,
        ),
        ("gltf/WaterBottle/WaterBottle.gltf", 82),
    ] {
        let Some(loaded) = load(file) else { return };
        let mesh = only_model(&loaded.scene);
        let tangents = mesh.tangents().expect("TANGENT");
        assert_eq!(
            tangents.iter().filter(|t| t.w > 0.0).count(),
            mirrored,
            "{file}"
        );
        assert!(mesh.normals().is_some() && mesh.uvs().is_some(), "{file}");
    }
    // No tangents supplied.
    let Some(loaded) = load("gltf/NormalTangentTest/NormalTangentTest.glb") else {
        return;
    };
    let mesh = only_model(&loaded.scene);
    assert!(mesh.tangents().is_none() && mesh.normals().is_some() && mesh.uvs().is_some());
    // Four of five primitives carry TEXCOORD_0.
    let Some(loaded) = load("gltf/TextureCoordinateTest/TextureCoordinateTest.glb") else {
        return;
    };
    let with_uvs = loaded
        .scene
        .models()
        .iter()
        .filter(|m| m.mesh().uvs().is_some())
        .count();
    assert_eq!((with_uvs, loaded.scene.models().len()), (4, 5));
    // Spot: separate position and UV indices unified, 2,930 v / 3,225 vt.
    let Some(loaded) = load("obj/spot/spot_triangulated.obj") else {
        return;
    };
    let mesh = only_model(&loaded.scene);
    assert_eq!(mesh.positions().len(), 3_225);
    assert!(mesh.uvs().is_some());
}

fn only_model(scene: &Scene) -> &raypick::Mesh {
    assert_eq!(scene.models().len(), 1);
    scene.models()[0].mesh()
}
