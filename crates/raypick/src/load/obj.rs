//! Wavefront OBJ through `tobj` with `GPU_LOAD_OPTIONS` semantics: faces
//! triangulated, one index per vertex (position, UV and normal unified);
//! line and point elements read apart (below).
//!
//! - Triangle order is the file's face order; a polygon `v0 v1 … vn` becomes
//!   the fan `(v0, v_{i+1}, v_{i+2})`, so `Hit::triangle` counts the file's
//!   triangles within the model.
//! - One model per tobj model (each `o`/`g`, and each `usemtl` change inside
//!   one when the `.mtl` names the material), instanced once with the
//!   identity and [`Source::Model`]`{ model: k }`, `k` in tobj's order.
//! - Vertices no face references are dropped (tobj's unified indexing
//!   keeps only referenced ones), so mesh vertex indices are per model, not
//!   the file's `v` numbers.
//! - A missing or unreadable `.mtl` is a note: picking needs no materials.
//!   One outside the OBJ's folder, not a regular file or too large is a
//!   [`LoadError::Reference`].
//! - Line elements (`l`, polylines: `l 1 2 3` is the segments `(1, 2)`,
//!   `(2, 3)`) and point elements (`p 1 2`: two points) are read by a pass
//!   of their own (tobj would make `l 1 2 3` a triangle and drops `p`):
//!   all of a file's become one more model of [`Mesh::lines`] and
//!   [`Mesh::points`] in file order, after tobj's models (source
//!   `{ model: k }` with `k` the number of tobj models), over the `v`
//!   positions they use in file order. Only the position of a `v/vt`
//!   reference counts. A `usemtl` without a name is ignored with a note.
//! - Bytes that are not UTF-8 are read as U+FFFD (with a note): harmless in
//!   a comment or a name; in a number the line fails to parse. Errors name
//!   the file's line.

use std::borrow::Cow;
use std::cell::RefCell;
use std::io::BufRead;
use std::path::Path;

use glam::{Affine3A, Vec2, Vec3};

use super::{mesh_error, Budget, LoadError, LoadOptions, Parsed, Placement};
use crate::mesh::Mesh;
use crate::scene::Source;

const TOBJ_OPTIONS: tobj::LoadOptions = tobj::GPU_LOAD_OPTIONS;

/// Parses OBJ text. `base` is the folder `.mtl` files are read from; `None`
/// for an in-memory load (then `mtllib` is a note).
pub(super) fn parse(
    bytes: &[u8],
    base: Option<&Path>,
    path: &Path,
    options: &LoadOptions,
) -> Result<Parsed, LoadError> {
    let obj_error = |line, source: tobj::LoadError| LoadError::Obj {
        path: path.to_owned(),
        line,
        source: Box::new(source),
    };
    let wires = read_wires(&String::from_utf8_lossy(bytes))
        .map_err(|(line, e)| obj_error(Some(line), e))?;
    let (text, dropped) = prepare(bytes);
    let bytes = text.as_bytes();
    check_face_indices(bytes).map_err(|(line, e)| obj_error(Some(line), e))?;
    let notes = RefCell::new(dropped);
    let refused = RefCell::new(None);
    let load_mtl = |mtl: &Path| load_mtl(base, mtl, path, options, &notes, &refused);
    let loaded = tobj::load_obj_buf(&mut &bytes[..], &TOBJ_OPTIONS, load_mtl);
    if let Some(e) = refused.into_inner() {
        return Err(e);
    }
    let (models, _materials) = loaded.map_err(|e| obj_error(first_failing_line(&text, e), e))?;
    let mut parsed = Parsed {
        notes: notes.into_inner(),
        ..Parsed::default()
    };
    let mut budget = Budget::new(path, options);
    for (k, model) in models.iter().enumerate() {
        let label = format!("model {k} '{}'", model.name);
        let m = &model.mesh;
        if m.indices.is_empty() {
            parsed.notes.push(format!("{label}: no triangles, skipped"));
            continue;
        }
        let vertex_count = m.positions.len() / 3;
        budget.vertices(vertex_count)?;
        budget.triangles(m.indices.len() / 3)?;
        let positions = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let mesh = Mesh::from_indices(positions, &m.indices).map_err(mesh_error(path, &label))?;
        // tobj pushes a UV (normal) only for face vertices that name one: a
        // model where some do and some do not gets a shorter list. Those
        // attributes cannot be matched to vertices, so they are dropped.
        let mesh = if m.texcoords.is_empty() {
            mesh
        } else if m.texcoords.len() / 2 != vertex_count {
            parsed.notes.push(format!(
                "{label}: only some vertices have texture coordinates, UVs dropped"
            ));
            mesh
        } else {
            let uvs = m.texcoords.chunks_exact(2).map(Vec2::from_slice).collect();
            mesh.with_uvs(uvs).map_err(mesh_error(path, &label))?
        };
        let mesh = if m.normals.is_empty() {
            mesh
        } else if m.normals.len() / 3 != vertex_count {
            parsed.notes.push(format!(
                "{label}: only some vertices have normals, normals dropped"
            ));
            mesh
        } else {
            let normals = m.normals.chunks_exact(3).map(Vec3::from_slice).collect();
            mesh.with_normals(normals)
                .map_err(mesh_error(path, &label))?
        };
        budget.instances(1)?;
        parsed.placements.push(Placement {
            mesh: parsed.meshes.len(),
            world_from_local: Affine3A::IDENTITY,
            source: Source::Model { model: k },
            entry: None,
        });
        parsed.meshes.push(mesh);
    }
    if let Some(wires) = wires {
        let label = "line and point elements";
        budget.vertices(wires.positions.len())?;
        budget.wires(wires.lines.len() + wires.points.len())?;
        let mesh = Mesh::from_primitives(wires.positions, Vec::new(), wires.lines, wires.points)
            .map_err(mesh_error(path, label))?;
        budget.instances(1)?;
        parsed.placements.push(Placement {
            mesh: parsed.meshes.len(),
            world_from_local: Affine3A::IDENTITY,
            source: Source::Model {
                model: models.len(),
            },
            entry: None,
        });
        parsed.meshes.push(mesh);
    }
    Ok(parsed)
}

