//! [`RunId`]: the name that keeps one run's services apart from every other run's.

/// Longest run id, bytes: iceoryx2 service names are bounded, and the longest suffix here
/// (`/heartbeat/controller`) must still fit.
pub const MAX_RUN_ID_LEN: usize = 64;

/// A checked run id: 1 to [`MAX_RUN_ID_LEN`] ASCII letters, digits, `-` or `_`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunId(String);

/// Why a run id is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RunIdError {
    /// Empty or longer than [`MAX_RUN_ID_LEN`].
    #[error("run id must be 1 to {MAX_RUN_ID_LEN} characters, got {0}")]
    Length(usize),
    /// A character outside `[A-Za-z0-9_-]`.
    #[error("run id {0:?} may hold only letters, digits, '-' and '_'")]
    Character(String),
}

impl RunId {
    /// A fresh id for this process: its pid and the clock, unique on this machine.
    pub fn fresh() -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        Self(format!("{}-{:x}", std::process::id(), nanos & 0xFFFF_FFFF))
    }

    /// The id as given.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The service `vnplv/<run>/<suffix>`.
    pub fn service(&self, suffix: &str) -> String {
        format!("vnplv/{}/{suffix}", self.0)
    }
}

impl std::str::FromStr for RunId {
    type Err = RunIdError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.is_empty() || s.len() > MAX_RUN_ID_LEN {
            return Err(RunIdError::Length(s.len()));
        }
        if !s
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
        {
            return Err(RunIdError::Character(s.into()));
        }
        Ok(Self(s.into()))
    }
}

impl std::fmt::Display for RunId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_checked() {
        let id: RunId = "ci-7_a".parse().unwrap();
        assert_eq!(id.service("command"), "vnplv/ci-7_a/command");
        assert_eq!("".parse::<RunId>(), Err(RunIdError::Length(0)));
        assert!("a/b".parse::<RunId>().is_err());
        assert!("x".repeat(65).parse::<RunId>().is_err());
        assert!(RunId::fresh().as_str().parse::<RunId>().is_ok());
    }
}
