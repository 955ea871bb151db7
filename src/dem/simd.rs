//! The SIMD plumbing of the step, and the only module of the engine with `unsafe` code: which
//! compiled form of the hot loops runs ([`Simd`]), the proof that the CPU has AVX2 ([`Avx2`], made
//! only after CPU detection), the dispatch that runs a loop ([`Kernel`]) compiled for AVX2 where
//! the CPU has it, and the two hand-written AVX2 routines, the packed motion differences of a
//! chunk of pairs and, with rotation, its spin records as rows.
//!
//! Both forms do the same IEEE operations in the same order (no fused multiply–add), so a run is
//! the same bit for bit either way (`tests/it/simd.rs`); the AVX2 form only uses wider registers.
//! The loops themselves (drift, kick, pair forces) are written once, generic over an [`Isa`],
//! and know nothing of `unsafe`: code outside this module cannot reach an AVX2 instruction
//! without an [`Avx2`] value, and only [`dispatch`] makes one, after `is_x86_feature_detected!`.
#![allow(unsafe_code)]

use super::integrate::{Motion, SpinMotion};

/// Contacts computed side by side in the force loop (one AVX2 register of f64).
pub(super) const LANES: usize = 4;

/// Which compiled form of the drift, kick and grain–grain force loops a simulation runs. Both
/// do the same IEEE operations (no fused multiply–add), so a run is the same bit for bit either
/// way; `Portable` lets a machine with AVX2 run, and test, the code other machines run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Simd {
    /// The AVX2 form where the CPU has it (looked up once per loop and step), the portable
    /// one elsewhere.
    #[default]
    Auto,
    /// The portable form, whatever the CPU.
    Portable,
}

/// The compiled form a loop ran in (what [`dispatch`] chose).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Ran {
    Portable,
    Avx2,
}

/// How many of a simulation's loop runs (drift, kick, grain–grain forces) were in each compiled
/// form, counted by [`dispatch`]'s choice: what tells a test which form it exercised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SimdRuns {
    pub portable: u64,
    pub avx2: u64,
}

impl SimdRuns {
    #[inline(always)]
    pub(super) fn count(&mut self, ran: Ran) {
        match ran {
            Ran::Portable => self.portable += 1,
            Ran::Avx2 => self.avx2 += 1,
        }
    }
}

/// The differences i - j of (vx*, vz*, sx, sz) for the LANES pairs of a chunk, one row per
/// quantity and one column per lane (m/s, m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub(super) struct LaneDiffs {
    pub dvx: [f64; LANES],
    pub dvz: [f64; LANES],
    pub dsx: [f64; LANES],
    pub dsz: [f64; LANES],
}

/// With rotation, the spins of the LANES pairs of a chunk, one row per quantity and one column
/// per lane: predicted spins w* (rad/s), rotations of the step (rad) and radii (m) of the first
/// grains (i) and of the second (j).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub(super) struct LaneSpins {
    pub wi: [f64; LANES],
    pub pi: [f64; LANES],
    pub ri: [f64; LANES],
    pub wj: [f64; LANES],
    pub pj: [f64; LANES],
    pub rj: [f64; LANES],
}

/// An instruction set the hot loops are compiled for: [`Portable`] or [`Avx2`]. A zero-sized
/// value, so that a loop generic over it is compiled once per set with no run-time branch.
pub(super) trait Isa: Copy {
    /// The motion differences of the chunk of pairs `ij` = (i, j) per lane; `COPY` names the
    /// calling loop (see [`motion_differences_avx2`]).
    fn motion_differences<const COPY: bool>(
        self,
        mo: &[Motion],
        ij: &[(usize, usize); LANES],
        d: &mut LaneDiffs,
    );

    /// With rotation, the spin records of the chunk of pairs `ij` as rows.
    fn spin_rows(self, sm: &[SpinMotion], ij: &[(usize, usize); LANES], s: &mut LaneSpins);
}

/// The portable form: plain Rust, vectorised by the compiler where it can.
#[derive(Clone, Copy, Debug)]
pub(super) struct Portable;

