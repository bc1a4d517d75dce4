//! Dropping a `.glb` on the page: what to do with a dropped file (upload
//! it, or say in words why not), the server's answers turned into
//! sentences, the spawn request for the new model, and the analysis plots
//! of a model's clips.

use footfall::{analysis::plot, solver::Locomotion};
use glam::Vec3;
use serde_json::Value;

/// Largest file the page sends (the server's default upload limit is
/// larger; this only spares the visitor a long wait for a sure refusal).
pub const MAX_BYTES: usize = 64 << 20;

/// What to do with a drop.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Upload it under this display name.
    Upload { name: String },
    /// Do nothing and tell the visitor why.
    Refuse(String),
}

/// Decides on a dropped file `file_name` of `size` bytes (`None`: the
/// drop carried no file), `online` or not.
pub fn decide(online: bool, file: Option<(&str, usize)>) -> Decision {
    let Some((file_name, size)) = file else {
        return Decision::Refuse("that drop carried no file: drag a .glb model file here".into());
    };
    if !online {
        return Decision::Refuse(format!(
            "'{file_name}' not uploaded: adding a model needs the server, and this page runs offline (open it without ?offline)"
        ));
    }
    let lower = file_name.to_ascii_lowercase();
    let Some(stem) = lower.strip_suffix(".glb").map(|s| &file_name[..s.len()]) else {
        return Decision::Refuse(format!(
            "'{file_name}' is not a .glb file: drop a binary glTF model (.glb)"
        ));
    };
    if size == 0 {
        return Decision::Refuse(format!("'{file_name}' is empty"));
    }
    if size > MAX_BYTES {
        return Decision::Refuse(format!(
            "'{file_name}' is {:.0} MB, more than the {} MB a model may be",
            size as f64 / 1e6,
            MAX_BYTES >> 20
        ));
    }
    let name: String = stem
        .chars()
        .filter(|c| c.is_alphanumeric() || "-_ ".contains(*c))
        .take(64)
        .collect();
    Decision::Upload {
        name: if name.trim().is_empty() {
            "model".into()
        } else {
            name
        },
    }
}

/// The server's words from an error answer (`{"error": {"code",
/// "message"}}`), or the status and whatever it sent.
pub fn server_error(status: u16, body: &[u8]) -> String {
    let v: Option<Value> = serde_json::from_slice(body).ok();
    match v
        .as_ref()
        .and_then(|v| v["error"]["message"].as_str())
        .filter(|m| !m.is_empty())
    {
        Some(m) => m.to_owned(),
        None => {
            let text = String::from_utf8_lossy(body);
            let text = text.trim();
            if text.is_empty() {
                format!("the server answered HTTP {status}")
            } else {
                format!(
                    "the server answered HTTP {status}: {}",
                    text.chars().take(200).collect::<String>()
                )
            }
        }
    }
}

/// What a visitor reads when `file_name` could not be added at `stage`
/// ("uploading", "spawning").
pub fn failure(file_name: &str, stage: &str, why: &str) -> String {
    format!("'{file_name}' could not be added ({stage} failed): {why}")
}

/// The upload's answer (`POST /api/v1/models`, 200 or 201): the model id.
pub fn uploaded_id(status: u16, body: &[u8]) -> Result<String, String> {
    if status != 200 && status != 201 {
        return Err(server_error(status, body));
    }
    serde_json::from_slice::<Value>(body)
        .ok()
        .and_then(|v| v["id"].as_str().map(str::to_owned))
        .ok_or_else(|| "the server's answer named no model".into())
}

/// The body of `POST /api/v1/worlds/{id}/characters` for a dropped model:
/// a wanderer beside `near`.
pub fn spawn_body(model: &str, near: Vec3) -> String {
    serde_json::json!({
        "model": model,
        "position": [near.x + 1.5, 0.0, near.z + 1.5],
        "controller": "wander",
        "radius": 3.0,
    })
    .to_string()
}

/// The spawn's answer (201): the character id.
pub fn spawned_id(status: u16, body: &[u8]) -> Result<u32, String> {
    if status != 201 {
        return Err(server_error(status, body));
    }
    serde_json::from_slice::<Value>(body)
        .ok()
        .and_then(|v| v["id"].as_u64())
        .map(|id| id as u32)
        .ok_or_else(|| "the server's answer named no character".into())
}

