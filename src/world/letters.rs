//! Letters (character and colour), the shipped dictionary and word drawing.

use rand::Rng;
use std::sync::LazyLock;

/// The word list shipped in the repository (Debian's wamerican 2020.12.07-2,
/// SCOWL size 50; see `data/WORDS-README.md` and `data/WORDS-LICENSE.txt`):
/// every word of the list made only of lower-case a–z, 63,875 words of 1–22
/// letters, mean length 8.28.
const WORDS: &str = include_str!("../../data/words.txt");

/// The dictionary's words, split out of [`WORDS`] once per process (a
/// sweep builds thousands of worlds). The file holds one word of a–z per
/// line and nothing else (a test checks it), so splitting at the line
/// breaks is all it takes.
static WORD_LIST: LazyLock<Vec<&'static [u8]>> = LazyLock::new(|| {
    (WORDS.as_bytes().split(|&b| b == b'\n'))
        .filter(|w| !w.is_empty())
        .collect()
});

/// A kind of letter: character and colour packed as `ch * colors + colour`.
/// Two letters are interchangeable exactly when their types are equal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct LetterType(pub u16);

/// Draws letters and words: the dictionary and the colour distribution.
#[derive(Debug, Clone)]
pub struct Alphabet {
    words: &'static [&'static [u8]],
    /// Cumulative colour weights ∝ 1/k, k = 1..=colors, normalised to 1.
    color_cdf: Vec<f64>,
    colors: u16,
}

impl Alphabet {
    /// The shipped dictionary with `colors` colours.
    pub fn new(colors: u32) -> Self {
        let words = WORD_LIST.as_slice();
        assert!(!words.is_empty(), "the shipped dictionary is empty");
        let total: f64 = (1..=colors).map(|k| 1.0 / k as f64).sum();
        let mut acc = 0.0;
        let color_cdf = (1..=colors)
            .map(|k| {
                acc += 1.0 / k as f64 / total;
                acc
            })
            .collect();
        Alphabet {
            words,
            color_cdf,
            colors: colors as u16,
        }
    }

    /// Number of distinct letter types (26 characters × colours).
    pub fn n_types(&self) -> usize {
        26 * self.colors as usize
    }

    /// The type of character `ch` (0..26) in colour `color`.
    pub fn letter(&self, ch: u8, color: u16) -> LetterType {
        LetterType(ch as u16 * self.colors + color)
    }

    /// Character (b'a'..=b'z') and colour of a type.
    pub fn decode(&self, t: LetterType) -> (char, u16) {
        (
            (b'a' + (t.0 / self.colors) as u8) as char,
            t.0 % self.colors,
        )
    }

    fn draw_color<R: Rng>(&self, rng: &mut R) -> u16 {
        let u: f64 = rng.random();
        self.color_cdf
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.color_cdf.len() - 1) as u16
    }

    /// A word drawn uniformly from the dictionary, each letter with its own colour.
    pub fn draw_word<R: Rng>(&self, rng: &mut R) -> Vec<LetterType> {
        let w = self.words[rng.random_range(0..self.words.len())];
        w.iter()
            .map(|&b| self.letter(b - b'a', self.draw_color(rng)))
            .collect()
    }

    /// A letter distributed like the letters of words: a random letter of a
    /// random word, with a random colour. Used for the initial stock.
    pub fn draw_letter<R: Rng>(&self, rng: &mut R) -> LetterType {
        let w = self.words[rng.random_range(0..self.words.len())];
        let b = w[rng.random_range(0..w.len())];
        self.letter(b - b'a', self.draw_color(rng))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped word list is what [`WORD_LIST`] assumes: one word of
    /// lower-case a–z per line, all 63,875 of them, ending in a line break.
    #[test]
    fn the_word_list_is_one_clean_word_per_line() {
        assert!(WORDS.ends_with('\n'));
        let lines: Vec<&str> = WORDS.lines().collect();
        assert_eq!(lines.len(), 63_875);
        for (k, w) in lines.iter().enumerate() {
            assert!(
                !w.is_empty() && w.bytes().all(|b| b.is_ascii_lowercase()),
                "data/words.txt line {}: {w:?} is not a word of a-z",
                k + 1
            );
        }
        assert_eq!(WORD_LIST.len(), lines.len());
        assert!(
            WORD_LIST
                .iter()
                .zip(&lines)
                .all(|(a, b)| *a == b.as_bytes())
        );
    }
}
