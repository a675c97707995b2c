//! The `goalgrasp` application: the command line ([`cli`]), the pictures and
//! recordings of a plan ([`report`]) and the runner of the paper's study
//! ([`experiment`]: CSV, Markdown report, plots), the Foxglove layout beside a
//! recording ([`foxglove`]); every file they write goes
//! through [`output`], which makes it atomic. The method itself is the
//! `goalgrasp` library; this crate only reads arguments, calls it and writes
//! what it returns, so clap, anyhow, indicatif and plotters live here only.

pub mod batch;
pub mod cli;
pub mod experiment;
pub mod foxglove;
pub mod output;
pub mod report;