/// A model's analysed clips as the panel lists them: (clip name, SVG
/// plot), once per clip (its forwards analysis) in clip order.
pub fn plots(loco: &Locomotion) -> Vec<(String, String)> {
    // Per clip, its motion as played forwards if there is one.
    let mut chosen: Vec<(usize, bool, usize)> = Vec::new();
    for (i, m) in loco.motions.motions().iter().enumerate() {
        match chosen.iter_mut().find(|c| c.0 == m.clip) {
            Some(c) if c.1 && !m.reversed => *c = (m.clip, m.reversed, i),
            Some(_) => {}
            None => chosen.push((m.clip, m.reversed, i)),
        }
    }
    chosen.sort_by_key(|c| c.0);
    chosen
        .into_iter()
        .filter_map(|(_, _, i)| loco.played.get(i))
        .map(|a| (a.name.clone(), plot::svg(a, &loco.rig)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_are_uploaded_only_when_they_can_be() {
        assert_eq!(
            decide(true, Some(("Fox.glb", 162_852))),
            Decision::Upload { name: "Fox".into() }
        );
        assert_eq!(
            decide(true, Some(("my <b>cat</b>.GLB", 10))),
            Decision::Upload {
                name: "my bcatb".into()
            }
        );
        assert_eq!(
            decide(true, Some(("!!.glb", 10))),
            Decision::Upload {
                name: "model".into()
            }
        );
        let refused = |d: Decision| match d {
            Decision::Refuse(why) => why,
            d => panic!("uploaded: {d:?}"),
        };
        assert!(refused(decide(false, Some(("Fox.glb", 10)))).contains("needs the server"));
        assert!(refused(decide(true, Some(("Fox.png", 10)))).contains("not a .glb"));
        assert!(refused(decide(true, Some(("Fox.glb", 0)))).contains("empty"));
        assert!(refused(decide(true, Some(("big.glb", MAX_BYTES + 1)))).contains("MB"));
        assert!(refused(decide(true, None)).contains("no file"));
    }

    #[test]
    fn server_answers_become_words() {
        let body = br#"{"error":{"code":"unsupported_media_type","message":"expected a GLB file (magic \"glTF\") or glTF JSON"}}"#;
        assert_eq!(
            uploaded_id(415, body),
            Err("expected a GLB file (magic \"glTF\") or glTF JSON".into())
        );
        assert_eq!(server_error(502, b""), "the server answered HTTP 502");
        assert_eq!(
            server_error(500, b"oops"),
            "the server answered HTTP 500: oops"
        );
        assert_eq!(
            uploaded_id(201, br#"{"id":"ab12","kind":"upload"}"#),
            Ok("ab12".into())
        );
        assert!(uploaded_id(200, b"{}").is_err());
        assert_eq!(spawned_id(201, br#"{"id":12,"control_token":"x"}"#), Ok(12));
        assert!(spawned_id(
            404,
            br#"{"error":{"code":"not_found","message":"no model 'x'"}}"#
        )
        .unwrap_err()
        .contains("no model"));
        let f = failure("bad.glb", "uploading", "expected a GLB file");
        assert!(f.contains("bad.glb") && f.contains("expected a GLB file"));
        let b: Value = serde_json::from_str(&spawn_body("ab12", Vec3::new(1.0, 0.0, 2.0))).unwrap();
        assert_eq!(b["model"], "ab12");
        assert_eq!(b["controller"], "wander");
        assert_eq!(b["position"][0], 2.5);
    }

    /// Fox.glb, analysed here as the page analyses a drop: a plot per
    /// clip, each an SVG naming its clip.
    #[test]
    fn a_dropped_fox_has_a_plot_per_clip() {
        let dir = std::env::var_os("FOOTFALL_DATA")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| {
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data")
            });
        let path = dir.join("Fox.glb");
        let Ok(bytes) = std::fs::read(&path) else {
            panic!("{} is missing", path.display());
        };
        let a = crate::assets::Asset::from_glb("fox", &bytes).unwrap();
        let p = plots(&a.loco);
        assert!(
            p.len() >= 2,
            "{:?}",
            p.iter().map(|p| &p.0).collect::<Vec<_>>()
        );
        for (name, svg) in &p {
            assert!(svg.starts_with("<svg"), "{name}");
            assert!(svg.contains(name.as_str()));
        }
        let b = crate::assets::Asset::builtin("biped").unwrap();
        let clips: std::collections::BTreeSet<usize> =
            b.loco.motions.motions().iter().map(|m| m.clip).collect();
        assert_eq!(plots(&b.loco).len(), clips.len());
    }
}
