//! The wave force `sum_j Re{c_j exp(i w_j t)}` (see [`crate::campaign`]) of a
//! lock-step group of `W` seeds, lanes across the seeds: lane `l` of DOF `i`
//! is seed `l`'s force on that DOF (N), from its own frequencies and
//! amplitudes. It does not depend on the motion, so it is evaluated [`AHEAD`]
//! steps at a time: the amplitudes (`2 n_c n` numbers a seed, 24 kB for 50
//! components on 30 DOF) are read once for [`AHEAD`] steps, whose sums stay
//! in registers, up to [`DOFS`] DOFs at a time, as many as the vector path's
//! registers hold (each component's phasors read once for them). Each DOF's
//! sum runs over the components in order,
//! `f <- re_j cos_j + (f - im_j sin_j)` from zero by two fused multiply-adds,
//! the same in every lane and every vector extension.

use crate::campaign::Harmonics;
use crate::simd::{Aligned, Lanes, Width};

/// Steps evaluated together.
const AHEAD: usize = 4;
/// The most DOFs summed together (`DOFS x AHEAD` sums, two multiply-adds
/// deep a component: enough independent chains to keep both FMA ports busy;
/// fewer where the path's registers hold fewer, [`SeedWaves::evaluate`]).
const DOFS: usize = 3;

/// `cos(w_j t)` and `sin(w_j t)` at `t = step dt`, lane by lane, advanced step
/// by step by a rotation through `w_j dt` and computed afresh every
/// [`Phasors::EXACT_EVERY`] steps, so the rotations' round-off (about 1e-16
/// each) stays below ~1e-13. Costs 4 multiply-adds per component per step
/// instead of a `sin_cos`.
struct Phasors<const W: usize>
where
    Width<W>: Aligned,
{
    omega: Vec<Lanes<W>>,
    dt: f64,
    step: usize,
    cos: Vec<Lanes<W>>,
    sin: Vec<Lanes<W>>,
    /// `cos(w_j dt)`, `sin(w_j dt)` and `-sin(w_j dt)`.
    turn_cos: Vec<Lanes<W>>,
    turn_sin: Vec<Lanes<W>>,
    turn_minus_sin: Vec<Lanes<W>>,
}

/// `(sin, cos)` of `w * t` lane by lane.
fn sin_cos<const W: usize>(w: Lanes<W>, t: f64) -> (Lanes<W>, Lanes<W>)
where
    Width<W>: Aligned,
{
    let (mut sin, mut cos) = (Lanes::ZERO, Lanes::ZERO);
    for l in 0..W {
        (sin.0[l], cos.0[l]) = (w.0[l] * t).sin_cos();
    }
    (sin, cos)
}

