//! Eight `f32` lanes of an instruction set, with the arithmetic of the kernels written once.

use super::Isa;
use std::ops::{Add, Div, Mul, Sub};

/// Eight `f32` lanes in `I`'s registers. Zero-cost: `I` is a zero-sized token, and every
/// operation is one `I` primitive, inlined. Masks are lanes too (all bits set for true).
#[derive(Clone, Copy)]
pub(crate) struct F32x8<I: Isa> {
    isa: I,
    v: I::Lanes,
}

impl<I: Isa> F32x8<I> {
    /// Every lane `x`.
    #[inline(always)]
    pub(crate) fn splat(isa: I, x: f32) -> Self {
        F32x8 {
            isa,
            v: isa.splat(x),
        }
    }

    /// The lanes of `a`.
    #[inline(always)]
    pub(crate) fn load(isa: I, a: &[f32; 8]) -> Self {
        F32x8 {
            isa,
            v: isa.load(a),
        }
    }

    /// Three rows of lanes (a packet's x, y, z).
    #[inline(always)]
    pub(crate) fn load3(isa: I, a: &[[f32; 8]; 3]) -> [Self; 3] {
        [
            Self::load(isa, &a[0]),
            Self::load(isa, &a[1]),
            Self::load(isa, &a[2]),
        ]
    }

    /// Three rows of lanes as arrays.
    #[inline(always)]
    pub(crate) fn store3(rows: [Self; 3]) -> [[f32; 8]; 3] {
        [rows[0].to_array(), rows[1].to_array(), rows[2].to_array()]
    }

    /// The instruction set.
    #[inline(always)]
    pub(crate) fn isa(self) -> I {
        self.isa
    }

    /// The lanes as an array.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f32; 8] {
        self.isa.store(self.v)
    }

    /// `f(x)` for each lane (a scalar fallback, such as `powf`).
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut a = self.to_array();
        for x in &mut a {
            *x = f(*x);
        }
        Self::load(self.isa, &a)
    }

    #[inline(always)]
    fn with(self, v: I::Lanes) -> Self {
        F32x8 { isa: self.isa, v }
    }

    /// The square root.
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        self.with(self.isa.sqrt(self.v))
    }

    /// `self > other ? self : other` per lane (`other` when either is NaN).
    #[inline(always)]
    pub(crate) fn max(self, other: Self) -> Self {
        self.with(self.isa.max(self.v, other.v))
    }

    /// The mask of lanes where `self > other`.
    #[inline(always)]
    pub(crate) fn gt(self, other: Self) -> Self {
        self.with(self.isa.gt(self.v, other.v))
    }

    /// The mask of lanes where `self < other`.
    #[inline(always)]
    pub(crate) fn lt(self, other: Self) -> Self {
        self.with(self.isa.lt(self.v, other.v))
    }

    /// `self`'s lanes where `mask` is set, zero elsewhere (also: the bitwise and of masks).
    #[inline(always)]
    pub(crate) fn and(self, mask: Self) -> Self {
        self.with(self.isa.and(mask.v, self.v))
    }

    /// The absolute value (the sign bit cleared).
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        self.with(self.isa.and_not(self.isa.splat(-0.0), self.v))
    }

    /// `if_set` where the mask's sign bit is set, `self` elsewhere.
    #[inline(always)]
    pub(crate) fn blend(self, if_set: Self, mask: Self) -> Self {
        self.with(self.isa.blend(self.v, if_set.v, mask.v))
    }

    /// `self < other ? self : other` per lane (`other` when either is NaN).
    #[inline(always)]
    pub(crate) fn min(self, other: Self) -> Self {
        self.with(self.isa.min(self.v, other.v))
    }

    /// The lanes truncated to `i32` (lanes in `[0, 2^31)`; see [`Isa::trunc_i32`]).
    #[inline(always)]
    pub(crate) fn trunc_i32(self) -> I::Ints {
        self.isa.trunc_i32(self.v)
    }

    /// `i32` lanes as `f32`.
    #[inline(always)]
    pub(crate) fn from_i32(isa: I, a: I::Ints) -> Self {
        F32x8 {
            isa,
            v: isa.to_f32(a),
        }
    }

    /// The mask of lanes where `self == other`.
    #[inline(always)]
    pub(crate) fn eq(self, other: Self) -> Self {
        self.with(self.isa.eq(self.v, other.v))
    }

    /// The sign bits, lane `i` at bit `i` (for a mask: which lanes are set).
    #[inline(always)]
    pub(crate) fn sign_bits(self) -> u32 {
        self.isa.sign_bits(self.v)
    }

    /// The lanes moved up by `by` (1, 2 or 4), the lanes below `by` set to `fill`.
    #[inline(always)]
    pub(crate) fn shift_up(self, by: usize, fill: f32) -> Self {
        self.with(self.isa.shift_up(self.v, by, fill))
    }

    /// `0 - self` (so `+0` for `+0`, as a subtraction gives).
    #[inline(always)]
    pub(crate) fn zero_minus(self) -> Self {
        self.with(self.isa.sub(self.isa.splat(0.0), self.v))
    }
}

