use std::path::Path;

use anyhow::Context;
use pano::report::BundleReport;

/// `vispi bundle check DIR [--json]`.
pub fn check(dir: &Path, json: bool) -> anyhow::Result<()> {
    let bundle = pano::BundleDir::open(dir)?;
    let report = BundleReport::of(&bundle)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).context("encoding the report")?
        );
    } else {
        print!("{report}");
    }
    Ok(())
}