/// The line and point elements of a file: segments and points over
/// `positions`, the `v` positions they use in file order.
#[derive(Debug)]
struct Wires {
    positions: Vec<Vec3>,
    lines: Vec<[u32; 2]>,
    points: Vec<u32>,
}

/// Reads every `l` (polyline: consecutive pairs) and `p` element, resolving
/// indices as tobj does (1-based, negative counts back from the last `v`
/// read so far; a positive one may name a `v` later in the file). `None`
/// when the file has none. Errors name the 1-based line: an index that is
/// not a number, zero or reaches before the first vertex or past the last
/// ([`tobj::LoadError::FaceParseError`],
/// [`tobj::LoadError::FaceVertexOutOfBounds`]), a `v` line whose first
/// three coordinates are not numbers
/// ([`tobj::LoadError::PositionParseError`]).
fn read_wires(text: &str) -> Result<Option<Wires>, (usize, tobj::LoadError)> {
    use tobj::LoadError::{FaceParseError, FaceVertexOutOfBounds, PositionParseError};
    let mut all: Vec<Vec3> = Vec::new();
    // (file vertex index, 0-based; line number) per element end.
    let mut lines: Vec<[(u64, usize); 2]> = Vec::new();
    let mut points: Vec<(u64, usize)> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let kind = words.next();
        match kind {
            Some("v") => {
                let mut xyz = [0.0f32; 3];
                for c in &mut xyz {
                    *c = words
                        .next()
                        .and_then(|w| w.parse().ok())
                        .ok_or((n + 1, PositionParseError))?;
                }
                all.push(Vec3::from(xyz));
            }
            Some("l" | "p") => {
                let mut previous = None;
                for word in words {
                    let part = word.split('/').next().unwrap_or(word);
                    let x: i64 = part.parse().map_err(|_| (n + 1, FaceParseError))?;
                    let index = match x {
                        0 => return Err((n + 1, FaceVertexOutOfBounds)),
                        x if x < 0 => u64::try_from(all.len() as i64 + x)
                            .map_err(|_| (n + 1, FaceVertexOutOfBounds))?,
                        x => x as u64 - 1,
                    };
                    if kind == Some("p") {
                        points.push((index, n + 1));
                    } else if let Some(a) = previous.replace(index) {
                        lines.push([(a, n + 1), (index, n + 1)]);
                    }
                }
            }
            _ => {}
        }
    }
    if lines.is_empty() && points.is_empty() {
        return Ok(None);
    }
    // Compact to the vertices used, in file order.
    let mut slot = vec![u32::MAX; all.len()];
    let mut used = |(index, line): (u64, usize)| -> Result<u32, (usize, tobj::LoadError)> {
        let i = usize::try_from(index)
            .ok()
            .filter(|&i| i < all.len())
            .ok_or((line, FaceVertexOutOfBounds))?;
        slot[i] = 0;
        Ok(i as u32)
    };
    let lines: Vec<[u32; 2]> = lines
        .into_iter()
        .map(|[a, b]| Ok([used(a)?, used(b)?]))
        .collect::<Result<_, _>>()?;
    let points: Vec<u32> = points
        .into_iter()
        .map(&mut used)
        .collect::<Result<_, _>>()?;
    let mut positions = Vec::new();
    for (i, s) in slot.iter_mut().enumerate() {
        if *s == 0 {
            *s = positions.len() as u32;
            positions.push(all[i]);
        }
    }
    let at = |i: u32| slot[i as usize];
    Ok(Some(Wires {
        positions,
        lines: lines.into_iter().map(|e| e.map(at)).collect(),
        points: points.into_iter().map(at).collect(),
    }))
}

