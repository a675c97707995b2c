//! Output files of `plan` and `demo`.
use std::path::Path;

use anyhow::Result;

use goalgrasp::{Pipeline, Plan};

pub fn write_mcap(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<()> {
    Ok(goalgrasp::report::write_mcap(path, pipeline, plan)?)
}

pub fn write_png(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<()> {
    Ok(goalgrasp::report::write_png(path, pipeline, plan)?)
}
