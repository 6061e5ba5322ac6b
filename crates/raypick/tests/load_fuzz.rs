//! Bad input: bytes of small real files mutated (truncated, bits
//! flipped, bytes overwritten, digits changed, ranges spliced or deleted)
//! must load into a valid scene or fail with a `LoadError`; never panic.
//! In memory (external glTF buffers embedded as data URIs first), so no
//! case touches the disk. The seeds are real files from `../shared/models`;
//! where the folder is absent the test prints a notice and passes (and fails
//! with `RAYPICK_REQUIRE_MODELS=1`, as CI runs it).
#![cfg(all(feature = "obj", feature = "gltf"))]

mod load_support;

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use raypick::{load_scene_from_bytes, Format, LoadOptions};

/// (format, bytes) of each seed file.
fn seeds() -> &'static [(Format, Vec<u8>)] {
    static SEEDS: OnceLock<Vec<(Format, Vec<u8>)>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let Some(dir) = raypick_eval::models::models_dir() else {
            return Vec::new();
        };
        let read = |p: &str| std::fs::read(dir.join(p)).expect("seed file");
        vec![
            (
                Format::Gltf,
                load_support::embed_buffers(&dir.join("gltf/SimpleMeshes/SimpleMeshes.gltf")),
            ),
            (
                Format::Gltf,
                load_support::embed_buffers(
                    &dir.join("gltf/MeshPrimitiveModes/MeshPrimitiveModes.gltf"),
                ),
            ),
            (
                Format::Glb,
                read("gltf/TextureCoordinateTest/TextureCoordinateTest.glb"),
            ),
            (Format::Obj, read("obj/cornell_box/CornellBox-Original.obj")),
            // Hand-written: UVs and normals (the Cornell box has neither),
            // absolute and relative indices, a polygon, two groups.
            (Format::Obj, SMALL_OBJ.as_bytes().to_vec()),
        ]
    })
}

const SMALL_OBJ: &str =
    "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\
f 1/1/1 2/2/1 3/3/1 4/1/1\ng b\nv 2 0 0\nvt 0 1\nf -1/-1/-1 -2/-2/-1 -3/-3/-1\n";

#[derive(Clone, Debug)]
enum Edit {
    Truncate(f64),
    FlipBit(f64, u8),
    SetByte(f64, u8),
    /// Change the first ASCII digit at or after `at`: another digit, a long
    /// number, or a minus sign before it. Keeps JSON and OBJ parseable so
    /// the bad value goes deeper (e.g. OBJ relative indices before the
    /// first vertex).
    Digit(f64, u8),
    /// Copy `len` bytes from `from` to `to` (inserted).
    Splice(f64, f64, u16),
    Delete(f64, u16),
}

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0.0..1.0f64;
    // Digit edits weighted up: they keep the syntax and reach the decoders.
    prop_oneof![
        1 => at.clone().prop_map(Edit::Truncate),
        2 => (at.clone(), 0..8u8).prop_map(|(a, b)| Edit::FlipBit(a, b)),
        2 => (at.clone(), any::<u8>()).prop_map(|(a, v)| Edit::SetByte(a, v)),
        5 => (at.clone(), any::<u8>()).prop_map(|(a, v)| Edit::Digit(a, v)),
        1 => (at.clone(), at.clone(), 1..64u16).prop_map(|(a, b, n)| Edit::Splice(a, b, n)),
        1 => (at, 1..64u16).prop_map(|(a, n)| Edit::Delete(a, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, edit: &Edit) {
    let pos = |f: f64, len: usize| ((f * len as f64) as usize).min(len.saturating_sub(1));
    let len = bytes.len();
    if len == 0 {
        return;
    }
    match *edit {
        Edit::Truncate(f) => bytes.truncate(pos(f, len)),
        Edit::FlipBit(f, bit) => bytes[pos(f, len)] ^= 1 << bit,
        Edit::SetByte(f, v) => bytes[pos(f, len)] = v,
        Edit::Digit(f, v) => {
            let start = pos(f, len);
            if let Some(i) = (start..len)
                .chain(0..start)
                .find(|&i| bytes[i].is_ascii_digit())
            {
                match v % 4 {
                    0 => bytes[i] = b'0' + v % 10,
                    1 => {
                        bytes.splice(i..i + 1, b"4294967296".iter().copied());
                    }
                    2 => {
                        bytes.splice(i..i + 1, b"18446744073709551615".iter().copied());
                    }
                    _ => bytes.insert(i, b'-'),
                }
            }
        }
        Edit::Splice(from, to, n) => {
            let from = pos(from, len);
            let chunk: Vec<u8> = bytes[from..(from + n as usize).min(len)].to_vec();
            let to = pos(to, len);
            bytes.splice(to..to, chunk);
        }
        Edit::Delete(f, n) => {
            let at = pos(f, len);
            bytes.drain(at..(at + n as usize).min(len));
        }
    }
}

fn check(format: Format, bytes: &[u8]) -> Result<(), TestCaseError> {
    let options = LoadOptions::default();
    if let Ok(loaded) = load_scene_from_bytes(bytes, format, Path::new("mutated"), &options) {
        let scene = &loaded.scene;
        prop_assert!(scene.instances().count() > 0);
        for (_, inst) in scene.instances() {
            prop_assert!(inst.world_from_local.is_finite());
            prop_assert!(scene.model(inst.model).is_some());
        }
        prop_assert!(scene.world_bounds().is_valid());
    }
    Ok(())
}

#[test]
fn unmutated_seeds_load() {
    for (format, bytes) in seeds() {
        load_scene_from_bytes(bytes, *format, Path::new("seed"), &LoadOptions::default()).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_files_load_or_fail_cleanly(seed in 0..5usize, edits in prop::collection::vec(edit(), 1..5)) {
        let Some((format, original)) = seeds().get(seed) else { return Ok(()) };
        let mut bytes = original.clone();
        for e in &edits {
            apply(&mut bytes, e);
        }
        check(*format, &bytes)?;
    }
}
