//! Layer 0: which vector kernels the CPU runs, as a type. The explicit AVX2 kernels take an
//! [`Avx2`] token, which only run-time feature detection creates, so a kernel cannot be reached
//! on a CPU that lacks the instructions; code generic over [`Isa`] is instantiated once with
//! [`Portable`] and once with [`Avx2`], and each branch on the token folds away at compile time.
//!
//! Kernels are written once over [`F32x8`], eight `f32` lanes whose operations each
//! instruction set implements: lane loops for [`Portable`], one AVX instruction each for
//! [`Avx2`]. Each operation is the same IEEE operation in both (no fused multiply-add, `max`
//! and the compares with the AVX instructions' NaN and signed-zero rules), so the two
//! instantiations of a kernel give the same bits by construction.

mod f32x8;
pub(crate) use f32x8::{F32x8, dot};

/// An instruction set the packet code is instantiated for: a proof that the CPU runs it, and
/// the primitive operations on eight `f32` lanes in its registers ([`F32x8`] wraps them).
pub(crate) trait Isa: Copy {
    /// Eight `f32` lanes as this instruction set holds them.
    type Lanes: Copy;
    /// Eight `i32` lanes (lattice indices and voxel offsets).
    type Ints: Copy;

    /// The AVX2 proof when this is the AVX2 instantiation, `None` in the portable one (a
    /// constant after inlining).
    fn avx2(self) -> Option<Avx2>;
    /// Every lane `x`.
    fn splat(self, x: f32) -> Self::Lanes;
    /// The lanes of an array.
    fn load(self, a: &[f32; 8]) -> Self::Lanes;
    /// The lanes as an array.
    fn store(self, v: Self::Lanes) -> [f32; 8];
    /// `a + b`.
    fn add(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `a - b`.
    fn sub(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `a * b`.
    fn mul(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `a / b`.
    fn div(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// The square root.
    fn sqrt(self, a: Self::Lanes) -> Self::Lanes;
    /// `a > b ? a : b` (so `b` when either is NaN, as `maxps`).
    fn max(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// All bits set where `a > b` (ordered), else zero.
    fn gt(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// All bits set where `a < b` (ordered), else zero.
    fn lt(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// Bitwise `a & b`.
    fn and(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// Bitwise `!a & b`.
    fn and_not(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `b` where the sign bit of `mask` is set, else `a`.
    fn blend(self, a: Self::Lanes, b: Self::Lanes, mask: Self::Lanes) -> Self::Lanes;
    /// All bits set where `a == b` (ordered), else zero.
    fn eq(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// The sign bits of the lanes, lane `i` at bit `i`.
    fn sign_bits(self, a: Self::Lanes) -> u32;
    /// The lanes moved up by `by` (1, 2 or 4): lane `i` takes lane `i - by`, and the lanes
    /// below `by` take `fill`.
    fn shift_up(self, a: Self::Lanes, by: usize, fill: f32) -> Self::Lanes;
    /// `a < b ? a : b` (so `b` when either is NaN, as `minps`).
    fn min(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// Truncation towards zero of lanes in `[0, 2^31)` (what the callers pass; other lanes
    /// give an unspecified value, not undefined behaviour).
    fn trunc_i32(self, a: Self::Lanes) -> Self::Ints;
    /// The `i32` lanes as `f32` (rounded to nearest).
    fn to_f32(self, a: Self::Ints) -> Self::Lanes;
    /// Every lane `x`.
    fn splat_i32(self, x: i32) -> Self::Ints;
    /// The smaller of `a` and `b`.
    fn min_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints;
    /// `a + b`, wrapping.
    fn add_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints;
    /// The low 32 bits of `a * b`.
    fn mul_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints;
    /// The lanes as an array.
    fn store_i32(self, a: Self::Ints) -> [i32; 8];

    /// Every lane `x`, as [`F32x8`]. (Kernels call this rather than a closure: closures are
    /// not always inlined, and an AVX2 operation in a function that is not AVX2 code becomes
    /// a call.)
    #[inline(always)]
    fn lanes(self, x: f32) -> F32x8<Self> {
        F32x8::splat(self, x)
    }
}

/// Portable lane loops: every CPU runs them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

/// `f(a[i], b[i])` for each lane. (A plain loop: `std::array::from_fn` and `map` are not
/// always inlined, and a kernel whose lane operations become calls loses its vector code.)
#[inline(always)]
fn zip(a: [f32; 8], b: [f32; 8], f: impl Fn(f32, f32) -> f32) -> [f32; 8] {
    let mut out = [0.0f32; 8];
    for i in 0..8 {
        out[i] = f(a[i], b[i]);
    }
    out
}

/// The lane of all bits set (true) or zero (false).
#[inline(always)]
fn mask(m: bool) -> f32 {
    f32::from_bits(if m { u32::MAX } else { 0 })
}

/// `f(a[i], b[i])` for each `i32` lane.
#[inline(always)]
fn zip_i32(a: [i32; 8], b: [i32; 8], f: impl Fn(i32, i32) -> i32) -> [i32; 8] {
    let mut out = [0i32; 8];
    for i in 0..8 {
        out[i] = f(a[i], b[i]);
    }
    out
}

impl Isa for Portable {
    type Lanes = [f32; 8];
    type Ints = [i32; 8];

    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        None
    }
    #[inline(always)]
    fn splat(self, x: f32) -> [f32; 8] {
        [x; 8]
    }
    #[inline(always)]
    fn load(self, a: &[f32; 8]) -> [f32; 8] {
        *a
    }
    #[inline(always)]
    fn store(self, v: [f32; 8]) -> [f32; 8] {
        v
    }
    #[inline(always)]
    fn add(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| x + y)
    }
    #[inline(always)]
    fn sub(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| x - y)
    }
    #[inline(always)]
    fn mul(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| x * y)
    }
    #[inline(always)]
    fn div(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| x / y)
    }
    #[inline(always)]
    fn sqrt(self, a: [f32; 8]) -> [f32; 8] {
        zip(a, a, |x, _| x.sqrt())
    }
    #[inline(always)]
    fn max(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| if x > y { x } else { y })
    }
    #[inline(always)]
    fn gt(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| mask(x > y))
    }
    #[inline(always)]
    fn lt(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| mask(x < y))
    }
    #[inline(always)]
    fn and(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| f32::from_bits(x.to_bits() & y.to_bits()))
    }
    #[inline(always)]
    fn and_not(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| f32::from_bits(!x.to_bits() & y.to_bits()))
    }
    #[inline(always)]
    fn blend(self, a: [f32; 8], b: [f32; 8], mask: [f32; 8]) -> [f32; 8] {
        let mut out = a;
        for i in 0..8 {
            if mask[i].is_sign_negative() {
                out[i] = b[i];
            }
        }
        out
    }
    #[inline(always)]
    fn eq(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| mask(x == y))
    }
    #[inline(always)]
    fn sign_bits(self, a: [f32; 8]) -> u32 {
        let mut bits = 0;
        for (i, x) in a.iter().enumerate() {
            bits |= u32::from(x.is_sign_negative()) << i;
        }
        bits
    }
    #[inline(always)]
    fn shift_up(self, a: [f32; 8], by: usize, fill: f32) -> [f32; 8] {
        let mut out = [fill; 8];
        out[by..].copy_from_slice(&a[..8 - by]);
        out
    }
    #[inline(always)]
    fn min(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        zip(a, b, |x, y| if x < y { x } else { y })
    }
    #[inline(always)]
    fn trunc_i32(self, a: [f32; 8]) -> [i32; 8] {
        let mut out = [0i32; 8];
        for i in 0..8 {
            // Saturating (defined for every input); equal to a truncation in range.
            out[i] = a[i] as i32;
        }
        out
    }
    #[inline(always)]
    fn to_f32(self, a: [i32; 8]) -> [f32; 8] {
        let mut out = [0.0f32; 8];
        for i in 0..8 {
            out[i] = a[i] as f32;
        }
        out
    }
    #[inline(always)]
    fn splat_i32(self, x: i32) -> [i32; 8] {
        [x; 8]
    }
    #[inline(always)]
    fn min_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        zip_i32(a, b, i32::min)
    }
    #[inline(always)]
    fn add_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        zip_i32(a, b, i32::wrapping_add)
    }
    #[inline(always)]
    fn mul_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        zip_i32(a, b, i32::wrapping_mul)
    }
    #[inline(always)]
    fn store_i32(self, a: [i32; 8]) -> [i32; 8] {
        a
    }
}

