//! The vector path a hot loop runs on, chosen at run time, and the lane
//! arrays its loops are written in.
//!
//! The wheel is built for the baseline target (x86-64 with SSE2, aarch64 with
//! NEON); [`widest`] runs a closure compiled again for the active [`Path`]:
//! AVX-512F with FMA or AVX2 with FMA on x86_64, NEON on aarch64 (its
//! baseline, FMA included), the baseline otherwise ([`Path::Scalar`]). The
//! path is the widest the processor has, detected once, unless `VLFS_SIMD`
//! names another ([`active`]). The loops it is used on are elementwise (no
//! reductions across lanes; a fused multiply-add only where asked for,
//! [`Lanes::mul_add`], which Rust never forms by itself; scalar work inside,
//! such as libm's `sin_cos` or a test, is the same on every path), so every
//! path gives bitwise the same result. The closure is handed the path, a
//! constant in each compiled copy, so a kernel can fit its tiles and
//! accumulators to the path's registers without changing any sum's order.
//!
//! Why not `pulp` (in faer's tree): its dispatch is this one (a closure
//! inlined into a `#[target_feature]` function), but its kernels are written
//! in its own vector types of one register width each, where these are plain
//! loops over `Lanes<W>` that LLVM vectorises for whatever width the path
//! has; and its AVX-512 level needs the whole x86-64-v4 set, where these
//! kernels need AVX-512F only. The same instructions, more code; not measured.

use std::sync::atomic::{AtomicU8, Ordering};

use crate::error::{Error, Result};

/// The instruction set a [`widest`] closure is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Path {
    /// AVX-512F and FMA (x86_64): 32 registers of 8 `f64`.
    Avx512,
    /// AVX2 and FMA (x86_64): 16 registers of 4 `f64`.
    Avx2,
    /// NEON (aarch64, FMA included): 32 registers of 2 `f64`.
    Neon,
    /// The baseline target with nothing added: on x86_64 SSE2 (16 registers of
    /// 2 `f64`) and libm's `fma`, correctly rounded and slow.
    Scalar,
}

impl Path {
    /// Every path, widest first.
    pub const ALL: [Path; 4] = [Path::Avx512, Path::Avx2, Path::Neon, Path::Scalar];

    /// Its name, the value of `VLFS_SIMD` that forces it.
    pub const fn name(self) -> &'static str {
        match self {
            Path::Avx512 => "avx512",
            Path::Avx2 => "avx2",
            Path::Neon => "neon",
            Path::Scalar => "scalar",
        }
    }

    /// The path named `name` ([`Path::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|path| path.name() == name)
    }

    /// Whether this processor can run it.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "aarch64")]
            Path::Neon => true,
            Path::Scalar => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// Number of vector registers.
    pub const fn registers(self) -> usize {
        match self {
            Path::Avx512 | Path::Neon => 32,
            Path::Avx2 | Path::Scalar => 16,
        }
    }

    /// Number of `f64` a vector register holds.
    pub const fn register_width(self) -> usize {
        match self {
            Path::Avx512 => 8,
            Path::Avx2 => 4,
            Path::Neon | Path::Scalar => 2,
        }
    }

    /// Whether `arrays` lane arrays of `w` lanes ([`Lanes<W>`]) and `spare`
    /// more registers fit in the path's registers (a kernel's tile without spills).
    pub const fn holds(self, arrays: usize, w: usize, spare: usize) -> bool {
        arrays * w.div_ceil(self.register_width()) + spare <= self.registers()
    }

    fn code(self) -> u8 {
        match self {
            Path::Avx512 => 1,
            Path::Avx2 => 2,
            Path::Neon => 3,
            Path::Scalar => 4,
        }
    }

    fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|path| path.code() == code)
    }
}