impl<const W: usize> Phasors<W>
where
    Width<W>: Aligned,
{
    const EXACT_EVERY: usize = 256;

    fn new(omega: Vec<Lanes<W>>, dt: f64) -> Self {
        let (turn_sin, turn_cos): (Vec<_>, _) = omega.iter().map(|&w| sin_cos(w, dt)).unzip();
        let turn_minus_sin = turn_sin
            .iter()
            .map(|s| Lanes::new(s.0.map(|s| -s)))
            .collect();
        Self {
            dt,
            step: 0,
            cos: vec![Lanes::splat(1.0); omega.len()],
            sin: vec![Lanes::ZERO; omega.len()],
            omega,
            turn_cos,
            turn_sin,
            turn_minus_sin,
        }
    }

    /// Moves to `step`: by one rotation from the step before, afresh otherwise
    /// (and every [`Phasors::EXACT_EVERY`] steps).
    #[inline(always)]
    fn advance_to(&mut self, step: usize) {
        if step == self.step {
            return;
        }
        let consecutive = step == self.step + 1;
        self.step = step;
        if !consecutive || step.is_multiple_of(Self::EXACT_EVERY) {
            let t = step as f64 * self.dt;
            for ((c, s), &w) in self.cos.iter_mut().zip(&mut self.sin).zip(&self.omega) {
                (*s, *c) = sin_cos(w, t);
            }
        } else {
            for j in 0..self.cos.len() {
                (self.cos[j], self.sin[j]) = self.turned(j, self.cos[j], self.sin[j]);
            }
        }
    }

    /// `(cos, sin)` of component `j` turned through one step.
    #[inline(always)]
    fn turned(&self, j: usize, cos: Lanes<W>, sin: Lanes<W>) -> (Lanes<W>, Lanes<W>) {
        let (tc, ts, minus_ts) = (self.turn_cos[j], self.turn_sin[j], self.turn_minus_sin[j]);
        (sin.mul_add(minus_ts, cos * tc), cos.mul_add(ts, sin * tc))
    }

    /// Whether the [`AHEAD`] steps from `first` all follow by a rotation.
    fn turns_through(&self, first: usize) -> bool {
        first == self.step + 1
            && (first..first + AHEAD).all(|step| !step.is_multiple_of(Self::EXACT_EVERY))
    }

    /// The next [`AHEAD`] steps (see [`Phasors::turns_through`]) into
    /// `cos[j][k]`, `sin[j][k]`: the same rotations as [`Phasors::advance_to`]
    /// step by step, a component at a time (in one pass over the components;
    /// a loop over them per step is vectorised by LLVM across the components,
    /// in gathers and scatters).
    #[inline(always)]
    fn turn_into(&mut self, cos: &mut [[Lanes<W>; AHEAD]], sin: &mut [[Lanes<W>; AHEAD]]) {
        for (j, (block_cos, block_sin)) in cos.iter_mut().zip(sin.iter_mut()).enumerate() {
            let (mut c, mut s) = (self.cos[j], self.sin[j]);
            for k in 0..AHEAD {
                (c, s) = self.turned(j, c, s);
                (block_cos[k], block_sin[k]) = (c, s);
            }
            (self.cos[j], self.sin[j]) = (c, s);
        }
        self.step += AHEAD;
    }
}

/// The force of a group's harmonics at the steps `first..first + AHEAD`.
pub(crate) struct SeedWaves<const W: usize>
where
    Width<W>: Aligned,
{
    n: usize,
    /// DOF by DOF, component by component, the real part then minus the
    /// imaginary part: `[(i n_c + j) 2 + part]`.
    amplitudes: Vec<Lanes<W>>,
    phasors: Phasors<W>,
    /// Per component, `cos(w_j t)` and `sin(w_j t)` at the block's steps.
    cos: Vec<[Lanes<W>; AHEAD]>,
    sin: Vec<[Lanes<W>; AHEAD]>,
    /// The block's forces, `n` a step.
    forces: Vec<Lanes<W>>,
    first: Option<usize>,
}