/// Proof that the CPU has the features the AVX2 kernels are compiled with (AVX2 for the
/// vector code, BMI2 and POPCNT for the lane bookkeeping around it). Zero-sized; the private
/// field means only [`Avx2::detect`] makes one.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2 {
    _proof: (),
}

impl Avx2 {
    /// The token, when the running CPU has every feature in [`AVX2_FEATURES`]. Feature
    /// detection is cached by the standard library, so this is a load and a test.
    #[inline]
    pub(crate) fn detect() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("popcnt")
        {
            return Some(Avx2 { _proof: () });
        }
        None
    }
}

/// One AVX instruction per operation. Without x86_64 the token cannot be made ([`Avx2::detect`]
/// returns `None`), so the lane loops stand in, never run.
#[cfg(target_arch = "x86_64")]
impl Isa for Avx2 {
    type Lanes = std::arch::x86_64::__m256;
    type Ints = std::arch::x86_64::__m256i;

    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        Some(self)
    }
    // SAFETY (every method): the token proves the CPU has AVX; loads and stores cover a whole
    // [f32; 8].
    #[inline(always)]
    fn splat(self, x: f32) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_set1_ps(x) }
    }
    #[inline(always)]
    fn load(self, a: &[f32; 8]) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_loadu_ps(a.as_ptr()) }
    }
    #[inline(always)]
    fn store(self, v: Self::Lanes) -> [f32; 8] {
        let mut out = [0.0f32; 8];
        unsafe { std::arch::x86_64::_mm256_storeu_ps(out.as_mut_ptr(), v) };
        out
    }
    #[inline(always)]
    fn add(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_add_ps(a, b) }
    }
    #[inline(always)]
    fn sub(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_sub_ps(a, b) }
    }
    #[inline(always)]
    fn mul(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_mul_ps(a, b) }
    }
    #[inline(always)]
    fn div(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_div_ps(a, b) }
    }
    #[inline(always)]
    fn sqrt(self, a: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_sqrt_ps(a) }
    }
    #[inline(always)]
    fn max(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_max_ps(a, b) }
    }
    #[inline(always)]
    fn gt(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        use std::arch::x86_64::*;
        unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(a, b) }
    }
    #[inline(always)]
    fn lt(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        use std::arch::x86_64::*;
        unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(a, b) }
    }
    #[inline(always)]
    fn and(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_and_ps(a, b) }
    }
    #[inline(always)]
    fn and_not(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_andnot_ps(a, b) }
    }
    #[inline(always)]
    fn blend(self, a: Self::Lanes, b: Self::Lanes, mask: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_blendv_ps(a, b, mask) }
    }
    #[inline(always)]
    fn eq(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        use std::arch::x86_64::*;
        unsafe { _mm256_cmp_ps::<_CMP_EQ_OQ>(a, b) }
    }
    #[inline(always)]
    fn sign_bits(self, a: Self::Lanes) -> u32 {
        unsafe { std::arch::x86_64::_mm256_movemask_ps(a) as u32 }
    }
    /// A lane permute, then a blend with `fill` below the shift (AVX2: the token proves it).
    #[inline(always)]
    fn shift_up(self, a: Self::Lanes, by: usize, fill: f32) -> Self::Lanes {
        use std::arch::x86_64::*;
        unsafe {
            let fill = _mm256_set1_ps(fill);
            match by {
                1 => _mm256_blend_ps::<0xfe>(
                    fill,
                    _mm256_permutevar8x32_ps(a, _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6)),
                ),
                2 => _mm256_blend_ps::<0xfc>(
                    fill,
                    _mm256_permutevar8x32_ps(a, _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5)),
                ),
                4 => _mm256_blend_ps::<0xf0>(
                    fill,
                    _mm256_permutevar8x32_ps(a, _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3)),
                ),
                _ => unreachable!("lane shifts are by 1, 2 or 4"),
            }
        }
    }
    #[inline(always)]
    fn min(self, a: Self::Lanes, b: Self::Lanes) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_min_ps(a, b) }
    }
    #[inline(always)]
    fn trunc_i32(self, a: Self::Lanes) -> Self::Ints {
        unsafe { std::arch::x86_64::_mm256_cvttps_epi32(a) }
    }
    #[inline(always)]
    fn to_f32(self, a: Self::Ints) -> Self::Lanes {
        unsafe { std::arch::x86_64::_mm256_cvtepi32_ps(a) }
    }
    #[inline(always)]
    fn splat_i32(self, x: i32) -> Self::Ints {
        unsafe { std::arch::x86_64::_mm256_set1_epi32(x) }
    }
    #[inline(always)]
    fn min_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints {
        unsafe { std::arch::x86_64::_mm256_min_epi32(a, b) }
    }
    #[inline(always)]
    fn add_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints {
        unsafe { std::arch::x86_64::_mm256_add_epi32(a, b) }
    }
    #[inline(always)]
    fn mul_i32(self, a: Self::Ints, b: Self::Ints) -> Self::Ints {
        unsafe { std::arch::x86_64::_mm256_mullo_epi32(a, b) }
    }
    #[inline(always)]
    fn store_i32(self, a: Self::Ints) -> [i32; 8] {
        let mut out = [0i32; 8];
        unsafe { std::arch::x86_64::_mm256_storeu_si256(out.as_mut_ptr().cast(), a) };
        out
    }
}