impl std::fmt::Display for Path {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The paths this processor can run, widest first.
pub fn available() -> Vec<Path> {
    Path::ALL.into_iter().filter(|p| p.is_available()).collect()
}

/// The environment variable that forces a path.
pub const VARIABLE: &str = "VLFS_SIMD";

/// [`Path::code`] of the active path, or 0 before the first [`active`].
static ACTIVE: AtomicU8 = AtomicU8::new(0);

/// The path [`widest`] runs on: the one `VLFS_SIMD` names, or the widest
/// available if it is unset or empty. Read once; [`Error::Simd`] if it names
/// no path or one this processor lacks (every later call says so again).
/// [`crate::Model::new`] calls it, so a model is never stepped on a path
/// other than the one asked for.
pub fn active() -> Result<Path> {
    if let Some(path) = Path::from_code(ACTIVE.load(Ordering::Relaxed)) {
        return Ok(path);
    }
    let value = std::env::var_os(VARIABLE).unwrap_or_default();
    let path = if value.is_empty() {
        available()[0]
    } else {
        let name = value.to_string_lossy();
        let refused = |known: bool| Error::Simd {
            value: name.to_string(),
            known,
            available: available().into_iter().map(Path::name).collect(),
        };
        match Path::from_name(&name) {
            Some(path) if path.is_available() => path,
            Some(_) => return Err(refused(true)),
            None => return Err(refused(false)),
        }
    };
    ACTIVE.store(path.code(), Ordering::Relaxed);
    Ok(path)
}

/// Makes `path` the active one; [`Error::Simd`] if the processor lacks it.
#[cfg(test)]
pub(crate) fn force(path: Path) -> Result<()> {
    if !path.is_available() {
        return Err(Error::Simd {
            value: path.name().to_string(),
            known: true,
            available: available().into_iter().map(Path::name).collect(),
        });
    }
    ACTIVE.store(path.code(), Ordering::Relaxed);
    Ok(())
}

/// The active path for [`widest`]: the widest available where [`active`]
/// refuses `VLFS_SIMD` (code that never made a [`crate::Model`]).
#[inline(always)]
fn current() -> Path {
    match Path::from_code(ACTIVE.load(Ordering::Relaxed)) {
        Some(path) => path,
        None => active().unwrap_or_else(|_| available()[0]),
    }
}

/// Width of [`Lanes`]: one AVX-512 vector of `f64`, two AVX2 ones, four SSE2
/// ones; the widest lock-step group.
pub(crate) const LANES: usize = 8;

/// A lane count `W`, for the alignment of [`Lanes<W>`] ([`Aligned`]).
pub(crate) struct Width<const W: usize>;

/// The alignment of [`Lanes<W>`]: the largest power of two that divides its
/// size, `8 W` bytes, up to a cache line (64 bytes), so `[Lanes<W>]` has no
/// padding between the lane arrays and a vector of 1, 2, 4 or 8 lanes never
/// straddles two cache lines.
pub(crate) trait Aligned {
    /// A zero-sized type of that alignment.
    type Unit: Copy + std::fmt::Debug + PartialEq;
}

macro_rules! alignment {
    ($($unit:ident = $bytes:literal for $($w:literal),+;)*) => {
        $(
            #[doc = concat!("Zero bytes aligned to ", $bytes, ".")]
            #[derive(Debug, Clone, Copy, PartialEq)]
            #[repr(align($bytes))]
            pub(crate) struct $unit;
            $(impl Aligned for Width<$w> {
                type Unit = $unit;
            })+
        )*
    };
}

alignment! {
    Align8 = 8 for 1, 3;
    Align16 = 16 for 2, 6;
    Align32 = 32 for 4;
    Align64 = 64 for 8, 16, 24, 32;
}

/// `W` values (by default [`LANES`]) and lane-wise arithmetic on them: each
/// operation is one AVX-512 instruction a vector of 8 lanes or fewer in a
/// [`widest`] closure (twice as many AVX2 ones for 8, ...), the same IEEE
/// operation in every lane whatever the extension and whatever `W`. Aligned
/// to its size up to a cache line ([`Aligned`]), with no padding.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub(crate) struct Lanes<const W: usize = LANES>(
    pub(crate) [f64; W],
    [<Width<W> as Aligned>::Unit; 0],
)
where
    Width<W>: Aligned;

impl<const W: usize> Lanes<W>
where
    Width<W>: Aligned,
{
    pub(crate) const ZERO: Self = Self([0.0; W], []);
    /// Evaluated (at compile time) where `[Lanes<W>]` is viewed as `f64`s:
    /// no padding, the size `8 W`.
    const UNPADDED: () = assert!(
        std::mem::size_of::<Self>() == 8 * W,
        "no padding: the size 8 W a multiple of the alignment"
    );

    /// The lanes `values`.
    #[inline(always)]
    pub(crate) const fn new(values: [f64; W]) -> Self {
        Self(values, [])
    }

    #[inline(always)]
    pub(crate) fn splat(value: f64) -> Self {
        Self::new([value; W])
    }

    /// Lanes `part H .. (part + 1) H` (`H` divides `W`): a kernel's tile a
    /// register wide.
    #[inline(always)]
    pub(crate) fn part<const H: usize>(&self, part: usize) -> Lanes<H>
    where
        Width<H>: Aligned,
    {
        let mut out = Lanes::ZERO;
        out.0.copy_from_slice(&self.0[part * H..(part + 1) * H]);
        out
    }

    /// Sets lanes `part H .. (part + 1) H` to `value` ([`Lanes::part`]).
    #[inline(always)]
    pub(crate) fn set_part<const H: usize>(&mut self, part: usize, value: Lanes<H>)
    where
        Width<H>: Aligned,
    {
        self.0[part * H..(part + 1) * H].copy_from_slice(&value.0);
    }
}

