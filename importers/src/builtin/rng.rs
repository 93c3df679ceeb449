//! The seeded generator of the built-in scenes (the runtime's [`SplitMix64`]) and a
//! lattice hash for texture noise.

pub(crate) use gait_runtime::seed::SplitMix64;

/// Integer hash of a lattice point and a salt to [0, 1), for texture noise that must not
/// depend on draw order.
pub(crate) fn hash01(x: i32, y: i32, salt: u32) -> f32 {
    let mut r = SplitMix64::new(((x as u32 as u64) << 32 | y as u32 as u64) ^ ((salt as u64) << 17).wrapping_mul(0x2545_F491_4F6C_DD1D));
    r.unit()
}
