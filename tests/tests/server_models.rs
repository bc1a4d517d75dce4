//! `/api/v1/models` on a real server: an uploaded model is stored under
//! its content hash, survives a restart, and is listed with the
//! built-ins; a bad upload stores nothing.

use footfall_tests::{data_path, http, scratch_dir, Server};
use serde_json::Value;

fn upload(server: &Server, name: &str, body: &[u8]) -> (u16, Value) {
    let mut r = http()
        .post(format!("{}/api/v1/models", server.url))
        .query("name", name)
        .send(body)
        .expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_json().expect("JSON body"))
}

fn list(server: &Server) -> Vec<Value> {
    let mut r = http()
        .get(format!("{}/api/v1/models", server.url))
        .call()
        .expect("request");
    assert_eq!(r.status(), 200);
    let v: Value = r.body_mut().read_json().expect("JSON");
    v.as_array().expect("a list").clone()
}

#[test]
fn uploads_survive_a_restart_and_are_listed_with_the_built_ins() {
    let dir = scratch_dir("server-models");
    let data = dir.to_str().unwrap();
    let fox = std::fs::read(data_path("Fox.glb")).unwrap();

    let server = Server::start(&["--data-dir", data]);
    let (s, first) = upload(&server, "fox", &fox);
    assert_eq!(s, 201, "{first}");
    let id = first["id"].as_str().unwrap().to_owned();
    assert_eq!(id.len(), 64, "a SHA-256 in hex: {id}");
    assert_eq!(first["name"], "fox");
    assert_eq!(first["bytes"], fox.len());
    assert!(first["clips"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c == "Walk"));
    // The same bytes again: the same model, not a new one.
    let (s, again) = upload(&server, "fox again", &fox);
    assert_eq!(s, 200, "{again}");
    assert_eq!(again["id"], id.as_str());
    // Bad uploads are refused and store nothing.
    let (s, b) = upload(&server, "junk", b"not a model");
    assert_eq!(s, 415, "{b}");
    let (s, b) = upload(&server, "cut", &fox[..fox.len() / 3]);
    assert_eq!(s, 400, "{b}");
    drop(server);

    // A new process on the same data directory finds it.
    let server = Server::start(&["--data-dir", data]);
    let models = list(&server);
    let ids: Vec<&str> = models.iter().map(|m| m["id"].as_str().unwrap()).collect();
    for builtin in ["biped", "quadruped", "hexapod"] {
        assert!(ids.contains(&builtin), "{ids:?}");
    }
    let uploads: Vec<&Value> = models.iter().filter(|m| m["kind"] == "upload").collect();
    assert_eq!(uploads.len(), 1, "{uploads:?}");
    assert_eq!(uploads[0]["id"], id.as_str());
    assert_eq!(uploads[0]["name"], "fox");
    let stored = std::fs::read(dir.join("models").join(format!("{id}.glb"))).unwrap();
    assert_eq!(stored, fox);
}

#[test]
fn a_model_file_is_served_for_viewers() {
    let dir = scratch_dir("models-glb");
    let s = Server::start(&["--data-dir", dir.to_str().unwrap(), "--demo", "false"]);
    let fetch = |id: &str| -> (u16, Vec<u8>) {
        let mut r = http()
            .get(format!("{}/api/v1/models/{id}/glb", s.url))
            .call()
            .unwrap();
        (r.status().as_u16(), r.body_mut().read_to_vec().unwrap())
    };
    // A built-in, exported: it imports with the joints the list reports.
    let (status, bytes) = fetch("biped");
    assert_eq!(status, 200);
    let model = footfall::import::gltf::import(&bytes, &mut |_| None).unwrap();
    let listed = list(&s);
    let biped = listed.iter().find(|m| m["id"] == "biped").unwrap();
    assert_eq!(
        model.skeleton.len() as u64,
        biped["joints"].as_u64().unwrap()
    );
    // An upload comes back byte for byte.
    let fox = std::fs::read(data_path("Fox.glb")).unwrap();
    let (_, record) = upload(&s, "fox", &fox);
    let (status, bytes) = fetch(record["id"].as_str().unwrap());
    assert_eq!((status, bytes == fox), (200, true));
    // Unknown or malformed ids are 404 with a JSON error.
    for id in ["dragon", "..%2F..%2Fetc%2Fpasswd", &"0".repeat(64)] {
        let (status, body) = fetch(id);
        assert_eq!(status, 404, "{id}");
        let e: Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(e["error"]["code"], "unknown_model");
    }
}