macro_rules! lane_wise {
    ($trait:ident, $method:ident, $assign:tt) => {
        impl<const W: usize> std::ops::$trait for Lanes<W>
        where
            Width<W>: Aligned,
        {
            type Output = Self;

            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut out = self.0;
                for (o, b) in out.iter_mut().zip(other.0) {
                    *o $assign b;
                }
                Self::new(out)
            }
        }
    };
}

lane_wise!(Add, add, +=);
lane_wise!(Sub, sub, -=);
lane_wise!(Mul, mul, *=);
lane_wise!(Div, div, /=);

impl<const W: usize> Lanes<W>
where
    Width<W>: Aligned,
{
    /// Lane-wise [`f64::max`] (a NaN lane takes the other operand).
    #[inline(always)]
    pub(crate) fn max(self, other: Self) -> Self {
        let mut out = self.0;
        for (o, b) in out.iter_mut().zip(other.0) {
            *o = o.max(b);
        }
        Self::new(out)
    }

    /// Lane-wise `self * a + b` rounded once ([`f64::mul_add`]): one FMA
    /// instruction in a [`widest`] closure, libm's correctly rounded `fma`
    /// elsewhere (slow without FMA hardware), the same bits on every path.
    /// (A plain loop: `std::array::from_fn` is not always inlined, and out of
    /// line it is compiled without FMA.)
    #[inline(always)]
    pub(crate) fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self.0;
        for ((o, a), b) in out.iter_mut().zip(a.0).zip(b.0) {
            *o = o.mul_add(a, b);
        }
        Self::new(out)
    }

    /// Lane-wise [`f64::min`] (a NaN lane takes the other operand).
    #[inline(always)]
    pub(crate) fn min(self, other: Self) -> Self {
        let mut out = self.0;
        for (o, b) in out.iter_mut().zip(other.0) {
            *o = o.min(b);
        }
        Self::new(out)
    }
}

/// `lanes` as one slice of `f64`, the lane arrays end to end. An elementwise
/// loop over it is vectorised in plain loads and stores; over the lane arrays
/// themselves, LLVM may vectorise it across them, in gathers and scatters.
#[inline(always)]
pub(crate) fn flat<const W: usize>(lanes: &[Lanes<W>]) -> &[f64]
where
    Width<W>: Aligned,
{
    let () = Lanes::<W>::UNPADDED;
    // SAFETY: `Lanes<W>` is `repr(C)` around `[f64; W]` and a zero-sized
    // field, with no padding (checked at compile time just above).
    unsafe { std::slice::from_raw_parts(lanes.as_ptr().cast(), lanes.len() * W) }
}

/// [`flat`], mutable.
#[inline(always)]
pub(crate) fn flat_mut<const W: usize>(lanes: &mut [Lanes<W>]) -> &mut [f64]
where
    Width<W>: Aligned,
{
    let () = Lanes::<W>::UNPADDED;
    // SAFETY: as in `flat`.
    unsafe { std::slice::from_raw_parts_mut(lanes.as_mut_ptr().cast(), lanes.len() * W) }
}

/// `values` as lanes of width 1 (a run of its own as a lock-step group).
#[inline(always)]
pub(crate) fn single(values: &[f64]) -> &[Lanes<1>] {
    let () = Lanes::<1>::UNPADDED;
    // SAFETY: `Lanes<1>` is `repr(C)` around one `f64` and a zero-sized field
    // aligned to 8, the size and alignment of an `f64`.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast(), values.len()) }
}

/// [`single`], mutable.
#[inline(always)]
pub(crate) fn single_mut(values: &mut [f64]) -> &mut [Lanes<1>] {
    let () = Lanes::<1>::UNPADDED;
    // SAFETY: as in `single`.
    unsafe { std::slice::from_raw_parts_mut(values.as_mut_ptr().cast(), values.len()) }
}