/// `a[0] * b[0] + a[1] * b[1] + a[2] * b[2]`, in that order.
#[inline(always)]
pub(crate) fn dot<I: Isa>(a: [F32x8<I>; 3], b: [F32x8<I>; 3]) -> F32x8<I> {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

macro_rules! binary {
    ($trait:ident, $method:ident) => {
        impl<I: Isa> $trait for F32x8<I> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                self.with(self.isa.$method(self.v, rhs.v))
            }
        }
    };
}
binary!(Add, add);
binary!(Sub, sub);
binary!(Mul, mul);
binary!(Div, div);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::{Avx2, Portable};

    /// Each operation gives the same bits in both instruction sets, infinities, signed zeros and
    /// which lanes are NaN included (a NaN's sign and payload are not specified: constant
    /// folding and the hardware choose differently).
    #[test]
    fn portable_and_avx2_lanes_agree_bit_for_bit() {
        let Some(avx) = Avx2::detect() else { return };
        let specials = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-40,
        ];
        let bits = |a: [f32; 8]| a.map(|x| if x.is_nan() { u32::MAX } else { x.to_bits() });
        for shift in 0..8 {
            let a: [f32; 8] = std::array::from_fn(|i| specials[i]);
            let b: [f32; 8] = std::array::from_fn(|i| specials[(i + shift) % 8]);
            let check = |name: &str, p: F32x8<Portable>, x: F32x8<Avx2>| {
                assert_eq!(
                    bits(p.to_array()),
                    bits(x.to_array()),
                    "{name}, shift {shift}"
                );
            };
            let (pa, pb) = (F32x8::load(Portable, &a), F32x8::load(Portable, &b));
            let (xa, xb) = (F32x8::load(avx, &a), F32x8::load(avx, &b));
            check("add", pa + pb, xa + xb);
            check("sub", pa - pb, xa - xb);
            check("mul", pa * pb, xa * xb);
            check("div", pa / pb, xa / xb);
            check("sqrt", pa.sqrt(), xa.sqrt());
            check("max", pa.max(pb), xa.max(xb));
            check("gt", pa.gt(pb), xa.gt(xb));
            check("lt", pa.lt(pb), xa.lt(xb));
            check("and", pa.and(pb.gt(pa)), xa.and(xb.gt(xa)));
            check("abs", pa.abs(), xa.abs());
            check("blend", pa.blend(pb, pa.lt(pb)), xa.blend(xb, xa.lt(xb)));
            check("zero_minus", pa.zero_minus(), xa.zero_minus());
            check("eq", pa.eq(pb), xa.eq(xb));
            check("min", pa.min(pb), xa.min(xb));
            // Integer lanes from in-range truncations, through each operation.
            let f = [0.0, 1.9, 7.5, 40_000.3, 2e9, 123.999, 3.0, 65_535.5];
            let ints = |isa: Portable| {
                let t = F32x8::load(isa, &f).trunc_i32();
                let m = isa.min_i32(t, isa.splat_i32(50_000));
                let s = isa.add_i32(isa.mul_i32(m, isa.splat_i32(-3)), t);
                (
                    isa.store_i32(t),
                    isa.store_i32(s),
                    F32x8::from_i32(isa, s).to_array(),
                )
            };
            let t = F32x8::load(avx, &f).trunc_i32();
            let m = avx.min_i32(t, avx.splat_i32(50_000));
            let s = avx.add_i32(avx.mul_i32(m, avx.splat_i32(-3)), t);
            let x = (
                avx.store_i32(t),
                avx.store_i32(s),
                F32x8::from_i32(avx, s).to_array(),
            );
            assert_eq!(ints(Portable), x, "integer lanes");
            assert_eq!(pa.lt(pb).sign_bits(), xa.lt(xb).sign_bits(), "sign_bits");
            for by in [1, 2, 4] {
                check("shift_up", pa.shift_up(by, 1.0), xa.shift_up(by, 1.0));
            }
        }
    }
}