/// Off x86_64 no token exists; the lane loops keep the code generic over [`Isa`] compiling.
#[cfg(not(target_arch = "x86_64"))]
impl Isa for Avx2 {
    type Lanes = [f32; 8];
    type Ints = [i32; 8];

    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        Some(self)
    }
    #[inline(always)]
    fn splat(self, x: f32) -> [f32; 8] {
        Portable.splat(x)
    }
    #[inline(always)]
    fn load(self, a: &[f32; 8]) -> [f32; 8] {
        Portable.load(a)
    }
    #[inline(always)]
    fn store(self, v: [f32; 8]) -> [f32; 8] {
        v
    }
    #[inline(always)]
    fn add(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.add(a, b)
    }
    #[inline(always)]
    fn sub(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.sub(a, b)
    }
    #[inline(always)]
    fn mul(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.mul(a, b)
    }
    #[inline(always)]
    fn div(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.div(a, b)
    }
    #[inline(always)]
    fn sqrt(self, a: [f32; 8]) -> [f32; 8] {
        Portable.sqrt(a)
    }
    #[inline(always)]
    fn max(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.max(a, b)
    }
    #[inline(always)]
    fn gt(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.gt(a, b)
    }
    #[inline(always)]
    fn lt(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.lt(a, b)
    }
    #[inline(always)]
    fn and(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.and(a, b)
    }
    #[inline(always)]
    fn and_not(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.and_not(a, b)
    }
    #[inline(always)]
    fn blend(self, a: [f32; 8], b: [f32; 8], mask: [f32; 8]) -> [f32; 8] {
        Portable.blend(a, b, mask)
    }
    #[inline(always)]
    fn eq(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.eq(a, b)
    }
    #[inline(always)]
    fn sign_bits(self, a: [f32; 8]) -> u32 {
        Portable.sign_bits(a)
    }
    #[inline(always)]
    fn shift_up(self, a: [f32; 8], by: usize, fill: f32) -> [f32; 8] {
        Portable.shift_up(a, by, fill)
    }
    #[inline(always)]
    fn min(self, a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        Portable.min(a, b)
    }
    #[inline(always)]
    fn trunc_i32(self, a: [f32; 8]) -> [i32; 8] {
        Portable.trunc_i32(a)
    }
    #[inline(always)]
    fn to_f32(self, a: [i32; 8]) -> [f32; 8] {
        Portable.to_f32(a)
    }
    #[inline(always)]
    fn splat_i32(self, x: i32) -> [i32; 8] {
        [x; 8]
    }
    #[inline(always)]
    fn min_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        Portable.min_i32(a, b)
    }
    #[inline(always)]
    fn add_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        Portable.add_i32(a, b)
    }
    #[inline(always)]
    fn mul_i32(self, a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
        Portable.mul_i32(a, b)
    }
    #[inline(always)]
    fn store_i32(self, a: [i32; 8]) -> [i32; 8] {
        a
    }
}

