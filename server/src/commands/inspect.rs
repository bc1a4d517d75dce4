//! `footfall inspect MODEL [--json]`

use crate::load;
use footfall::inspect::Summary;

pub fn run(model: &str, json: bool, bvh_scale: Option<f32>) -> anyhow::Result<()> {
    let m = load::model(model, bvh_scale)?;
    let summary = Summary::of(&m);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", summary.to_text());
    }
    Ok(())
}
