//! Runtime choice of the widest x86 vector extension for a hot loop.
//!
//! The wheel is built for baseline x86-64 (SSE2); [`widest`] runs a closure
//! compiled again with AVX-512F or AVX2 enabled when the processor has them.
//! The loops it is used on are elementwise (no reductions across lanes; a
//! fused multiply-add only where asked for, [`Lanes::mul_add`], which Rust
//! never forms by itself; scalar work inside, such as libm's `sin_cos` or a
//! test, is the same on every path), so every path gives bitwise the same
//! result.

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

/// Calls `f` from a function compiled with the widest vector extension the
/// processor has, with FMA (`f` is inlined into it).
#[inline(always)]
pub(crate) fn widest<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::arch::is_x86_feature_detected!("fma");
        if fma && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F and FMA, checked just above.
            return unsafe { with_avx512(f) };
        }
        if fma && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 and FMA, checked just above.
            return unsafe { with_avx2(f) };
        }
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
unsafe fn with_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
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
