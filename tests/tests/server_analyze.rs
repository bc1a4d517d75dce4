//! `POST /api/v1/analyze` on a real server, on a real port: the real
//! models answer the same JSON as `footfall analyze --json`; bad uploads
//! get a 4xx with a JSON error and the server keeps serving.

use footfall_tests::{data_path, footfall_ok, http, Server};
use serde_json::Value;

/// POSTs `body` and returns (status, JSON body).
fn post(server: &Server, body: &[u8]) -> (u16, Value) {
    let mut resp = http()
        .post(format!("{}/api/v1/analyze", server.url))
        .content_type("model/gltf-binary")
        .send(body)
        .expect("request");
    let status = resp.status().as_u16();
    let text = resp
        .body_mut()
        .with_config()
        .limit(64 << 20)
        .read_to_string()
        .expect("body");
    let json = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("status {status}: body is not JSON ({e}): {text:.200}"));
    (status, json)
}

fn assert_error(status: u16, body: &Value, want: u16, code: &str) {
    assert_eq!(status, want, "{body}");
    assert_eq!(body["error"]["code"], code, "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| !m.is_empty()),
        "{body}"
    );
}

fn healthy(server: &Server) -> bool {
    http()
        .get(format!("{}/healthz", server.url))
        .call()
        .is_ok_and(|r| r.status() == 200)
}

#[test]
fn real_models_answer_what_the_cli_answers() {
    let server = Server::start(&[]);
    for file in ["Fox.glb", "RobotExpressive.glb"] {
        let path = data_path(file);
        let bytes = std::fs::read(&path).unwrap();
        let (status, over_http) = post(&server, &bytes);
        assert_eq!(status, 200, "{file}: {over_http}");
        let cli: Value =
            serde_json::from_str(&footfall_ok(&["analyze", path.to_str().unwrap(), "--json"]))
                .unwrap();
        assert_eq!(over_http, cli, "{file}: HTTP and CLI disagree");
        assert!(!over_http["clips"].as_array().unwrap().is_empty());
    }
}

