/// Misuse of a solver: bad settings or a problem of the wrong shape.
/// A solve that merely fails to converge returns a [`crate::Status`] instead.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A solver setting is out of its documented range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting's field name.
        name: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// The problem's bounds or dimensions are unusable.
    #[error("invalid problem: {0}")]
    InvalidProblem(String),
}