impl<const W: usize> SeedWaves<W>
where
    Width<W>: Aligned,
{
    /// For `seeds` (at most `W`, one a lane) on a system of `n` DOF stepped at
    /// `dt` (s). Lanes past the seeds, and the components past a seed's own
    /// (up to the most any seed has), have zero frequency and amplitude: they
    /// add `+-0` to sums that are never `-0`, which changes none of them.
    pub(crate) fn new(seeds: &[Harmonics<'_>], n: usize, dt: f64) -> Self {
        assert!(seeds.len() <= W, "at most one seed a lane");
        let n_c = seeds.iter().map(|h| h.omega.len()).max().unwrap_or(0);
        let mut omega = vec![Lanes::ZERO; n_c];
        let mut amplitudes = vec![Lanes::ZERO; 2 * n_c * n];
        for (l, seed) in seeds.iter().enumerate() {
            for (j, &w) in seed.omega.iter().enumerate() {
                omega[j].0[l] = w;
                for i in 0..n {
                    amplitudes[(i * n_c + j) * 2].0[l] = seed.real[j * n + i];
                    amplitudes[(i * n_c + j) * 2 + 1].0[l] = -seed.imag[j * n + i];
                }
            }
        }
        Self {
            n,
            amplitudes,
            phasors: Phasors::new(omega, dt),
            cos: vec![[Lanes::ZERO; AHEAD]; n_c],
            sin: vec![[Lanes::ZERO; AHEAD]; n_c],
            forces: vec![Lanes::ZERO; AHEAD * n],
            first: None,
        }
    }

    /// The force (N per DOF, a seed a lane) at `step`; the steps after it come
    /// cheaper in order. A step reached in order (by rotation) and the same
    /// step reached by a jump (computed afresh) can differ in the last bits
    /// (1e-13 at most): results are bitwise reproducible for the same sequence
    /// of calls, which a group's run always makes. Call it inside
    /// [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn at(&mut self, step: usize) -> &[Lanes<W>] {
        let k = match self.first {
            Some(first) if (first..first + AHEAD).contains(&step) => step - first,
            _ => {
                self.evaluate(step);
                0
            }
        };
        &self.forces[k * self.n..(k + 1) * self.n]
    }

    /// The block of steps from `first`.
    #[inline(always)]
    fn evaluate(&mut self, first: usize) {
        self.first = Some(first);
        if self.phasors.turns_through(first) {
            self.phasors.turn_into(&mut self.cos, &mut self.sin);
        } else {
            for k in 0..AHEAD {
                self.phasors.advance_to(first + k);
                let now = self.phasors.cos.iter().zip(&self.phasors.sin);
                for ((c, s), (&cos, &sin)) in self.cos.iter_mut().zip(&mut self.sin).zip(now) {
                    (c[k], s[k]) = (cos, sin);
                }
            }
        }
        crate::simd::widest(
            #[inline(always)]
            |path| {
                // Each DOF's sums and its component's two parts in the
                // path's registers, four left for the phasors and the rest.
                let fits = |dofs: usize| path.holds(dofs * (AHEAD + 2), W, 4);
                if fits(DOFS) {
                    self.sum_all::<DOFS>();
                } else if fits(2) {
                    self.sum_all::<2>();
                } else {
                    self.sum_all::<1>();
                }
            },
        );
    }

    /// The block's forces on every DOF, `D` DOFs at a time.
    #[inline(always)]
    fn sum_all<const D: usize>(&mut self) {
        let n_c = self.cos.len();
        let mut i = 0;
        while i < self.n {
            if i + D <= self.n {
                self.sum_dofs::<D>(i, n_c);
                i += D;
            } else {
                self.sum_dofs::<1>(i, n_c);
                i += 1;
            }
        }
    }

    /// The block's forces on DOFs `first..first + D`, `D` up to [`DOFS`] (each
    /// DOF's sums named apart: as an array over the DOFs they go to the stack).
    #[inline(always)]
    fn sum_dofs<const D: usize>(&mut self, first: usize, n_c: usize) {
        let (cos, sin) = (&self.cos[..n_c], &self.sin[..n_c]);
        // The slices of DOFs past `D` are not read; they repeat the last,
        // which keeps them in bounds.
        let parts = |d: usize| {
            let i = first + d.min(D - 1);
            &self.amplitudes[2 * n_c * i..2 * n_c * (i + 1)]
        };
        let (p0, p1, p2) = (parts(0), parts(1), parts(2));
        let mut sums = [[Lanes::ZERO; AHEAD]; 3];
        let [s0, s1, s2] = &mut sums;
        for (j, (cos, sin)) in cos.iter().zip(sin).enumerate() {
            add_component(s0, p0, j, cos, sin);
            if D >= 2 {
                add_component(s1, p1, j, cos, sin);
            }
            if D >= 3 {
                add_component(s2, p2, j, cos, sin);
            }
        }
        for (d, sums) in sums.into_iter().take(D).enumerate() {
            for (k, sum) in sums.into_iter().enumerate() {
                self.forces[k * self.n + first + d] = sum;
            }
        }
    }
}

