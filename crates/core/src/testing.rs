//! Helpers for the crate's own unit tests.

/// Seeded xorshift64 numbers, uniform in [−1, 1): reproducible random cases with no
/// dependency.
pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
