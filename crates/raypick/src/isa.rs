//! The instruction set a query runs in, chosen once per process at run
//! time: AVX2 where the CPU has it (256-bit node tests and eight-lane
//! triangle packets), else the x86-64 baseline (SSE2, four lanes). A
//! dependent gets the fast path with no build flags, and the command runs
//! on any x86-64.
//!
//! Each query is written once, generic over [`Isa`], and [`dispatch`] runs
//! it either as-is or inside a function compiled with AVX2 enabled. Only
//! code *inlined* into that function is compiled for AVX2: a closure or
//! function it calls out of line is compiled for the baseline (and the AVX
//! intrinsics in it would become calls). So everything on the query path is
//! `#[inline(always)]`, closures included; docs/benchmarks.md shows how to
//! check the generated code (the AVX2 instances are VEX-encoded throughout
//! and call nothing on the hot path).
//!
//! FMA stays off: glam fuses some products (cross products among them)
//! when it is enabled, which would change results. Both paths perform the
//! same IEEE operations in the same order, so their answers are the same
//! bits (`query::tests::isa`).
//!
//! Setting the environment variable `RAYPICK_ISA=baseline` before the first
//! query forces the baseline path (for comparisons and the bench); the
//! variable is read once.

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction set the query code is compiled for.
pub(crate) trait Isa: Copy + 'static {
    /// Eight lanes at a time: the node test in 256-bit registers and a
    /// leaf's triangle packets two at a time.
    const WIDE: bool;

    /// Runs `f` in this instruction set as a call of its own, never
    /// inlined: for an inner loop (a leaf, an instance's model walk) that
    /// should have the registers to itself rather than share them with the
    /// loop around it, whose state is then saved once per call instead of
    /// spilled inside the inner loop.
    fn call<F: PerIsa>(f: F) -> F::Output;
}

/// The target's baseline (SSE2 on x86-64): four lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Baseline;

impl Isa for Baseline {
    const WIDE: bool = false;
    #[inline(always)]
    fn call<F: PerIsa>(f: F) -> F::Output {
        run_baseline_apart(f)
    }
}

#[inline(never)]
fn run_baseline_apart<F: PerIsa>(f: F) -> F::Output {
    f.run::<Baseline>()
}

/// AVX2, without FMA. Code generic over [`Isa`] is instantiated with it only
/// inside [`dispatch`]'s AVX2 function, on a CPU that has AVX2, which is
/// what makes the AVX intrinsics of the eight-lane code safe to run.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Isa for Avx2 {
    const WIDE: bool = true;
    #[inline(always)]
    fn call<F: PerIsa>(f: F) -> F::Output {
        // SAFETY: `Avx2` code runs only on a CPU with AVX2 (see the type).
        unsafe { run_avx2_apart(f) }
    }
}

/// [`run_avx2`], never inlined (for [`Isa::call`]).
///
/// # Safety
///
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn run_avx2_apart<F: PerIsa>(f: F) -> F::Output {
    f.run::<Avx2>()
}

/// A computation compiled once per instruction set. `run` must be
/// `#[inline(always)]` (and so must everything it calls on the hot path),
/// so that the AVX2 instance is compiled for AVX2.
pub(crate) trait PerIsa {
    /// What it returns.
    type Output;
    /// The computation in instruction set `I`.
    fn run<I: Isa>(self) -> Self::Output;
}

/// Runs `f` in AVX2 when the CPU has it (and `RAYPICK_ISA=baseline` is not
/// set), else in the baseline.
#[inline(always)]
pub(crate) fn dispatch<F: PerIsa>(f: F) -> F::Output {
    #[cfg(target_arch = "x86_64")]
    if chosen() == InstructionSet::Avx2 {
        // SAFETY: `chosen` returns AVX2 only when the CPU has it.
        return unsafe { run_avx2(f) };
    }
    f.run::<Baseline>()
}

/// `f` compiled with AVX2 enabled.
///
/// # Safety
///
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn run_avx2<F: PerIsa>(f: F) -> F::Output {
    f.run::<Avx2>()
}

/// Whether this CPU has AVX2 (std caches the answer).
#[cfg(target_arch = "x86_64")]
pub(crate) fn cpu_has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2")
}

/// The instruction set queries run in.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InstructionSet {
    /// The target's baseline: SSE2 on x86-64, four lanes.
    Baseline,
    /// AVX2 (without FMA): eight lanes.
    Avx2,
}

impl InstructionSet {
    /// The instruction set this process's queries run in: AVX2 when the
    /// CPU has it, unless the environment variable `RAYPICK_ISA` was
    /// `baseline` at the first query (read once).
    pub fn current() -> Self {
        chosen()
    }

    /// A short name: `"avx2"` or `"baseline"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "avx2",
        }
    }
}

/// 0 until chosen, then 1 + the [`InstructionSet`] index.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

/// The instruction set, chosen on the first call (one relaxed load after).
#[inline(always)]
fn chosen() -> InstructionSet {
    match CHOSEN.load(Ordering::Relaxed) {
        1 => InstructionSet::Baseline,
        2 => InstructionSet::Avx2,
        _ => choose(),
    }
}

#[cold]
fn choose() -> InstructionSet {
    let forced = std::env::var_os("RAYPICK_ISA").is_some_and(|v| v == "baseline");
    #[cfg(target_arch = "x86_64")]
    let set = if !forced && cpu_has_avx2() {
        InstructionSet::Avx2
    } else {
        InstructionSet::Baseline
    };
    #[cfg(not(target_arch = "x86_64"))]
    let set = {
        let _ = forced;
        InstructionSet::Baseline
    };
    CHOSEN.store(1 + set as u8, Ordering::Relaxed);
    set
}