/// Reads a `.mtl` named by `mtllib` only to let tobj split models at
/// material changes as it always does. A missing or malformed one is a
/// note; one the reference checks refuse (outside the folder, not a regular
/// file, too large) is stored in `refused`, the load's error.
fn load_mtl(
    base: Option<&Path>,
    mtl: &Path,
    scene: &Path,
    options: &LoadOptions,
    notes: &RefCell<Vec<String>>,
    refused: &RefCell<Option<LoadError>>,
) -> tobj::MTLLoadResult {
    let note = |what: String| {
        notes
            .borrow_mut()
            .push(format!("{}: {what}", mtl.display()))
    };
    let Some(base) = base else {
        note("material library not loaded (in-memory load)".into());
        return Err(tobj::LoadError::OpenFileFailed);
    };
    let reference = mtl.to_string_lossy();
    let text = match super::reference::read(scene, base, &reference, mtl, u64::MAX, options) {
        Ok(text) => text,
        Err(LoadError::Io { source, .. }) => {
            note(format!(
                "material library missing ({source}); materials ignored"
            ));
            return Err(tobj::LoadError::OpenFileFailed);
        }
        Err(e) => {
            refused.borrow_mut().get_or_insert(e);
            return Err(tobj::LoadError::OpenFileFailed);
        }
    };
    // tobj 4.0.5 panics (`try_into().unwrap()`) on a colour line with fewer
    // than three numbers; refuse such a file before it sees it.
    let short_colour = text.lines().map_while(Result::ok).position(|line| {
        let mut words = line.split_whitespace();
        matches!(words.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) && words.count() < 3
    });
    if let Some(line) = short_colour {
        note(format!(
            "line {}: colour with fewer than 3 components; materials ignored",
            line + 1
        ));
        return Err(tobj::LoadError::MaterialParseError);
    }
    tobj::load_mtl_buf(&mut &text[..]).inspect_err(|e| note(format!("{e}; materials ignored")))
}

/// The file's text as tobj should see it, and notes on what was changed:
/// bytes that are not UTF-8 become U+FFFD, and line elements (`l`, read by
/// [`read_wires`] instead) and `usemtl` lines without a name become empty
/// lines (so line numbers stay the file's). Borrowed when nothing changes.
fn prepare(bytes: &[u8]) -> (Cow<'_, str>, Vec<String>) {
    let text = String::from_utf8_lossy(bytes);
    let mut notes = Vec::new();
    if let Cow::Owned(_) = text {
        let bad = text.lines().position(|l| l.contains('\u{FFFD}'));
        notes.push(format!(
            "bytes that are not UTF-8 read as U+FFFD (first on line {})",
            bad.map_or(0, |l| l + 1)
        ));
    }
    let skipped = |line: &str| match line.split_whitespace().next() {
        Some("l") => Some("l"),
        Some("usemtl") if line.split_whitespace().nth(1).is_none() => Some("usemtl"),
        _ => None,
    };
    let mut counts = [0usize; 2];
    let mut first = [0usize; 2];
    for (n, line) in text.lines().enumerate() {
        if let Some(kind) = skipped(line) {
            let k = (kind == "usemtl") as usize;
            if counts[k] == 0 {
                first[k] = n + 1;
            }
            counts[k] += 1;
        }
    }
    if counts[1] > 0 {
        notes.push(format!(
            "{} usemtl without a material name ignored, from line {}",
            counts[1], first[1]
        ));
    }
    if counts == [0, 0] {
        return (text, notes);
    }
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        if skipped(line).is_some() {
            out.extend(line.chars().filter(|&c| c == '\r' || c == '\n'));
        } else {
            out.push_str(line);
        }
    }
    (Cow::Owned(out), notes)
}

