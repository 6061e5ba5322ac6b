//! Files a scene file references (an OBJ's `mtllib`, a glTF buffer's
//! `uri`), read as untrusted input: regular files only, inside the scene
//! file's folder unless [`LoadOptions::allow_outside_folder`], and never
//! more bytes than a limit.

use std::io::Read;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::{LoadError, LoadOptions};

/// Why a referenced file was refused.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReferenceProblem {
    /// The reference leaves the scene file's folder (an absolute path, a
    /// `..` escape, or a symbolic link pointing out), and
    /// [`LoadOptions::allow_outside_folder`] is off.
    #[error("{} is outside the scene file's folder {}", resolved.display(), folder.display())]
    OutsideFolder {
        /// Where the reference leads (symbolic links followed).
        resolved: PathBuf,
        /// The scene file's folder.
        folder: PathBuf,
    },
    /// A device, FIFO, socket or folder: reading it could block or never
    /// end.
    #[error("{} is not a regular file", resolved.display())]
    NotRegularFile {
        /// Where the reference leads.
        resolved: PathBuf,
    },
    /// The file is larger than the limit for its kind.
    #[error("{} has {size} bytes, more than the limit of {limit}", resolved.display())]
    TooLarge {
        /// Where the reference leads.
        resolved: PathBuf,
        /// The file's size.
        size: u64,
        /// [`LoadOptions::max_reference_bytes`].
        limit: u64,
    },
}

/// Reads at most `take` bytes of the file `relative` names inside `base`
/// (the scene file's folder), after the checks above; a file larger than
/// [`LoadOptions::max_reference_bytes`] is refused. `reference` is the text
/// the scene file wrote, for the error. A missing or unreadable file is a
/// [`LoadError::Io`] naming it.
#[cfg_attr(not(any(feature = "obj", feature = "gltf")), allow(dead_code))]
pub(super) fn read(
    scene: &Path,
    base: &Path,
    reference: &str,
    relative: &Path,
    take: u64,
    options: &LoadOptions,
) -> Result<Vec<u8>, LoadError> {
    let refuse = |problem| LoadError::Reference {
        path: scene.to_owned(),
        reference: reference.to_owned(),
        problem,
    };
    let joined = base.join(relative);
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| LoadError::Io { path, source }
    };
    // Resolving follows symbolic links: a link inside the folder to a file
    // outside it is outside.
    let resolved = joined.canonicalize().map_err(io(&joined))?;
    if !options.allow_outside_folder {
        let folder = base.canonicalize().map_err(io(base))?;
        if !resolved.starts_with(&folder) {
            return Err(refuse(ReferenceProblem::OutsideFolder { resolved, folder }));
        }
    }
    // Checked before opening: opening a FIFO blocks until a writer comes.
    let metadata = std::fs::metadata(&resolved).map_err(io(&resolved))?;
    if !metadata.is_file() {
        return Err(refuse(ReferenceProblem::NotRegularFile { resolved }));
    }
    let limit = options.max_reference_bytes;
    if metadata.len() > limit {
        return Err(refuse(ReferenceProblem::TooLarge {
            resolved,
            size: metadata.len(),
            limit,
        }));
    }
    let take = take.min(limit);
    let file = std::fs::File::open(&resolved).map_err(io(&resolved))?;
    let mut bytes = Vec::with_capacity(metadata.len().min(take) as usize);
    // `take` bounds the read even if the file grows after the check.
    file.take(take)
        .read_to_end(&mut bytes)
        .map_err(io(&resolved))?;
    Ok(bytes)
}