/// `sums[k] <- re cos[k] + (sums[k] - im sin[k])`, component `j` of `parts`
/// (`[re, -im]` a component).
#[inline(always)]
fn add_component<const W: usize>(
    sums: &mut [Lanes<W>; AHEAD],
    parts: &[Lanes<W>],
    j: usize,
    cos: &[Lanes<W>; AHEAD],
    sin: &[Lanes<W>; AHEAD],
) where
    Width<W>: Aligned,
{
    let (re, minus_im) = (parts[2 * j], parts[2 * j + 1]);
    for k in 0..AHEAD {
        sums[k] = re.mul_add(cos[k], minus_im.mul_add(sin[k], sums[k]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_phasors_stay_on_the_exact_ones() {
        // w dt and w t exact in binary, so the reference sin_cos(w t) is exact to
        // its last bit and the bound measures the rotations alone: 255 of them at
        // a few ulp each (without re-anchoring the error would grow ~400-fold).
        let omega = [0.5, 1.25, 3.0, 4.75];
        let dt = 0.0625;
        let mut phasors = Phasors::<1>::new(omega.map(Lanes::splat).to_vec(), dt);
        let mut worst: f64 = 0.0;
        for step in 0..100_000 {
            phasors.advance_to(step);
            for (j, w) in omega.iter().enumerate() {
                let (s, c) = (w * step as f64 * dt).sin_cos();
                let (pc, ps) = (phasors.cos[j].0[0], phasors.sin[j].0[0]);
                worst = worst.max((pc - c).abs().max((ps - s).abs()));
            }
        }
        let bound = 256.0 * 4.0 * f64::EPSILON;
        assert!(worst < bound, "largest departure {worst:e} > {bound:e}");
        // A step that is not the next one is computed afresh.
        phasors.advance_to(12_345);
        let (s, c) = (omega[1] * 12_345.0 * dt).sin_cos();
        assert_eq!((phasors.sin[1].0[0], phasors.cos[1].0[0]), (s, c));
    }

    /// `n_c` components on `n` DOF, from `seed`.
    fn harmonics(n: usize, n_c: usize, seed: usize) -> [Vec<f64>; 3] {
        let omega = (0..n_c).map(|j| 0.3 + 0.17 * (j + seed) as f64).collect();
        let real = (0..n_c * n)
            .map(|k| ((k + 7 * seed) as f64 * 0.37).sin() * 1e6)
            .collect();
        let imag = (0..n_c * n)
            .map(|k| ((k + 3 * seed) as f64 * 0.91).cos() * 1e6)
            .collect();
        [omega, real, imag]
    }

    #[test]
    fn every_lane_is_its_seeds_sum_in_order() {
        // Groups of 1, 6 and 8 lanes (one, two and three DOFs summed
        // together on AVX2) on every vector path.
        crate::simd::on_every_path(|| {
            lanes_are_their_seeds_sums::<1>();
            lanes_are_their_seeds_sums::<6>();
            lanes_are_their_seeds_sums::<8>();
        });
    }

    /// Every width of the DOF chunks, seeds of different component counts
    /// (padded lanes), empty lanes; every step of a run and jumps, lane by
    /// lane bitwise against the plain sum with one seed's phasors.
    fn lanes_are_their_seeds_sums<const W: usize>()
    where
        Width<W>: Aligned,
    {
        for n in [1usize, 3, 4, 5, 7, 8, 30, 37] {
            let parts: Vec<_> = [5, 0, 9, 1]
                .iter()
                .take(W)
                .enumerate()
                .map(|(s, &n_c)| harmonics(n, n_c, s))
                .collect();
            let seeds: Vec<Harmonics> = parts
                .iter()
                .map(|[omega, real, imag]| Harmonics { omega, real, imag })
                .collect();
            let dt = 0.05;
            let mut waves = SeedWaves::<W>::new(&seeds, n, dt);
            let mut phasors: Vec<_> = seeds
                .iter()
                .map(|h| {
                    Phasors::<1>::new(h.omega.iter().map(|&w| Lanes::<1>::splat(w)).collect(), dt)
                })
                .collect();
            for step in (0..600).chain([7, 8, 1000, 1001, 1002, 1003, 1004]) {
                let got = crate::simd::widest(|_| waves.at(step).to_vec());
                assert_eq!(got.len(), n);
                for (l, (seed, phasors)) in seeds.iter().zip(&mut phasors).enumerate() {
                    phasors.advance_to(step);
                    for (i, got) in got.iter().enumerate() {
                        let mut want = 0.0;
                        for j in 0..seed.omega.len() {
                            let (cos, sin) = (phasors.cos[j].0[0], phasors.sin[j].0[0]);
                            let rest = (-seed.imag[j * n + i]).mul_add(sin, want);
                            want = seed.real[j * n + i].mul_add(cos, rest);
                        }
                        assert_eq!(got.0[l], want, "W {W} n {n} step {step} DOF {i} seed {l}");
                    }
                }
                for got in &got {
                    assert!(
                        got.0[seeds.len()..].iter().all(|&v| v == 0.0),
                        "empty lanes"
                    );
                }
            }
        }
    }
}