/// The 1-based line where tobj's `error` arises: the shortest run of
/// first lines that tobj refuses with the same error (found by bisection;
/// tobj stops at the first line it cannot parse). Run only once a load has
/// failed. `None` when no prefix reproduces it.
fn first_failing_line(text: &str, error: tobj::LoadError) -> Option<usize> {
    let ends: Vec<usize> = text
        .match_indices('\n')
        .map(|(i, _)| i + 1)
        .chain((!text.ends_with('\n')).then_some(text.len()))
        .collect();
    let fails = |lines: usize| {
        let no_mtl = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
        let prefix = &text.as_bytes()[..ends[lines - 1]];
        tobj::load_obj_buf(&mut &prefix[..], &TOBJ_OPTIONS, no_mtl).err() == Some(error)
    };
    let (mut lo, mut hi) = (1, ends.len());
    if hi == 0 || !fails(hi) {
        return None;
    }
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if fails(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    Some(lo)
}

/// Checks every face (`f`) index before tobj sees it (line elements are
/// blanked by then and checked by [`read_wires`]), with
/// tobj's own rules for relative indices (counted from the `v`/`vt`/`vn`
/// lines read so far).
///
/// tobj 4.0.5 turns index `0` and relative indices reaching before the first
/// element into wrapped `usize` values: `usize::MAX` it then takes for "no
/// UV / normal" and silently drops, anything below overflows `vt * 2 + 1`
/// (a panic in debug builds; regression cases in the tests below). Positive
/// indices are bounded here only by `u32::MAX` (tobj itself reports those
/// past the end, which may be defined later in the file).
fn check_face_indices(bytes: &[u8]) -> Result<(), (usize, tobj::LoadError)> {
    use tobj::LoadError::{FaceNormalOutOfBounds, FaceTexCoordOutOfBounds, FaceVertexOutOfBounds};
    const ERRORS: [tobj::LoadError; 3] = [
        FaceVertexOutOfBounds,
        FaceTexCoordOutOfBounds,
        FaceNormalOutOfBounds,
    ];
    let mut counts = [0i64; 3];
    for (n, line) in bytes.lines().enumerate() {
        // tobj stops at the first line that is not UTF-8 with its own error.
        let Ok(line) = line else { return Ok(()) };
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                for word in words {
                    for (kind, part) in word.split('/').enumerate().take(3) {
                        // Unparsable parts are tobj's FaceParseError.
                        let Ok(x) = part.parse::<i64>() else { continue };
                        let ok = if x < 0 {
                            counts[kind] + x >= 0
                        } else {
                            x != 0 && x <= u32::MAX as i64
                        };
                        if !ok {
                            return Err((n + 1, ERRORS[kind]));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Parsed, LoadError> {
        parse(
            text.as_bytes(),
            None,
            Path::new("test.obj"),
            &LoadOptions::default(),
        )
    }

    #[test]
    fn polygons_fan_from_their_first_vertex_in_file_order() {
        let p =
            load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 1 0\nf 1 2 3\nf 1 2 3 4 5\n").unwrap();
        let mesh = &p.meshes[0];
        let tri = |i: usize| mesh.triangle_positions(i);
        let v = |x: f32, y: f32| Vec3::new(x, y, 0.0);
        assert_eq!(mesh.triangles().len(), 4);
        assert_eq!(tri(0), [v(0., 0.), v(1., 0.), v(1., 1.)]);
        assert_eq!(tri(1), [v(0., 0.), v(1., 0.), v(1., 1.)]);
        assert_eq!(tri(2), [v(0., 0.), v(1., 1.), v(0., 1.)]);
        assert_eq!(tri(3), [v(0., 0.), v(0., 1.), v(-1., 1.)]);
    }

    #[test]
    fn relative_indices_count_back_from_the_last_vertex() {
        let p = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -4 -3 -1\n").unwrap();
        let mesh = &p.meshes[0];
        assert_eq!(mesh.triangle_positions(1)[2], Vec3::splat(5.0));
    }

    #[test]
    fn index_zero_and_reaching_before_the_first_vertex_are_errors_not_panics() {
        for text in [
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-2 2/1 3/1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//0 2//1 3//1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n",
            // These two panicked inside tobj without the check.
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-3 2/1 3/1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//-5 2//1 3//1\n",
        ] {
            let err = load(text).err().expect(text);
            assert!(
                matches!(
                    err,
                    LoadError::Obj {
                        line: Some(4 | 5),
                        ..
                    }
                ),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn mixed_uv_presence_drops_uvs_with_a_note() {
        let p = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3\n").unwrap();
        assert!(p.meshes[0].uvs().is_none());
        assert!(
            p.notes.iter().any(|n| n.contains("UVs dropped")),
            "{:?}",
            p.notes
        );
    }

    #[test]
    fn nan_position_is_a_mesh_error() {
        let err = load("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
            .err()
            .unwrap();
        assert!(matches!(err, LoadError::Mesh { ref mesh, .. } if mesh.starts_with("model 0")));
    }
}
