//! Density expressions of hypertextures: a small language of numbers, the coordinates
//! `x y z r`, `+ - * /`, parentheses and building-block functions (noise, fractal sums, shapes,
//! sharpness controls, min/max). Parsed once into a tree (recursive descent, errors with the
//! column), then evaluated per point. The syntax is documented in `docs/hypertextures.md`.

use super::noise::Noise;
use crate::math::Vec3;

/// A function of the language; a closed set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// `noise(f)`: gradient noise of `p * f`.
    Noise,
    /// `fbm(f, octaves)`: fractal sum of noise.
    Fbm,
    /// `turbulence(f, octaves)`: sum of `|noise|` octaves.
    Turbulence,
    /// `sphere(radius)` or `sphere(radius, cx, cy, cz)`: `radius - |p - c|`, positive inside.
    Sphere,
    /// `box(h)` or `box(hx, hy, hz)`: `min_i (h_i - |p_i|)`, positive inside.
    Box,
    /// `torus(R, r)`: `r - dist(p, circle of radius R in the xy plane)`, positive inside.
    Torus,
    /// `bias(b, t)`: `t^(ln b / ln 0.5)` (Perlin): raises or lowers the middle, `bias(b, 0.5) = b`.
    Bias,
    /// `gain(g, t)`: Perlin's S-curve around 0.5, sharper for `g > 0.5`.
    Gain,
    /// `clamp(t, lo, hi)`.
    Clamp,
    /// `smoothstep(e0, e1, t)`: 0 below `e0`, 1 above `e1`, a cubic between.
    Smoothstep,
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
    /// `abs(t)`.
    Abs,
    /// `pow(a, b)` for `a >= 0` (negative bases give 0).
    Pow,
}

const FUNCS: [(&str, Func, &[usize]); 14] = [
    ("noise", Func::Noise, &[1]),
    ("fbm", Func::Fbm, &[2]),
    ("turbulence", Func::Turbulence, &[2]),
    ("sphere", Func::Sphere, &[1, 4]),
    ("box", Func::Box, &[1, 3]),
    ("torus", Func::Torus, &[2]),
    ("bias", Func::Bias, &[2]),
    ("gain", Func::Gain, &[2]),
    ("clamp", Func::Clamp, &[3]),
    ("smoothstep", Func::Smoothstep, &[3]),
    ("min", Func::Min, &[2]),
    ("max", Func::Max, &[2]),
    ("abs", Func::Abs, &[1]),
    ("pow", Func::Pow, &[2]),
];

/// A parsed expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A constant.
    Num(f32),
    /// Coordinate `axis` (0 = x, 1 = y, 2 = z).
    Coord(usize),
    /// Distance from the box centre, `|p|`.
    Radius,
    /// `-a`.
    Neg(Box<Expr>),
    /// `a op b`.
    Binary(char, Box<Expr>, Box<Expr>),
    /// A function call.
    Call(Func, Vec<Expr>),
}

/// Why an expression does not parse; `column` is 1-based.
///
/// ```
/// use volray::math::{Aabb, Vec3};
/// use volray::volume::hypertexture::Hypertexture;
///
/// let cube = Aabb::new(Vec3::ZERO, Vec3::ONE);
/// let err = Hypertexture::new("sphere(0.5) + fbm(2, 99)", cube, 0).unwrap_err();
/// assert!(err.column > 1 && err.message.contains("16"), "{err}");
/// ```
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct ExprError {
    /// Where the problem starts.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// The most octaves a fractal sum may ask for (beyond ~12 they fall below float resolution).
pub const MAX_OCTAVES: u32 = 16;

impl Expr {
    /// Parses `text`.
    pub fn parse(text: &str) -> Result<Expr, ExprError> {
        let mut p = Parser {
            chars: text.chars().collect(),
            pos: 0,
            depth: 0,
            nodes: 0,
        };
        let e = p.sum()?;
        p.skip_space();
        if p.pos < p.chars.len() {
            return Err(p.error(format!("unexpected `{}`", p.chars[p.pos])));
        }
        Ok(e)
    }

    /// The value at `p` (box coordinates, each in [-1, 1] inside the box).
    #[must_use]
    pub fn eval(&self, p: Vec3, noise: &Noise) -> f32 {
        match self {
            Expr::Num(v) => *v,
            Expr::Coord(a) => p[*a],
            Expr::Radius => p.length(),
            Expr::Neg(a) => -a.eval(p, noise),
            Expr::Binary(op, a, b) => {
                let (a, b) = (a.eval(p, noise), b.eval(p, noise));
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    _ => {
                        if b == 0.0 {
                            0.0
                        } else {
                            a / b
                        }
                    }
                }
            }
            Expr::Call(f, args) => call(*f, args, p, noise),
        }
    }
}