impl Isa for Portable {
    #[inline(always)]
    fn motion_differences<const COPY: bool>(
        self,
        mo: &[Motion],
        ij: &[(usize, usize); LANES],
        d: &mut LaneDiffs,
    ) {
        for (q, &(i, j)) in ij.iter().enumerate() {
            let [dvx, dvz, dsx, dsz] = mo[i].minus(&mo[j]);
            (d.dvx[q], d.dvz[q], d.dsx[q], d.dsz[q]) = (dvx, dvz, dsx, dsz);
        }
    }

    #[inline(always)]
    fn spin_rows(self, sm: &[SpinMotion], ij: &[(usize, usize); LANES], s: &mut LaneSpins) {
        for (q, &(i, j)) in ij.iter().enumerate() {
            let ([wi, pi, ri, _], [wj, pj, rj, _]) = (*sm[i].lanes(), *sm[j].lanes());
            (s.wi[q], s.pi[q], s.ri[q]) = (wi, pi, ri);
            (s.wj[q], s.pj[q], s.rj[q]) = (wj, pj, rj);
        }
    }
}

/// Proof that the CPU has AVX2: only [`Avx2::detect`] makes one.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(super) struct Avx2 {
    _detected: (),
}

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// Some when the CPU has AVX2.
    #[inline(always)]
    fn detect() -> Option<Avx2> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2 { _detected: () })
    }
}

#[cfg(target_arch = "x86_64")]
impl Isa for Avx2 {
    /// Four packed subtractions and a 4 x 4 transpose: the same values as [`Portable`]'s.
    #[inline(always)]
    fn motion_differences<const COPY: bool>(
        self,
        mo: &[Motion],
        ij: &[(usize, usize); LANES],
        d: &mut LaneDiffs,
    ) {
        // SAFETY: an `Avx2` exists only on a CPU found to have AVX2 (`Avx2::detect`).
        unsafe { motion_differences_avx2::<COPY>(mo, ij, d) }
    }

    /// Eight 32-byte loads and two 4 x 3 transposes: the same values as [`Portable`]'s.
    #[inline(always)]
    fn spin_rows(self, sm: &[SpinMotion], ij: &[(usize, usize); LANES], s: &mut LaneSpins) {
        // SAFETY: an `Avx2` exists only on a CPU found to have AVX2 (`Avx2::detect`).
        unsafe { spin_rows_avx2(sm, ij, s) }
    }
}

/// The spin records of the chunk's first grains and of its second grains, each set of four
/// transposed into the rows (w*, rotation, radius).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn spin_rows_avx2(sm: &[SpinMotion], ij: &[(usize, usize); LANES], s: &mut LaneSpins) {
    use std::arch::x86_64::*;
    const _: () = assert!(LANES == 4);
    // SAFETY: `SpinMotion` is 32 bytes, aligned to 32 (the indices are checked by `sm[g]`).
    let load = |g: usize| unsafe { _mm256_load_pd(sm[g].lanes().as_ptr()) };
    // Rows w*, rotation and radius of the records r0..r3 (each [w*, rotation, radius, 0]).
    let rows = |r0, r1, r2, r3| {
        let t0 = _mm256_unpacklo_pd(r0, r1); // w0 w1 | r0 r1
        let t1 = _mm256_unpackhi_pd(r0, r1); // p0 p1 | 0 0
        let t2 = _mm256_unpacklo_pd(r2, r3);
        let t3 = _mm256_unpackhi_pd(r2, r3);
        (
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
        )
    };
    let (wi, pi, ri) = rows(load(ij[0].0), load(ij[1].0), load(ij[2].0), load(ij[3].0));
    let (wj, pj, rj) = rows(load(ij[0].1), load(ij[1].1), load(ij[2].1), load(ij[3].1));
    // SAFETY: each row holds LANES = 4 values.
    unsafe {
        _mm256_storeu_pd(s.wi.as_mut_ptr(), wi);
        _mm256_storeu_pd(s.pi.as_mut_ptr(), pi);
        _mm256_storeu_pd(s.ri.as_mut_ptr(), ri);
        _mm256_storeu_pd(s.wj.as_mut_ptr(), wj);
        _mm256_storeu_pd(s.pj.as_mut_ptr(), pj);
        _mm256_storeu_pd(s.rj.as_mut_ptr(), rj);
    }
}

