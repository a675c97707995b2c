//! The `goalgrasp` application: the command line ([`cli`]), the pictures and
//! recordings of a plan ([`report`]) and the runner of the paper's study
//! ([`experiment`]: CSV, Markdown report, plots). The method itself is the
//! `goalgrasp` library; this crate only reads arguments, calls it and writes
//! what it returns, so clap, anyhow, indicatif and plotters live here only.

pub mod cli;
pub mod experiment;
pub mod report;
