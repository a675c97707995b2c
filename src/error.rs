//! The root package's error type: one enum over every stage.

/// Errors of the pipeline, scene files and readers.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scene file is unreadable or invalid.
    #[error("scene: {0}")]
    Scene(String),
    /// The cloud file could not be read.
    #[error(transparent)]
    Cloud(#[from] crate::io::IoError),
    /// Superquadric recovery failed.
    #[error("fit: {0}")]
    Fit(#[from] sq_fit::Error),
    /// Kinematics or collision setup failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] kinematics::Error),
    /// Grasp generation failed.
    #[error("grasps: {0}")]
    Grasp(#[from] grasp_gen::Error),
    /// An output file could not be written.
    #[error("output: {0}")]
    Output(String),
    /// No grasp could be planned.
    #[error("planning: {0}")]
    Planning(String),
}
