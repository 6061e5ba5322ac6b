//! Which instances and faces a query takes: the part of its settings that
//! ray casts, region selection and ID buffers share.

use std::fmt;

use super::settings::Backfaces;
use crate::scene::InstanceId;

/// An instance filter: the query skips every instance for which it returns
/// `false`. `Sync`, so one settings value serves a batch on many threads.
pub type InstanceFilter<'a> = &'a (dyn Fn(InstanceId) -> bool + Sync);

/// Which instances and faces a query takes: the `scope` of
/// [`RayCastSettings`](crate::RayCastSettings),
/// [`SelectSettings`](crate::SelectSettings) and
/// [`IdBufferSettings`](crate::idbuffer::IdBufferSettings), which accept the
/// same instances for the same scope. `Default`: both faces, every mask
/// bit, no filter.
///
/// Set it through the builders of [`Scoped`] on the settings
/// (`RayCastSettings::default().with_mask(0b10)`), or whole with
/// [`Scoped::with_scope`].
#[derive(Clone, Copy)]
pub struct InstanceScope<'a> {
    /// Backface policy: [`Backfaces::Cull`] takes only the front of the
    /// world-space winding.
    pub backfaces: Backfaces,
    /// Instances whose mask shares no bit with this are skipped.
    pub mask: u32,
    /// Instances for which this returns `false` are skipped (after the mask
    /// test, before any geometry is touched). `None` accepts every instance.
    pub filter: Option<InstanceFilter<'a>>,
}

impl Default for InstanceScope<'_> {
    fn default() -> Self {
        Self {
            backfaces: Backfaces::default(),
            mask: u32::MAX,
            filter: None,
        }
    }
}

impl fmt::Debug for InstanceScope<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("InstanceScope")
            .field("backfaces", &self.backfaces)
            .field("mask", &format_args!("{:#x}", self.mask))
            .field("filter", &self.filter.map(|_| "Fn(InstanceId) -> bool"))
            .finish()
    }
}

impl InstanceScope<'_> {
    /// Whether a query of this scope visits instance `id`, whose mask is
    /// `mask`: the masks share a bit and the filter, if any, returns `true`.
    #[inline(always)]
    pub fn accepts(&self, id: InstanceId, mask: u32) -> bool {
        mask & self.mask != 0 && self.filter.is_none_or(|f| f(id))
    }
}

/// Settings with an [`InstanceScope`]: the builders of its faces, mask and
/// filter, written once for every settings type that has one. Bring it in
/// scope (`use raypick::Scoped;`) to call them.
pub trait Scoped<'a>: Sized {
    /// The scope, to change in place.
    fn scope_mut(&mut self) -> &mut InstanceScope<'a>;

    /// With a whole scope.
    fn with_scope(mut self, scope: InstanceScope<'a>) -> Self {
        *self.scope_mut() = scope;
        self
    }
    /// With a backface policy (see [`InstanceScope::backfaces`]).
    fn with_backfaces(mut self, backfaces: Backfaces) -> Self {
        self.scope_mut().backfaces = backfaces;
        self
    }
    /// With a mask (see [`InstanceScope::mask`]).
    fn with_mask(mut self, mask: u32) -> Self {
        self.scope_mut().mask = mask;
        self
    }
    /// With an instance filter (see [`InstanceScope::filter`]).
    fn with_filter(mut self, filter: InstanceFilter<'a>) -> Self {
        self.scope_mut().filter = Some(filter);
        self
    }
}

impl<'a> Scoped<'a> for InstanceScope<'a> {
    fn scope_mut(&mut self) -> &mut InstanceScope<'a> {
        self
    }
}
