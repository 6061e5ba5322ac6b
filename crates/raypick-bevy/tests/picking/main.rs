//! The backend and the system parameter in headless apps (no window, no
//! renderer): against Bevy's own `MeshRayCast` and backend on the same
//! worlds, against raypick's f64 oracle where the two differ, and across
//! edits between frames.

mod backend;
mod differences;
mod edits;
mod parity;
mod support;