/// The features of every `#[target_feature]` function that takes an [`Avx2`] token; they must
/// equal what [`Avx2::detect`] checks (tested).
#[cfg(target_arch = "x86_64")]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const AVX2_FEATURES: &str = "avx2,bmi2,popcnt";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_portable_instantiation_has_no_avx2_proof() {
        assert!(Portable.avx2().is_none());
        if let Some(avx) = Avx2::detect() {
            assert!(avx.avx2().is_some());
        }
    }

    /// Every `#[target_feature]` in the crate asks for features `detect` checks (AVX is part
    /// of AVX2), and `detect` checks nothing the kernels do not use.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn detection_checks_exactly_the_kernels_features() {
        let allowed: Vec<&str> = AVX2_FEATURES.split(',').chain(["avx"]).collect();
        let mut used = std::collections::BTreeSet::new();
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut dirs = vec![src];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                let attribute = concat!("#[target_feature(", "enable = \"");
                for (at, _) in text.match_indices(attribute) {
                    let rest = &text[at + attribute.len()..];
                    for feature in rest[..rest.find('"').unwrap()].split(',') {
                        assert!(allowed.contains(&feature), "{}: {feature}", path.display());
                        used.insert(feature.to_string());
                    }
                }
            }
        }
        for feature in AVX2_FEATURES.split(',') {
            assert!(
                used.contains(feature),
                "{feature} is checked but never enabled"
            );
        }
        let source = include_str!("mod.rs");
        let detect = &source[source.find("fn detect").unwrap()..];
        let detect = &detect[..detect.find("impl Isa for Avx2").unwrap()];
        let checked = detect.matches("is_x86_feature_detected!").count();
        assert_eq!(checked, AVX2_FEATURES.split(',').count());
        for feature in AVX2_FEATURES.split(',') {
            assert!(
                detect.contains(&format!("detected!(\"{feature}\")")),
                "{feature}"
            );
        }
    }
}
