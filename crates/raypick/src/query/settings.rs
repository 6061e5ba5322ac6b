//! What a query accepts: range, faces, kernel, mask and instance filter.

use std::fmt;

use crate::scene::InstanceId;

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

/// An instance filter: the query skips every instance for which it returns
/// `false`. `Sync`, so one settings value serves a batch on many threads.
pub type InstanceFilter<'a> = &'a (dyn Fn(InstanceId) -> bool + Sync);

/// Settings of a query, taken by every query of a [`Scene`](crate::Scene)
/// (closest, bare, any, all). `Default` gives `t ∈ [0, ∞]`, both faces, the
/// watertight kernel, every mask bit and no filter.
#[derive(Clone, Copy)]
pub struct RayCastSettings<'a> {
    /// Smallest accepted `t` (inclusive), in units of the ray direction.
    pub t_min: f32,
    /// Largest accepted `t` (inclusive).
    pub t_max: f32,
    /// Backface policy.
    pub backfaces: Backfaces,
    /// Triangle kernel.
    pub kernel: Kernel,
    /// Instances whose mask shares no bit with this are skipped.
    pub mask: u32,
    /// Instances for which this returns `false` are skipped (after the mask
    /// test, before any geometry is touched). `None` accepts every instance.
    pub filter: Option<InstanceFilter<'a>>,
}

impl Default for RayCastSettings<'_> {
    fn default() -> Self {
        Self {
            t_min: 0.0,
            t_max: f32::INFINITY,
            backfaces: Backfaces::default(),
            kernel: Kernel::default(),
            mask: u32::MAX,
            filter: None,
        }
    }
}

impl fmt::Debug for RayCastSettings<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RayCastSettings")
            .field("t_min", &self.t_min)
            .field("t_max", &self.t_max)
            .field("backfaces", &self.backfaces)
            .field("kernel", &self.kernel)
            .field("mask", &format_args!("{:#x}", self.mask))
            .field("filter", &self.filter.map(|_| "Fn(InstanceId) -> bool"))
            .finish()
    }
}

impl<'a> RayCastSettings<'a> {
    /// With a smallest `t`.
    pub fn with_t_min(self, t_min: f32) -> Self {
        Self { t_min, ..self }
    }
    /// With a largest `t`.
    pub fn with_t_max(self, t_max: f32) -> Self {
        Self { t_max, ..self }
    }
    /// With a backface policy.
    pub fn with_backfaces(self, backfaces: Backfaces) -> Self {
        Self { backfaces, ..self }
    }
    /// With a kernel.
    pub fn with_kernel(self, kernel: Kernel) -> Self {
        Self { kernel, ..self }
    }
    /// With a mask.
    pub fn with_mask(self, mask: u32) -> Self {
        Self { mask, ..self }
    }
    /// With an instance filter (see [`RayCastSettings::filter`]).
    pub fn with_filter(self, filter: InstanceFilter<'a>) -> Self {
        Self {
            filter: Some(filter),
            ..self
        }
    }

    /// Whether the query visits `id`, whose mask is `mask`.
    #[inline(always)]
    pub(crate) fn accepts(&self, id: InstanceId, mask: u32) -> bool {
        mask & self.mask != 0 && self.filter.is_none_or(|f| f(id))
    }
}