/// Calls `f` with the active [`Path`] from a function compiled for that path
/// (`f` is inlined into it, and the path is a constant there).
#[inline(always)]
pub(crate) fn widest<R>(f: impl FnOnce(Path) -> R) -> R {
    match current() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the active path is one the processor has (`active`, `force`).
        Path::Avx512 => unsafe { with_avx512(f) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Path::Avx2 => unsafe { with_avx2(f) },
        // NEON and FMA are aarch64's baseline: nothing to enable.
        #[cfg(target_arch = "aarch64")]
        Path::Neon => f(Path::Neon),
        _ => f(Path::Scalar),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
unsafe fn with_avx512<R>(f: impl FnOnce(Path) -> R) -> R {
    f(Path::Avx512)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn with_avx2<R>(f: impl FnOnce(Path) -> R) -> R {
    f(Path::Avx2)
}

/// Held while a test switches paths.
#[cfg(test)]
fn switching() -> std::sync::MutexGuard<'static, ()> {
    static SWITCHING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    SWITCHING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// `f()` on every available path in turn, widest first, with the active path
/// restored after; one caller at a time (tests run on threads).
#[cfg(test)]
pub(crate) fn on_every_path<T>(mut f: impl FnMut() -> T) -> Vec<(Path, T)> {
    let _one = switching();
    struct Restore(Path);
    impl Drop for Restore {
        fn drop(&mut self) {
            force(self.0).expect("the path was available");
        }
    }
    let _restore = Restore(current());
    available()
        .into_iter()
        .map(|path| {
            force(path).expect("an available path");
            (path, f())
        })
        .collect()
}

/// Asserts that `f()` gives bitwise the same values on every available path.
#[cfg(test)]
pub(crate) fn assert_same_bits_on_every_path(context: &str, f: impl FnMut() -> Vec<f64>) {
    let results = on_every_path(f);
    let bits = |values: &[f64]| values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let (first, want) = &results[0];
    assert!(!want.is_empty(), "{context}: nothing to compare");
    for (path, got) in &results[1..] {
        assert!(
            bits(got) == bits(want),
            "{context}: the {path} path differs from the {first} path"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The size `8 W`, no padding, the alignment the largest power of two
    /// dividing it up to 64, and [`flat`] the values end to end.
    fn check<const W: usize>(alignment: usize)
    where
        Width<W>: Aligned,
    {
        assert_eq!(std::mem::size_of::<Lanes<W>>(), 8 * W);
        assert_eq!(std::mem::align_of::<Lanes<W>>(), alignment);
        let lanes: Vec<Lanes<W>> = (0..3)
            .map(|k| Lanes::new(std::array::from_fn(|l| (k * W + l) as f64)))
            .collect();
        let values: Vec<f64> = (0..3 * W).map(|v| v as f64).collect();
        assert_eq!(flat(&lanes), &values[..]);
    }

    #[test]
    fn every_available_path_is_run_and_the_active_one_restored() {
        // Outside `on_every_path` the active path is the one it restores.
        let active = || {
            let _one = switching();
            current()
        };
        let before = active();
        let seen = on_every_path(|| widest(|path| path));
        let paths: Vec<Path> = seen.iter().map(|&(path, _)| path).collect();
        assert_eq!(paths, available());
        assert!(seen.iter().all(|&(forced, ran)| forced == ran));
        assert_eq!(*paths.last().unwrap(), Path::Scalar);
        assert_eq!(active(), before);
        for path in Path::ALL {
            assert_eq!(Path::from_name(path.name()), Some(path));
        }
    }

    #[test]
    fn a_path_the_processor_lacks_is_refused_by_name() {
        #[cfg(target_arch = "x86_64")]
        let missing = Path::Neon;
        #[cfg(not(target_arch = "x86_64"))]
        let missing = Path::Avx512;
        let message = force(missing).unwrap_err().to_string();
        let names: Vec<&str> = available().into_iter().map(Path::name).collect();
        assert!(
            message.starts_with(&format!("VLFS_SIMD=\"{missing}\"")),
            "{message}"
        );
        assert!(message.contains(&names.join(", ")), "{message}");
        let unknown = Error::Simd {
            value: "sse9".into(),
            known: false,
            available: names,
        };
        let message = unknown.to_string();
        assert!(message.contains("not a vector path (one of avx512, avx2, neon, scalar)"));
    }

    #[test]
    fn lanes_of_every_width_are_unpadded_and_aligned_to_their_size() {
        check::<1>(8);
        check::<2>(16);
        check::<3>(8);
        check::<4>(32);
        check::<6>(16);
        check::<8>(64);
        check::<16>(64);
        let values = [1.0, 2.0, 3.0];
        assert_eq!(flat(single(&values)), &values);
    }
}
