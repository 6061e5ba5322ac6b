//! What a query accepts: range, kernel, and its instance scope (faces, mask
//! and instance filter).

use super::scope::{InstanceScope, Scoped};

/// Whether triangles seen from behind count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Backfaces {
    /// Both sides hit (what an editor's pick wants).
    #[default]
    Include,
    /// Only the front of the world-space winding hits.
    Cull,
}

/// Which ray/triangle kernel a query uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Kernel {
    /// Möller–Trumbore: the fast baseline; leaks on rays aimed exactly at
    /// shared edges and vertices.
    MollerTrumbore,
    /// Woop–Benthin–Wald with the f64 fallback: never leaks between
    /// triangles sharing an edge. The default: a missed click on an edge is a
    /// visible bug, and it costs little more per pick (docs/benchmarks.md).
    #[default]
    Watertight,
}

impl Kernel {
    /// Every kernel, the default last.
    pub const ALL: [Kernel; 2] = [Kernel::MollerTrumbore, Kernel::Watertight];

    /// The kernel's short name, as the command line spells it: `"mt"` or
    /// `"watertight"`.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::MollerTrumbore => "mt",
            Kernel::Watertight => "watertight",
        }
    }
}

/// Settings of a query, taken by every query of a [`Scene`](crate::Scene)
/// (closest, bare, any, all). `Default` gives `t ∈ [0, ∞]`, the watertight
/// kernel and [`InstanceScope::default`] (both faces, every mask bit, no
/// filter); faces, mask and filter are set with the builders of
/// [`Scoped`].
#[derive(Clone, Copy, Debug)]
pub struct RayCastSettings<'a> {
    /// Smallest accepted `t` (inclusive), in units of the ray direction.
    pub t_min: f32,
    /// Largest accepted `t` (inclusive).
    pub t_max: f32,
    /// Triangle kernel.
    pub kernel: Kernel,
    /// Faces, mask and instance filter.
    pub scope: InstanceScope<'a>,
}

impl Default for RayCastSettings<'_> {
    fn default() -> Self {
        Self {
            t_min: 0.0,
            t_max: f32::INFINITY,
            kernel: Kernel::default(),
            scope: InstanceScope::default(),
        }
    }
}

impl RayCastSettings<'_> {
    /// With a smallest `t`.
    pub fn with_t_min(self, t_min: f32) -> Self {
        Self { t_min, ..self }
    }
    /// With a largest `t`.
    pub fn with_t_max(self, t_max: f32) -> Self {
        Self { t_max, ..self }
    }
    /// With a kernel.
    pub fn with_kernel(self, kernel: Kernel) -> Self {
        Self { kernel, ..self }
    }
}

impl<'a> Scoped<'a> for RayCastSettings<'a> {
    fn scope_mut(&mut self) -> &mut InstanceScope<'a> {
        &mut self.scope
    }
}
