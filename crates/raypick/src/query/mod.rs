//! Rays, query settings, and the queries of a [`Scene`](crate::Scene): the
//! closest hit ([`Scene::cast_ray`](crate::Scene::cast_ray)), any hit
//! ([`Scene::intersects`](crate::Scene::intersects)) and all hits
//! ([`Scene::cast_ray_all`](crate::Scene::cast_ray_all)), all three on one
//! traversal core.

mod all;
mod any;
mod closest;
#[cfg(all(test, target_arch = "x86_64"))]
mod isa_tests;
mod line_of_sight;
mod ray;
mod scope;
mod settings;
mod traverse;

pub use crate::isa::InstructionSet;
pub use ray::Ray;
pub use scope::{InstanceFilter, InstanceScope, Scoped};
pub use settings::{Backfaces, Kernel, RayCastSettings};