/// `COPY` makes one function per loop that calls it (the published model's and the rotating
/// one's): with a single caller each it is inlined into both (with two callers of one copy the
/// compiler kept it out of line, and a `target_feature` function may not be `inline(always)`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn motion_differences_avx2<const COPY: bool>(
    mo: &[Motion],
    ij: &[(usize, usize); LANES],
    d: &mut LaneDiffs,
) {
    use std::arch::x86_64::*;
    const _: () = assert!(LANES == 4);
    let diff = |q: usize| {
        let (i, j) = ij[q];
        let (mi, mj) = (mo[i].lanes(), mo[j].lanes());
        // SAFETY: `Motion` is 32 bytes, aligned to 32 (the indices are checked above).
        unsafe { _mm256_sub_pd(_mm256_load_pd(mi.as_ptr()), _mm256_load_pd(mj.as_ptr())) }
    };
    let (d0, d1, d2, d3) = (diff(0), diff(1), diff(2), diff(3));
    let t0 = _mm256_unpacklo_pd(d0, d1);
    let t1 = _mm256_unpackhi_pd(d0, d1);
    let t2 = _mm256_unpacklo_pd(d2, d3);
    let t3 = _mm256_unpackhi_pd(d2, d3);
    // SAFETY: each row holds LANES = 4 values.
    unsafe {
        _mm256_storeu_pd(d.dvx.as_mut_ptr(), _mm256_permute2f128_pd(t0, t2, 0x20));
        _mm256_storeu_pd(d.dvz.as_mut_ptr(), _mm256_permute2f128_pd(t1, t3, 0x20));
        _mm256_storeu_pd(d.dsx.as_mut_ptr(), _mm256_permute2f128_pd(t0, t2, 0x31));
        _mm256_storeu_pd(d.dsz.as_mut_ptr(), _mm256_permute2f128_pd(t1, t3, 0x31));
    }
}

/// A hot loop written once for any [`Isa`]; [`dispatch`] runs it.
pub(super) trait Kernel {
    type Output;
    /// The loop, compiled for `isa`. Implementations are `#[inline(always)]`, so that the whole
    /// loop is compiled inside the AVX2-enabled frame of [`dispatch`].
    fn run<I: Isa>(self, isa: I) -> Self::Output;
}

/// Run `kernel` in its AVX2 form if `simd` allows it and the CPU has AVX2 (looked up on every
/// call, as the loops did before they were split out), in its portable form otherwise; returns
/// its output and the form it ran in.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
pub(super) fn dispatch<K: Kernel>(simd: Simd, kernel: K) -> (K::Output, Ran) {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Auto {
        if let Some(isa) = Avx2::detect() {
            // SAFETY: `isa` proves that the CPU has AVX2.
            return (unsafe { run_avx2(kernel, isa) }, Ran::Avx2);
        }
    }
    (kernel.run(Portable), Ran::Portable)
}

/// The frame in which a kernel is compiled with AVX2 enabled (its `run` inlined into it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn run_avx2<K: Kernel>(kernel: K, isa: Avx2) -> K::Output {
    kernel.run(isa)
}

#[cfg(test)]
mod tests {
    use super::{Isa, LaneDiffs, Portable, LANES};
    use crate::dem::integrate::{tests::scramble as v, Motion};

