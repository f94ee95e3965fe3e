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
/// ones.
pub(crate) const LANES: usize = 8;

/// `W` values (by default [`LANES`]) and lane-wise arithmetic on them: each
/// operation is `W / LANES` AVX-512 instructions in a [`widest`] closure
/// (twice as many AVX2 ones, ...), the same IEEE operation in every lane
/// whatever the extension. Aligned to a cache line.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Lanes<const W: usize = LANES>(pub(crate) [f64; W]);

impl<const W: usize> Lanes<W> {
    pub(crate) const ZERO: Self = Self([0.0; W]);
    /// Evaluated (at compile time) where `[Lanes<W>]` is viewed as `f64`s:
    /// no padding, the size `8 W` a multiple of the alignment, 64.
    const UNPADDED: () = assert!(
        W.is_multiple_of(8),
        "no padding: the size 8 W a multiple of the alignment"
    );

    #[inline(always)]
    pub(crate) fn splat(value: f64) -> Self {
        Self([value; W])
    }
}

macro_rules! lane_wise {
    ($trait:ident, $method:ident, $assign:tt) => {
        impl<const W: usize> std::ops::$trait for Lanes<W> {
            type Output = Self;

            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut out = self.0;
                for (o, b) in out.iter_mut().zip(other.0) {
                    *o $assign b;
                }
                Self(out)
            }
        }
    };
}

lane_wise!(Add, add, +=);
lane_wise!(Sub, sub, -=);
lane_wise!(Mul, mul, *=);
lane_wise!(Div, div, /=);

impl<const W: usize> Lanes<W> {
    /// `op` lane by lane, in a loop the compiler inlines and vectorises
    /// (`std::array::from_fn` calls its closure through a `dyn` pointer, lane
    /// by lane, outside a [`widest`] closure's target features).
    #[inline(always)]
    fn zip_with(self, other: Self, op: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for (o, b) in out.iter_mut().zip(other.0) {
            *o = op(*o, b);
        }
        Self(out)
    }

    /// Lane-wise [`f64::max`] (a NaN lane takes the other operand).
    #[inline(always)]
    pub(crate) fn max(self, other: Self) -> Self {
        self.zip_with(other, f64::max)
    }

    /// Lane-wise `self * a + b` rounded once ([`f64::mul_add`]): one FMA
    /// instruction in a [`widest`] closure, libm's correctly rounded `fma`
    /// elsewhere (slow without FMA hardware), the same bits on every path.
    #[inline(always)]
    pub(crate) fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self.0;
        for ((o, a), b) in out.iter_mut().zip(a.0).zip(b.0) {
            *o = o.mul_add(a, b);
        }
        Self(out)
    }

    /// Lane-wise [`f64::min`] (a NaN lane takes the other operand).
    #[inline(always)]
    pub(crate) fn min(self, other: Self) -> Self {
        self.zip_with(other, f64::min)
    }
}

/// `lanes` as one slice of `f64`, the lane arrays end to end. An elementwise
/// loop over it is vectorised in plain loads and stores; over the lane arrays
/// themselves, LLVM may vectorise it across them, in gathers and scatters.
#[inline(always)]
pub(crate) fn flat<const W: usize>(lanes: &[Lanes<W>]) -> &[f64] {
    let () = Lanes::<W>::UNPADDED;
    // SAFETY: `Lanes<W>` is `repr(C)` around `[f64; W]`, with no padding
    // (checked at compile time just above).
    unsafe { std::slice::from_raw_parts(lanes.as_ptr().cast(), lanes.len() * W) }
}

/// [`flat`], mutable.
#[inline(always)]
pub(crate) fn flat_mut<const W: usize>(lanes: &mut [Lanes<W>]) -> &mut [f64] {
    let () = Lanes::<W>::UNPADDED;
    // SAFETY: as in `flat`.
    unsafe { std::slice::from_raw_parts_mut(lanes.as_mut_ptr().cast(), lanes.len() * W) }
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