/// Lanes of the vector evaluation.
pub const EXPR_LANES: usize = 8;

type Lanes = [f32; EXPR_LANES];

impl Expr {
    /// [`Expr::eval`] for [`EXPR_LANES`] points at once (`p[axis][lane]`): each node computes
    /// all lanes, so the tree is walked once per 8 points and the noise runs as vector code.
    /// The same operations lane by lane, so the same bits.
    #[must_use]
    pub fn eval_lanes(&self, p: &[Lanes; 3], noise: &Noise) -> Lanes {
        match self {
            Expr::Num(v) => [*v; EXPR_LANES],
            Expr::Coord(a) => p[*a],
            Expr::Radius => std::array::from_fn(|i| Vec3::new(p[0][i], p[1][i], p[2][i]).length()),
            Expr::Neg(a) => a.eval_lanes(p, noise).map(|v| -v),
            Expr::Binary(op, a, b) => {
                let (a, b) = (a.eval_lanes(p, noise), b.eval_lanes(p, noise));
                std::array::from_fn(|i| match op {
                    '+' => a[i] + b[i],
                    '-' => a[i] - b[i],
                    '*' => a[i] * b[i],
                    _ => {
                        if b[i] == 0.0 {
                            0.0
                        } else {
                            a[i] / b[i]
                        }
                    }
                })
            }
            Expr::Call(f, args) => call_lanes(*f, args, p, noise),
        }
    }
}

/// [`call`] over lanes. Noise and fractal sums run as lane code; the rest lane by lane through
/// the scalar formulas (cheap next to the noise).
fn call_lanes(f: Func, args: &[Expr], p: &[Lanes; 3], noise: &Noise) -> Lanes {
    let scaled = |freq: &Lanes| {
        let mut q = *p;
        for axis in q.iter_mut() {
            for (v, s) in axis.iter_mut().zip(freq) {
                *v *= s;
            }
        }
        q
    };
    let octaves = || match args[1] {
        Expr::Num(n) => n as u32,
        _ => 1,
    };
    match f {
        Func::Noise => noise.at_lanes(&scaled(&args[0].eval_lanes(p, noise))),
        Func::Fbm => noise.fbm_lanes(&scaled(&args[0].eval_lanes(p, noise)), octaves()),
        Func::Turbulence => {
            noise.turbulence_lanes(&scaled(&args[0].eval_lanes(p, noise)), octaves())
        }
        _ => {
            let values: Vec<Lanes> = args.iter().map(|a| a.eval_lanes(p, noise)).collect();
            std::array::from_fn(|i| {
                let point = Vec3::new(p[0][i], p[1][i], p[2][i]);
                let lane_args: Vec<Expr> = values.iter().map(|v| Expr::Num(v[i])).collect();
                call(f, &lane_args, point, noise)
            })
        }
    }
}

fn call(f: Func, args: &[Expr], p: Vec3, noise: &Noise) -> f32 {
    let arg = |i: usize| args[i].eval(p, noise);
    // Octave counts are checked constants (see `Parser::call`).
    let octaves = || match args[1] {
        Expr::Num(n) => n as u32,
        _ => 1,
    };
    match f {
        Func::Noise => noise.at(p * arg(0)),
        Func::Fbm => noise.fbm(p * arg(0), octaves()),
        Func::Turbulence => noise.turbulence(p * arg(0), octaves()),
        Func::Sphere => {
            let c = if args.len() == 4 {
                Vec3::new(arg(1), arg(2), arg(3))
            } else {
                Vec3::ZERO
            };
            arg(0) - (p - c).length()
        }
        Func::Box => {
            let h = if args.len() == 3 {
                Vec3::new(arg(0), arg(1), arg(2))
            } else {
                Vec3::splat(arg(0))
            };
            (h - p.abs()).min_element()
        }
        Func::Torus => {
            let ring = Vec3::new(p.x, p.y, 0.0).length() - arg(0);
            arg(1) - (ring * ring + p.z * p.z).sqrt()
        }
        Func::Bias => bias(arg(0), arg(1)),
        Func::Gain => {
            let (g, t) = (arg(0), arg(1).clamp(0.0, 1.0));
            if t < 0.5 {
                0.5 * bias(1.0 - g, 2.0 * t)
            } else {
                1.0 - 0.5 * bias(1.0 - g, 2.0 - 2.0 * t)
            }
        }
        Func::Clamp => arg(0).clamp(arg(1).min(arg(2)), arg(2).max(arg(1))),
        Func::Smoothstep => {
            let (e0, e1, t) = (arg(0), arg(1), arg(2));
            if e1 == e0 {
                return if t < e0 { 0.0 } else { 1.0 };
            }
            let s = ((t - e0) / (e1 - e0)).clamp(0.0, 1.0);
            s * s * (3.0 - 2.0 * s)
        }
        Func::Min => arg(0).min(arg(1)),
        Func::Max => arg(0).max(arg(1)),
        Func::Abs => arg(0).abs(),
        Func::Pow => {
            let a = arg(0);
            if a > 0.0 { a.powf(arg(1)) } else { 0.0 }
        }
    }
}

