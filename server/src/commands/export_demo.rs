//! `footfall export-demo NAME OUT.glb`

use anyhow::Context;
use footfall::demo::{self, DemoOptions};
use std::path::Path;

pub fn run(name: &str, out: &Path, fps: f32) -> anyhow::Result<()> {
    let d = demo::build(
        name,
        &DemoOptions {
            fps,
            ..Default::default()
        },
    )?;
    let bytes = footfall::export::to_glb(&d.model)?;
    std::fs::write(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "wrote {} ({} bytes): {} joints, {} clips, {} meshes",
        out.display(),
        bytes.len(),
        d.model.skeleton.len(),
        d.model.clips.len(),
        d.model.meshes.len()
    );
    Ok(())
}
