//! The run's RNG tree: one seed, independent named ChaCha streams.
//!
//! A stream is keyed by SHA-256 of (seed, name) and selected by ChaCha's
//! stream number (the index, e.g. a robot id), so adding a stream never shifts
//! another one's numbers.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

/// The stream `name`/`index` of the tree rooted at `seed`.
pub fn stream(seed: u64, name: &str, index: u64) -> ChaCha8Rng {
    let mut h = Sha256::new();
    h.update(b"broth-rng-v1");
    h.update(seed.to_le_bytes());
    h.update(name.as_bytes());
    let key: [u8; 32] = h.finalize().into();
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(index);
    rng
}