#[test]
fn compressed_models_answer_what_the_cli_answers() {
    let server = Server::start(&["--demo", "false"]);
    for file in [
        "quaternius_UAL1_Standard.meshopt.glb",
        "quaternius_Mech_Leela.webp_meshopt.glb",
        "quaternius_Mech_Leela.basisu_quantized.glb",
    ] {
        let path = data_path(file);
        let (status, over_http) = post(&server, &std::fs::read(&path).unwrap());
        assert_eq!(status, 200, "{file}: {over_http}");
        let cli: Value =
            serde_json::from_str(&footfall_ok(&["analyze", path.to_str().unwrap(), "--json"]))
                .unwrap();
        assert_eq!(over_http, cli, "{file}: HTTP and CLI disagree");
        let cycles = over_http["clips"].as_array().unwrap().iter();
        assert!(
            cycles.filter(|c| c["kind"] == "cycle").count() >= 2,
            "{file}"
        );
    }
    // A required extension we do not know, used by the skeleton's nodes:
    // refused in one sentence naming it.
    let fox = std::fs::read(data_path("Fox.glb")).unwrap();
    let jlen = u32::from_le_bytes(fox[12..16].try_into().unwrap()) as usize;
    let mut json: Value = serde_json::from_slice(&fox[20..20 + jlen]).unwrap();
    json["extensionsRequired"] = serde_json::json!(["EXT_future_skeleton"]);
    json["nodes"][0]["extensions"] = serde_json::json!({"EXT_future_skeleton": {}});
    let mut text = serde_json::to_vec(&json).unwrap();
    text.resize(text.len().div_ceil(4) * 4, b' ');
    let rest = &fox[20 + jlen..];
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((20 + text.len() + rest.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(rest);
    let (s, b) = post(&server, &glb);
    assert_error(s, &b, 422, "unsupported_extension");
    assert!(
        b["error"]["message"]
            .as_str()
            .unwrap()
            .contains("EXT_future_skeleton"),
        "{b}"
    );
}

#[test]
fn bad_uploads_get_json_errors_and_the_server_keeps_serving() {
    let mut server = Server::start(&["--max-upload-mb", "1"]);
    let fox = std::fs::read(data_path("Fox.glb")).unwrap();

    // Not glTF at all.
    let (s, b) = post(&server, b"hello, this is not a model");
    assert_error(s, &b, 415, "unsupported_media_type");
    let noise: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let (s, b) = post(&server, &noise);
    assert_eq!(s, 415, "{b}");

    // Truncated GLB, at several points.
    for cut in [13, 20, 200, fox.len() / 2] {
        let (s, b) = post(&server, &fox[..cut]);
        assert_error(s, &b, 400, "invalid_model");
    }

    // A GLB whose JSON declares an absurd accessor count.
    let json = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":16}],"bufferViews":[{"buffer":0,"byteLength":16}],"accessors":[{"bufferView":0,"componentType":5126,"count":4000000000,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#;
    let mut glb = Vec::new();
    let pad = (4 - json.len() % 4) % 4;
    let json_len = json.len() + pad;
    let total = 12 + 8 + json_len + 8 + 16;
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json_len as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(json);
    glb.extend(std::iter::repeat_n(b' ', pad));
    glb.extend_from_slice(&16u32.to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&[0u8; 16]);
    let (s, b) = post(&server, &glb);
    assert!((400..500).contains(&s), "{s}: {b}");

    // Well-formed models that cannot walk: 422 with the reason.
    let mut idle_only = footfall::demo::build("biped", &Default::default())
        .unwrap()
        .model;
    idle_only.clips.retain(|c| c.name == "idle");
    let (s, b) = post(&server, &footfall::export::to_glb(&idle_only).unwrap());
    assert_error(s, &b, 422, "no_cycles");
    assert!(
        b["error"]["message"].as_str().unwrap().contains("idle"),
        "{b}"
    );
    let mut still = idle_only.clone();
    still.clips.clear();
    let (s, b) = post(&server, &footfall::export::to_glb(&still).unwrap());
    assert!(s == 422, "{s}: {b}");

    // Too large.
    let too_big = vec![b'{'; (1 << 20) + 10];
    let (s, b) = post(&server, &too_big);
    assert_error(s, &b, 413, "payload_too_large");

    // Still alive, still answering.
    assert!(server.alive());
    assert!(healthy(&server));
    let (s, _) = post(&server, b"{}");
    assert!((400..500).contains(&s));
}

/// A multipart/form-data body with the given (name, bytes) parts.
fn form(parts: &[(&str, &[u8])]) -> (String, Vec<u8>) {
    let boundary = "footfall-test-boundary-7d3f";
    let mut body = Vec::new();
    for (name, bytes) in parts {
        body.extend_from_slice(
            format!(
                "--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"; filename=\"{name}\"\r\nContent-Type: application/octet-stream\r\n\r\n"
            )
            .as_bytes(),
        );
        body.extend_from_slice(bytes);
        body.extend_from_slice(b"\r\n");
    }
    body.extend_from_slice(format!("--{boundary}--\r\n").as_bytes());
    (format!("multipart/form-data; boundary={boundary}"), body)
}

fn post_form(server: &Server, parts: &[(&str, &[u8])]) -> (u16, Value) {
    let (ct, body) = form(parts);
    let mut r = http()
        .post(format!("{}/api/v1/analyze", server.url))
        .header("Content-Type", &ct)
        .send(&body[..])
        .expect("POST");
    (r.status().as_u16(), r.body_mut().read_json().expect("JSON"))
}

#[test]
fn multipart_with_a_rig_file_answers_what_the_cli_answers_with_it() {
    let server = Server::start(&["--demo", "false"]);
    let dir = footfall_tests::scratch_dir("analyze-multipart");
    let fox = data_path("Fox.glb");
    let rig_path = dir.join("fox-rig.json");
    footfall_ok(&[
        "analyze",
        fox.to_str().unwrap(),
        "--write-rig",
        rig_path.to_str().unwrap(),
    ]);
    // Edit the rig as a user would: here, keep only the first two legs.
    let mut rig: Value =
        serde_json::from_str(&std::fs::read_to_string(&rig_path).unwrap()).unwrap();
    rig["legs"].as_array_mut().unwrap().truncate(2);
    std::fs::write(&rig_path, serde_json::to_string_pretty(&rig).unwrap()).unwrap();
    let bytes = std::fs::read(&fox).unwrap();
    let rig_text = std::fs::read(&rig_path).unwrap();
    let (status, over_http) = post_form(&server, &[("model", &bytes), ("rig", &rig_text)]);
    assert_eq!(status, 200, "{over_http}");
    let cli: Value = serde_json::from_str(&footfall_ok(&[
        "analyze",
        fox.to_str().unwrap(),
        "--rig",
        rig_path.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    assert_eq!(over_http, cli);
    assert_eq!(over_http["legs"].as_array().unwrap().len(), 2);
    // Without the rig part: the detected legs, as the plain upload.
    let (status, detected) = post_form(&server, &[("model", &bytes)]);
    let (_, plain) = post(&server, &bytes);
    assert_eq!((status, &detected), (200, &plain));
    // Bad forms.
    let (s, b) = post_form(&server, &[("rig", &rig_text)]);
    assert_error(s, &b, 400, "bad_multipart");
    let (s, b) = post_form(&server, &[("model", &bytes), ("extra", b"x")]);
    assert_error(s, &b, 400, "bad_multipart");
    let (s, b) = post_form(&server, &[("model", &bytes), ("rig", b"{\"legs\": 3}")]);
    assert_error(s, &b, 422, "bad_rig");
    let (s, b) = post_form(&server, &[("model", b"not a model")]);
    assert_error(s, &b, 415, "unsupported_media_type");
    let mut r = http()
        .post(format!("{}/api/v1/analyze", server.url))
        .header("Content-Type", "multipart/form-data; boundary=x")
        .send(&b"--x\r\ngarbage"[..])
        .unwrap();
    assert_eq!(
        r.status().as_u16(),
        400,
        "{}",
        r.body_mut().read_to_string().unwrap()
    );
}