    /// The AVX2 routine against the plain differences; on a CPU without AVX2 it cannot run,
    /// and the test says so (a failure under CI=true on x86-64, where AVX2 is expected).
    #[test]
    fn packed_motion_differences_are_the_plain_ones() {
        const WHO: &str = "packed_motion_differences_are_the_plain_ones";
        #[cfg(target_arch = "x86_64")]
        let avx2 = super::Avx2::detect();
        #[cfg(target_arch = "x86_64")]
        if avx2.is_none() {
            crate::test_skip::skip_or_fail(
                WHO,
                "this CPU has no AVX2: only the portable form checked",
            );
        }
        #[cfg(not(target_arch = "x86_64"))]
        crate::test_skip::skipped(WHO, "not an x86-64 CPU: only the portable form checked");
        #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
        let mut packed_checked = 0;
        let mo: Vec<Motion> = (0..64)
            .map(|k| Motion::new([v(k, 4), v(k, 5), v(k, 6), v(k, 7)]))
            .collect();
        let bits = |d: &LaneDiffs| [d.dvx, d.dvz, d.dsx, d.dsz].map(|row| row.map(f64::to_bits));
        for c in 0..40usize {
            let ij: [(usize, usize); LANES] =
                std::array::from_fn(|q| ((c * 7 + q * 13) % 64, (c * 11 + q * 5 + 1) % 64));
            let mut plain = LaneDiffs::default();
            for (q, &(i, j)) in ij.iter().enumerate() {
                let (a, b) = (mo[i].lanes(), mo[j].lanes());
                plain.dvx[q] = a[0] - b[0];
                plain.dvz[q] = a[1] - b[1];
                plain.dsx[q] = a[2] - b[2];
                plain.dsz[q] = a[3] - b[3];
            }
            let mut portable = LaneDiffs::default();
            Portable.motion_differences::<false>(&mo, &ij, &mut portable);
            assert_eq!(bits(&portable), bits(&plain));
            #[cfg(target_arch = "x86_64")]
            if let Some(avx2) = avx2 {
                let mut packed = LaneDiffs::default();
                avx2.motion_differences::<false>(&mo, &ij, &mut packed);
                assert_eq!(bits(&packed), bits(&plain));
                packed_checked += 1;
            }
        }
        #[cfg(target_arch = "x86_64")]
        assert_eq!(packed_checked, if avx2.is_some() { 40 } else { 0 });
        #[cfg(not(target_arch = "x86_64"))]
        assert_eq!(packed_checked, 0);
    }

    /// The AVX2 spin rows against the plain copies (on a CPU with AVX2; the test above says when
    /// it has none).
    #[test]
    fn packed_spin_rows_are_the_plain_ones() {
        use super::LaneSpins;
        use crate::dem::integrate::SpinMotion;
        let sm: Vec<SpinMotion> = (0..64)
            .map(|k| SpinMotion([v(k, 8), v(k, 9), v(k, 10).abs(), 0.0]))
            .collect();
        let bits =
            |s: &LaneSpins| [s.wi, s.pi, s.ri, s.wj, s.pj, s.rj].map(|r| r.map(f64::to_bits));
        for c in 0..40usize {
            let ij: [(usize, usize); LANES] =
                std::array::from_fn(|q| ((c * 7 + q * 13) % 64, (c * 11 + q * 5 + 1) % 64));
            let mut plain = LaneSpins::default();
            for (q, &(i, j)) in ij.iter().enumerate() {
                let (a, b) = (sm[i].lanes(), sm[j].lanes());
                (plain.wi[q], plain.pi[q], plain.ri[q]) = (a[0], a[1], a[2]);
                (plain.wj[q], plain.pj[q], plain.rj[q]) = (b[0], b[1], b[2]);
            }
            let mut portable = LaneSpins::default();
            Portable.spin_rows(&sm, &ij, &mut portable);
            assert_eq!(bits(&portable), bits(&plain));
            #[cfg(target_arch = "x86_64")]
            if let Some(avx2) = super::Avx2::detect() {
                let mut packed = LaneSpins::default();
                avx2.spin_rows(&sm, &ij, &mut packed);
                assert_eq!(bits(&packed), bits(&plain));
            }
        }
    }

    /// `dispatch` runs the AVX2 form under `Simd::Auto` exactly when the CPU has AVX2, and the
    /// portable form under `Simd::Portable` always, and says which it ran.
    #[test]
    fn dispatch_reports_the_form_it_ran() {
        use super::{dispatch, Kernel, Ran, Simd};
        /// Reports the instruction set it was compiled for, by its type.
        struct Which;
        impl Kernel for Which {
            type Output = &'static str;
            #[inline(always)]
            fn run<I: Isa>(self, _isa: I) -> &'static str {
                std::any::type_name::<I>()
            }
        }
        let (name, ran) = dispatch(Simd::Portable, Which);
        assert_eq!(
            (name.rsplit("::").next(), ran),
            (Some("Portable"), Ran::Portable)
        );
        let (name, ran) = dispatch(Simd::Auto, Which);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert_eq!((name.rsplit("::").next(), ran), (Some("Avx2"), Ran::Avx2));
            return;
        }
        assert_eq!(
            (name.rsplit("::").next(), ran),
            (Some("Portable"), Ran::Portable)
        );
    }
}
