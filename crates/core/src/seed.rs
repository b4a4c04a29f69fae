//! Named random streams derived from one run seed, so that adding a consumer shifts no other
//! stream and every learner seed owns its generator (results do not depend on thread count).

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator used everywhere: portable and fast.
pub type Rng = Xoshiro256PlusPlus;

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The stream `label`/`index` of run seed `seed`.
pub fn stream(seed: u64, label: &str, index: u64) -> Rng {
    // FNV-1a of the label, then three rounds of splitmix to mix seed, label and index.
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in label.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01B3);
    }
    let x = splitmix64(splitmix64(splitmix64(seed) ^ h) ^ index);
    Xoshiro256PlusPlus::seed_from_u64(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, "w0", 3).r#gen();
        let b: u64 = stream(7, "w0", 3).r#gen();
        let c: u64 = stream(7, "w0", 4).r#gen();
        let d: u64 = stream(7, "order", 3).r#gen();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
