//! The run's RNG tree: one seed, independent ChaCha streams, one per
//! [`Stream`] and index.
//!
//! A stream is keyed by SHA-256 of (seed, the stream's name) and selected by
//! ChaCha's stream number (the index, e.g. a robot id), so adding a stream
//! never shifts another one's numbers.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

/// The closed set of streams a run draws from. The names are part of the
/// results: renaming one changes every number drawn from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The warehouse's layout, or the arena's start spots.
    Layout,
    /// The warehouse's initial stock of buckets and letters.
    Stock,
    /// The words the stations open.
    Words,
    /// Which robots of a population-mix group take action 0 (index: the group).
    PopulationMix,
    /// A robot's avoidance methods (index: the robot).
    RobotMethods,
    /// A robot's selector (index: the robot).
    RobotLearner,
    /// An arena robot's wandering and turn-aways (index: the robot).
    RobotBehaviour,
}

impl Stream {
    /// Every stream.
    pub const ALL: [Stream; 7] = [
        Stream::Layout,
        Stream::Stock,
        Stream::Words,
        Stream::PopulationMix,
        Stream::RobotMethods,
        Stream::RobotLearner,
        Stream::RobotBehaviour,
    ];

    /// The name that keys the stream.
    pub fn name(self) -> &'static str {
        match self {
            Stream::Layout => "layout",
            Stream::Stock => "stock",
            Stream::Words => "words",
            Stream::PopulationMix => "population_mix",
            Stream::RobotMethods => "robot.methods",
            Stream::RobotLearner => "robot.learner",
            Stream::RobotBehaviour => "robot.behaviour",
        }
    }
}

/// The stream `which`/`index` of the tree rooted at `seed`.
pub fn stream(seed: u64, which: Stream, index: u64) -> ChaCha8Rng {
    let mut h = Sha256::new();
    h.update(b"broth-rng-v1");
    h.update(seed.to_le_bytes());
    h.update(which.name().as_bytes());
    let key: [u8; 32] = h.finalize().into();
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(index);
    rng
}

/// One stream per robot, `n` robots.
pub fn per_robot(seed: u64, which: Stream, n: usize) -> Vec<ChaCha8Rng> {
    (0..n as u64).map(|i| stream(seed, which, i)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_by_name_and_index_and_repeat_by_seed() {
        let draw = |s: Stream, i| stream(7, s, i).random::<u64>();
        let mut seen: Vec<u64> = Stream::ALL.iter().map(|&s| draw(s, 0)).collect();
        seen.push(draw(Stream::RobotMethods, 1));
        let n = seen.len();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(
            seen.len(),
            n,
            "every stream and index draws its own numbers"
        );
        assert_eq!(draw(Stream::Stock, 3), draw(Stream::Stock, 3));
        assert_ne!(
            stream(7, Stream::Stock, 0).random::<u64>(),
            stream(8, Stream::Stock, 0).random::<u64>()
        );
    }
}