/// Perlin's bias on [0, 1] (inputs clamped; `b` in (0, 1)).
fn bias(b: f32, t: f32) -> f32 {
    let b = b.clamp(1e-4, 1.0 - 1e-4);
    let t = t.clamp(0.0, 1.0);
    if t == 0.0 {
        0.0
    } else {
        t.powf(b.ln() / 0.5f32.ln())
    }
}

struct Parser {
    chars: Vec<char>,
    pos: usize,
    /// Parentheses, calls and unary minuses open around the current position.
    depth: usize,
    /// Operators and operands read so far.
    nodes: usize,
}

/// The most operators and operands an expression may have (its tree is walked recursively,
/// so a chain like `x + x + ...` must stay far from the stack's limit).
pub const MAX_NODES: usize = 1000;

/// The deepest nesting an expression may have; deeper input is refused (rather than
/// overflowing the stack of the recursive parser and evaluator).
pub const MAX_NESTING: usize = 64;

impl Parser {
    fn error(&self, message: String) -> ExprError {
        ExprError {
            column: self.pos + 1,
            message,
        }
    }

    fn skip_space(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_space();
        self.chars.get(self.pos).copied()
    }

    fn sum(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.product()?;
        while let Some(op @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            self.count()?;
            e = Expr::Binary(op, Box::new(e), Box::new(self.product()?));
        }
        Ok(e)
    }

