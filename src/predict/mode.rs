//! The one prediction-mode type, and its spellings on every interface.
//!
//! | mode | CLI `--mode`, engine runs (JSON), evaluation reports | database `runs.mode`, HTTP API |
//! |---|---|---|
//! | [`Mode::DailyUpdate`] | `daily-update` | `daily_update` |
//! | [`Mode::NoUpdate`] | `no-update` | `no_update` |
//! | [`Mode::Forecast`] | `forecast` | `forecast` |
//!
//! [`Mode::as_str`] and serde give the first spelling, [`Mode::stored_name`] and the
//! [`stored`] / [`stored_opt`] serde adapters the second; both parse through
//! [`Mode::SPELLINGS`], the table above. The HTTP API writes the second spelling and
//! reads either ([`Mode::from_api`]): a value copied from an evaluation report or a
//! command line is taken as it is.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// How each prediction is started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Every day starts from the previous day's record (seed 001 §3.7.2, step 11a).
    DailyUpdate,
    /// An arc starts from its first record and propagates on; a manoeuvre record starts a
    /// new arc (seed 001 §3.7.3, step 11b).
    NoUpdate,
    /// Evaluation only: from every record, up to a horizon of days ahead within its arc
    /// (what the nightly forecast delivers, scored at every lead).
    Forecast,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 3] = [Mode::DailyUpdate, Mode::NoUpdate, Mode::Forecast];

    /// (mode, CLI/engine/report spelling, database/HTTP API spelling, description).
    pub const SPELLINGS: [(Mode, &'static str, &'static str, &'static str); 3] = [
        (
            Mode::DailyUpdate,
            "daily-update",
            "daily_update",
            "each day from the previous record",
        ),
        (
            Mode::NoUpdate,
            "no-update",
            "no_update",
            "arcs propagated from their first record (a manoeuvre starts a new arc)",
        ),
        (
            Mode::Forecast,
            "forecast",
            "forecast",
            "evaluation: from every record up to --horizon-days ahead within its arc",
        ),
    ];

    fn spelling(self) -> (Mode, &'static str, &'static str, &'static str) {
        Self::SPELLINGS[self as usize]
    }

    /// The CLI, engine-run and evaluation-report spelling (`daily-update`, …).
    pub fn as_str(self) -> &'static str {
        self.spelling().1
    }

    /// The database and HTTP API spelling (`daily_update`, …).
    pub fn stored_name(self) -> &'static str {
        self.spelling().2
    }

    /// One line describing the mode (help texts).
    pub fn description(self) -> &'static str {
        self.spelling().3
    }

    /// Parses a mode the HTTP API reads: its own spelling (`daily_update`) or the CLI's
    /// and the evaluation report's (`daily-update`).
    pub fn from_api(s: &str) -> Result<Self, String> {
        Self::read(s, true).ok_or_else(|| Self::unknown(s, ", or the same with '-' for '_'"))
    }

    /// [`Mode::from_api`] where a prediction run's mode is asked for (a run, the runs
    /// listed, the latest prediction): an unknown spelling's error lists the modes a run
    /// is computed in, `daily_update` and `no_update`. `forecast` is read, for its
    /// caller to refuse with the reason (an evaluation mode: no run is stored in it).
    pub fn from_api_run(s: &str) -> Result<Self, String> {
        Self::read(s, true).ok_or_else(|| {
            format!(
                "unknown mode '{}' (expected {} or {}, or the same with '-' for '_')",
                crate::domain::shown(s),
                Mode::DailyUpdate.stored_name(),
                Mode::NoUpdate.stored_name()
            )
        })
    }

    /// Parses the database spelling.
    pub fn from_stored(s: &str) -> Result<Self, String> {
        Self::read(s, false).ok_or_else(|| Self::unknown(s, ""))
    }

    /// The mode spelled `s` in the stored spelling, or also in the CLI's when
    /// `cli_spelling`.
    fn read(s: &str, cli_spelling: bool) -> Option<Self> {
        Self::SPELLINGS
            .iter()
            .find(|(_, name, stored, _)| *stored == s || (cli_spelling && *name == s))
            .map(|(m, ..)| *m)
    }

    /// "unknown mode 's' (expected daily_update, no_update, forecast{also})".
    fn unknown(s: &str, also: &str) -> String {
        let names: Vec<&str> = Self::SPELLINGS.iter().map(|(_, _, n, _)| *n).collect();
        format!(
            "unknown mode '{}' (expected {}{also})",
            crate::domain::shown(s),
            names.join(", ")
        )
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::SPELLINGS
            .iter()
            .find(|(_, name, _, _)| *name == s)
            .map(|(m, ..)| *m)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::SPELLINGS.iter().map(|(_, n, _, _)| *n).collect();
                format!(
                    "unknown mode {:?} (expected {})",
                    crate::domain::shown(s),
                    names.join(", ")
                )
            })
    }
}

impl Serialize for Mode {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Mode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Serde adapter for the database / HTTP API spelling: `#[serde(with = "stored")]`.
pub mod stored {
    use super::Mode;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialises `daily_update`, ….
    pub fn serialize<S: Serializer>(m: &Mode, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(m.stored_name())
    }

    /// Parses `daily_update`, … or `daily-update`, … of a prediction run
    /// ([`Mode::from_api_run`]).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Mode, D::Error> {
        let s = String::deserialize(d)?;
        Mode::from_api_run(&s).map_err(serde::de::Error::custom)
    }
}

/// [`stored`] for an optional mode: `#[serde(default, with = "stored_opt")]`.
pub mod stored_opt {
    use super::Mode;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialises `null` or `daily_update`, ….
    pub fn serialize<S: Serializer>(m: &Option<Mode>, s: S) -> Result<S::Ok, S::Error> {
        match m {
            Some(m) => s.serialize_str(m.stored_name()),
            None => s.serialize_none(),
        }
    }

    /// Parses an absent/`null` mode or one of either spelling of a prediction run
    /// ([`Mode::from_api_run`]).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Mode>, D::Error> {
        match Option::<String>::deserialize(d)? {
            Some(s) => Mode::from_api_run(&s)
                .map(Some)
                .map_err(serde::de::Error::custom),
            None => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mode_has_one_row_of_spellings() {
        for (i, m) in Mode::ALL.into_iter().enumerate() {
            assert_eq!(Mode::SPELLINGS[i].0, m);
            assert_eq!(m.as_str().parse::<Mode>().unwrap(), m);
            assert_eq!(Mode::from_stored(m.stored_name()).unwrap(), m);
            assert_eq!(
                serde_json::to_value(m).unwrap(),
                serde_json::Value::String(m.as_str().into())
            );
        }
        assert_eq!(Mode::DailyUpdate.stored_name(), "daily_update");
        assert_eq!(Mode::NoUpdate.as_str(), "no-update");
        assert!("daily_update".parse::<Mode>().is_err());
        assert!(Mode::from_stored("daily-update").is_err());
    }

    #[test]
    fn the_api_reads_either_spelling_and_writes_its_own() {
        for m in Mode::ALL {
            assert_eq!(Mode::from_api(m.stored_name()), Ok(m));
            assert_eq!(Mode::from_api(m.as_str()), Ok(m));
            let read: Mode = stored::deserialize(serde_json::Value::from(m.as_str())).unwrap();
            assert_eq!(read, m);
        }
        let mut written = serde_json::Serializer::new(Vec::new());
        stored::serialize(&Mode::DailyUpdate, &mut written).unwrap();
        assert_eq!(written.into_inner(), b"\"daily_update\"");
        assert!(Mode::from_api("daily update").is_err());
    }
}
