//! The closed set of tables a run writes, and their names: the file
//! `<name>.parquet` of a run folder, the dataset folder `<name>/` of a sweep.

use std::fmt;
use std::str::FromStr;

/// A table of a run's results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Table {
    /// One row per run: parameters, ids and run metrics.
    Runs,
    /// One row per robot.
    Robots,
    /// One row per closed cycle; written on request (`--cycles`).
    Cycles,
    /// One row per time bin; written on request (`--series SECONDS`).
    Series,
}

impl Table {
    /// Every table, in the order folders are listed.
    pub const ALL: [Table; 4] = [Table::Runs, Table::Robots, Table::Cycles, Table::Series];

    /// Every table in the order a run writes them: the optional ones between
    /// `robots` and `runs`, and `runs` last, so that a run of a sweep is
    /// finished only once its `runs` part is in place.
    pub const WRITE_ORDER: [Table; 4] = [Table::Robots, Table::Cycles, Table::Series, Table::Runs];

    /// The table's name: `runs`, `robots`, `cycles` or `series`.
    pub fn name(self) -> &'static str {
        match self {
            Table::Runs => "runs",
            Table::Robots => "robots",
            Table::Cycles => "cycles",
            Table::Series => "series",
        }
    }

    /// The table's file in a run folder, e.g. `runs.parquet`.
    pub fn file_name(self) -> &'static str {
        match self {
            Table::Runs => "runs.parquet",
            Table::Robots => "robots.parquet",
            Table::Cycles => "cycles.parquet",
            Table::Series => "series.parquet",
        }
    }

    /// Whether the table is written only on request (`cycles`, `series`).
    pub fn is_optional(self) -> bool {
        matches!(self, Table::Cycles | Table::Series)
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is no table's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown table `{0}`; the tables are runs, robots, cycles and series")]
pub struct UnknownTable(pub String);

impl FromStr for Table {
    type Err = UnknownTable;
    fn from_str(s: &str) -> Result<Table, UnknownTable> {
        Table::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| UnknownTable(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_runs_is_written_last() {
        for t in Table::ALL {
            assert_eq!(t.name().parse::<Table>(), Ok(t));
            assert_eq!(t.file_name(), format!("{t}.parquet"));
            assert!(Table::WRITE_ORDER.contains(&t));
        }
        assert_eq!(Table::WRITE_ORDER.last(), Some(&Table::Runs));
        assert!("run".parse::<Table>().is_err());
    }
}
