//! Layer 0: which vector kernels the CPU runs, as a type. The explicit AVX2 kernels take an
//! [`Avx2`] token, which only run-time feature detection creates, so a kernel cannot be reached
//! on a CPU that lacks the instructions; code generic over [`Isa`] is instantiated once with
//! [`Portable`] and once with [`Avx2`], and each branch on the token folds away at compile time.

/// An instruction set the packet code is instantiated for.
pub(crate) trait Isa: Copy {
    /// The AVX2 proof when this is the AVX2 instantiation, `None` in the portable one (a
    /// constant after inlining).
    fn avx2(self) -> Option<Avx2>;
}

/// Portable lane loops: every CPU runs them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl Isa for Portable {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        None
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

impl Isa for Avx2 {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        Some(self)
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
        let source = include_str!("simd.rs");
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