    fn product(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            self.count()?;
            e = Expr::Binary(op, Box::new(e), Box::new(self.unary()?));
        }
        Ok(e)
    }

    fn unary(&mut self) -> Result<Expr, ExprError> {
        if self.peek() == Some('-') {
            self.pos += 1;
            self.enter()?;
            let e = match self.unary()? {
                Expr::Num(v) => Expr::Num(-v),
                e => Expr::Neg(Box::new(e)),
            };
            self.depth -= 1;
            return Ok(e);
        }
        self.atom()
    }

    /// One more operator or operand; refused past [`MAX_NODES`].
    fn count(&mut self) -> Result<(), ExprError> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(self.error(format!("more than {MAX_NODES} operators and operands")));
        }
        Ok(())
    }

    /// One level deeper; refused past [`MAX_NESTING`].
    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.error(format!("nested more than {MAX_NESTING} deep")));
        }
        Ok(())
    }

    fn atom(&mut self) -> Result<Expr, ExprError> {
        self.count()?;
        match self.peek() {
            None => Err(self.error("the expression ends too early".into())),
            Some('(') => {
                self.pos += 1;
                self.enter()?;
                let e = self.sum()?;
                if self.peek() != Some(')') {
                    return Err(self.error("expected `)`".into()));
                }
                self.pos += 1;
                self.depth -= 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() => self.name(),
            Some(c) => Err(self.error(format!("unexpected `{c}`"))),
        }
    }

    fn number(&mut self) -> Result<Expr, ExprError> {
        let start = self.pos;
        while self.pos < self.chars.len() {
            let c = self.chars[self.pos];
            let exponent_sign = (c == '-' || c == '+')
                && matches!(self.chars.get(self.pos.wrapping_sub(1)), Some('e' | 'E'));
            if c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E' || exponent_sign {
                self.pos += 1;
            } else {
                break;
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        text.parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .map(Expr::Num)
            .ok_or(ExprError {
                column: start + 1,
                message: format!("`{text}` is not a number"),
            })
    }

    fn name(&mut self) -> Result<Expr, ExprError> {
        let start = self.pos;
        while self.pos < self.chars.len()
            && (self.chars[self.pos].is_ascii_alphanumeric() || self.chars[self.pos] == '_')
        {
            self.pos += 1;
        }
        let name: String = self.chars[start..self.pos].iter().collect();
        match name.as_str() {
            "x" => return Ok(Expr::Coord(0)),
            "y" => return Ok(Expr::Coord(1)),
            "z" => return Ok(Expr::Coord(2)),
            "r" => return Ok(Expr::Radius),
            _ => {}
        }
        let Some(&(_, func, arities)) = FUNCS.iter().find(|(n, _, _)| *n == name) else {
            let known: Vec<&str> = FUNCS.iter().map(|(n, _, _)| *n).collect();
            return Err(ExprError {
                column: start + 1,
                message: format!(
                    "unknown name `{name}` (coordinates x, y, z, r; functions {})",
                    known.join(", ")
                ),
            });
        };
        self.call(start, &name, func, arities)
    }

    fn call(
        &mut self,
        start: usize,
        name: &str,
        func: Func,
        arities: &[usize],
    ) -> Result<Expr, ExprError> {
        if self.peek() != Some('(') {
            return Err(self.error(format!("`{name}` needs arguments in parentheses")));
        }
        self.pos += 1;
        self.enter()?;
        let mut args = Vec::new();
        if self.peek() != Some(')') {
            loop {
                args.push(self.sum()?);
                match self.peek() {
                    Some(',') => self.pos += 1,
                    Some(')') => break,
                    _ => return Err(self.error("expected `,` or `)`".into())),
                }
            }
        }
        self.pos += 1;
        self.depth -= 1;
        if !arities.contains(&args.len()) {
            let want: Vec<String> = arities.iter().map(|a| a.to_string()).collect();
            return Err(ExprError {
                column: start + 1,
                message: format!(
                    "`{name}` takes {} argument(s), got {}",
                    want.join(" or "),
                    args.len()
                ),
            });
        }
        if matches!(func, Func::Fbm | Func::Turbulence) {
            let ok = matches!(args[1], Expr::Num(n) if n.fract() == 0.0 && (1.0..=MAX_OCTAVES as f32).contains(&n));
            if !ok {
                return Err(ExprError {
                    column: start + 1,
                    message: format!(
                        "`{name}`'s octave count must be a whole number from 1 to {MAX_OCTAVES}"
                    ),
                });
            }
        }
        Ok(Expr::Call(func, args))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(text: &str, p: Vec3) -> f32 {
        Expr::parse(text).unwrap().eval(p, &Noise::new(0))
    }

    #[test]
    fn arithmetic_precedence_and_coordinates() {
        assert_eq!(eval("1 + 2 * 3", Vec3::ZERO), 7.0);
        assert_eq!(eval("(1 + 2) * 3", Vec3::ZERO), 9.0);
        assert_eq!(eval("-x - -2", Vec3::new(0.5, 0.0, 0.0)), 1.5);
        assert_eq!(eval("x * y + z / 2", Vec3::new(2.0, 3.0, 4.0)), 8.0);
        assert_eq!(eval("1e-1 * 10", Vec3::ZERO), 1.0);
        assert!((eval("r", Vec3::new(3.0, 4.0, 0.0)) - 5.0).abs() < 1e-6);
    }

    #[test]
    fn shapes_are_positive_inside() {
        let c = Vec3::new(0.1, -0.2, 0.1);
        assert!(eval("sphere(0.5)", c) > 0.0 && eval("sphere(0.5)", Vec3::ONE) < 0.0);
        assert!((eval("sphere(0.5, 1, 1, 1)", Vec3::ONE) - 0.5).abs() < 1e-6);
        assert!((eval("box(0.5)", c) - 0.3).abs() < 1e-6);
        assert!((eval("box(0.5, 0.25, 1)", c) - 0.05).abs() < 1e-6);
        assert!(eval("torus(0.6, 0.2)", Vec3::new(0.6, 0.0, 0.0)) > 0.19);
        assert!(eval("torus(0.6, 0.2)", Vec3::ZERO) < 0.0);
    }

    #[test]
    fn bias_gain_and_friends() {
        assert!((eval("bias(0.8, 0.5)", Vec3::ZERO) - 0.8).abs() < 1e-5);
        assert!((eval("gain(0.9, 0.5)", Vec3::ZERO) - 0.5).abs() < 1e-5);
        assert!(eval("gain(0.9, 0.4)", Vec3::ZERO) < 0.4);
        assert_eq!(eval("clamp(3, 0, 1)", Vec3::ZERO), 1.0);
        assert_eq!(eval("smoothstep(0, 1, 0.5)", Vec3::ZERO), 0.5);
        assert_eq!(eval("min(1, 2) + max(1, 2) + abs(-3)", Vec3::ZERO), 6.0);
        assert_eq!(eval("pow(2, 3)", Vec3::ZERO), 8.0);
        assert_eq!(eval("1 / 0", Vec3::ZERO), 0.0);
    }

    #[test]
    fn noise_terms_match_the_noise() {
        let n = Noise::new(0);
        let p = Vec3::new(0.3, -0.7, 0.2);
        assert_eq!(eval("noise(4)", p), n.at(p * 4.0));
        assert_eq!(eval("turbulence(2, 5)", p), n.turbulence(p * 2.0, 5));
        assert_eq!(eval("fbm(3, 4)", p), n.fbm(p * 3.0, 4));
    }

    #[test]
    fn lanes_evaluate_like_single_points() {
        let noise = Noise::new(2);
        for text in [
            "smoothstep(0, 0.02, box(0.7)) * smoothstep(0.35, 0.39, 0.5 + fbm(1.6, 3)) * (0.55 + 0.45 * fbm(8, 5))",
            "clamp(2.5 * (sphere(0.7) - 0.45 * turbulence(2.2, 5)), 0, 1)",
            "gain(0.8, bias(0.3, abs(noise(3 + x)))) + torus(0.5, 0.2) / (r - 0.5) + pow(x * x, y)",
            "min(max(sphere(0.55), box(0.85, 0.22, 0.22)), -sphere(0.4, 0.35, -0.35, 0.35))",
        ] {
            let e = Expr::parse(text).unwrap();
            for k in 0..50 {
                let mut p = [[0.0f32; EXPR_LANES]; 3];
                let mut points = [Vec3::ZERO; EXPR_LANES];
                for i in 0..EXPR_LANES {
                    let f = (k * EXPR_LANES + i) as f32;
                    points[i] = Vec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 0.13).sin());
                    (p[0][i], p[1][i], p[2][i]) = (points[i].x, points[i].y, points[i].z);
                }
                let lanes = e.eval_lanes(&p, &noise);
                for i in 0..EXPR_LANES {
                    let single = e.eval(points[i], &noise);
                    assert!(
                        lanes[i] == single || (lanes[i].is_nan() && single.is_nan()),
                        "{text} at {}: {} vs {single}",
                        points[i],
                        lanes[i]
                    );
                }
            }
        }
    }

    #[test]
    fn errors_point_at_the_column() {
        let e = Expr::parse("1 + nosie(2)").unwrap_err();
        assert_eq!(e.column, 5);
        assert!(e.message.contains("nosie"), "{e}");
        assert_eq!(Expr::parse("sphere(1, 2)").unwrap_err().column, 1);
        assert!(
            Expr::parse("sphere(1, 2)")
                .unwrap_err()
                .message
                .contains("1 or 4")
        );
        assert_eq!(Expr::parse("(1 + 2").unwrap_err().column, 7);
        assert_eq!(Expr::parse("1 + ").unwrap_err().column, 5);
        assert_eq!(Expr::parse("2 $ 3").unwrap_err().column, 3);
        assert!(Expr::parse("fbm(2, x)").is_err());
        assert!(Expr::parse("turbulence(2, 40)").is_err());
        assert!(Expr::parse("box").is_err());
        // Deep nesting is refused with a message, not a stack overflow.
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(Expr::parse(&deep).unwrap_err().message.contains("nested"));
        assert!(Expr::parse(&"-".repeat(100_000)).is_err());
        let calls = format!("{}1{}", "abs(".repeat(1000), ")".repeat(1000));
        assert!(Expr::parse(&calls).is_err());
        let chain = format!("{}1", "x + ".repeat(100_000));
        assert!(
            Expr::parse(&chain)
                .unwrap_err()
                .message
                .contains("operators")
        );
        let ok = format!("{}1{}", "(".repeat(60), ")".repeat(60));
        assert_eq!(Expr::parse(&ok).unwrap(), Expr::Num(1.0));
    }
}
