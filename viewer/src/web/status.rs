//! What the page reports about itself: `window.footfall` for tests and
//! scripts, and the status line a visitor reads (errors in words).

use glam::Vec3;
use wasm_bindgen::JsValue;

#[derive(Default)]
pub struct Status {
    pub webgl2: bool,
    pub mode: &'static str,
    pub connected: bool,
    pub frames_drawn: u64,
    pub frames_received: u64,
    pub reconnects: u32,
    pub tick: u64,
    pub characters: usize,
    pub own_character: Option<u32>,
    pub own_position: Option<Vec3>,
    pub following: Option<u32>,
    /// Per-frame work in wasm (input, decode, interpolate, pose, upload,
    /// draw calls), smoothed, ms.
    pub work_ms: f64,
    /// Of which: the world's update (network events, decoding,
    /// interpolation, posing, the bone rows), and handing the frame to
    /// WebGL (bone upload, draw calls).
    pub update_ms: f64,
    pub draw_ms: f64,
    /// Of `draw_ms`: uploading the bone matrices (the rest is draw calls).
    pub upload_ms: f64,
    /// Meshes drawn with their glTF base colour texture in the last frame.
    pub textured_meshes: u32,
    /// Textures on the GPU: decoded by the browser, and in the page.
    pub textures_by_browser: u32,
    pub textures_in_page: u32,
    /// Running totals, ms, for averages over any interval (a test reads
    /// them twice): work, update and decoding (per `frames_decoded`).
    pub totals: Totals,
    /// Decoding one frame (all its characters), smoothed, ms.
    pub decode_ms: f64,
    /// Frames dropped undecoded (older ones of a batch, lost baselines,
    /// models loading).
    pub frames_skipped: u64,
    pub error: Option<String>,
    /// The network panel (online only).
    pub net: Option<Net>,
    /// The visitor's predicted character (online, once predicting).
    pub prediction: Option<crate::own::OwnStats>,
    /// The debug views on (F, N, P, B, C, I or the panel).
    pub views: crate::views::Views,
    /// What the debug views drew in the last frame.
    pub drawn: Drawn,
    /// The analysis plot shown: the model and clip, and how many clips
    /// the panel lists.
    pub plot_model: Option<String>,
    pub plot_clip: Option<String>,
    /// What became of the last dropped model.
    pub upload: Option<Upload>,
    /// Whether a gamepad is connected (its left stick steers).
    pub gamepad: bool,
}

/// Items the debug views drew in the last frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct Drawn {
    /// Flight-path points and current-foot markers, and legs in flight.
    pub flight_markers: usize,
    pub flight_legs: usize,
    /// Blend-graph dots (motions and the current velocity).
    pub blend_dots: usize,
    /// Cycle-graph samples (all legs).
    pub cycle_samples: usize,
    /// Clips the plot's <select> lists.
    pub plot_clips: usize,
}

/// A dropped model's progress.
#[derive(Clone, Debug, Default)]
pub struct Upload {
    pub file: String,
    /// "uploading", "spawning", "done" or "error".
    pub stage: &'static str,
    /// The server's id of the model, once uploaded.
    pub model: Option<String>,
    /// Its character, once spawned.
    pub character: Option<u32>,
    /// What the visitor reads.
    pub message: String,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct Totals {
    pub work_ms: f64,
    pub update_ms: f64,
    pub draw_ms: f64,
    pub upload_ms: f64,
    pub decode_ms: f64,
    pub frames_decoded: u64,
}

/// The network panel's figures.
#[derive(Clone, Copy, Debug, Default)]
pub struct Net {
    pub frames_per_second: f64,
    pub bytes_per_second: f64,
    pub rtt_ms: Option<f64>,
    pub delay_ms: f64,
}

fn set(o: &js_sys::Object, k: &str, v: JsValue) {
    let _ = js_sys::Reflect::set(o, &JsValue::from_str(k), &v);
}

fn opt_u32(v: Option<u32>) -> JsValue {
    v.map_or(JsValue::NULL, |x| JsValue::from(x))
}

impl Status {
    /// Writes `window.footfall` and the status line.
    pub fn publish(&self) {
        let Some(window) = web_sys::window() else {
            return;
        };
        let o = js_sys::Object::new();
        set(&o, "webgl2", self.webgl2.into());
        set(&o, "mode", self.mode.into());
        set(&o, "connected", self.connected.into());
        set(&o, "framesDrawn", (self.frames_drawn as f64).into());
        set(&o, "framesReceived", (self.frames_received as f64).into());
        set(&o, "reconnects", self.reconnects.into());
        set(&o, "tick", (self.tick as f64).into());
        set(&o, "characters", (self.characters as u32).into());
        set(&o, "ownCharacter", opt_u32(self.own_character));
        set(&o, "following", opt_u32(self.following));
        set(&o, "workMs", self.work_ms.into());
        set(&o, "decodeMs", self.decode_ms.into());
        set(&o, "updateMs", self.update_ms.into());
        set(&o, "drawMs", self.draw_ms.into());
        set(&o, "uploadMs", self.upload_ms.into());
        set(&o, "texturedMeshes", self.textured_meshes.into());
        let tx = js_sys::Object::new();
        set(&tx, "byBrowser", self.textures_by_browser.into());
        set(&tx, "inPage", self.textures_in_page.into());
        set(&o, "texturesLoaded", tx.into());
        let t = js_sys::Object::new();
        set(&t, "workMs", self.totals.work_ms.into());
        set(&t, "updateMs", self.totals.update_ms.into());
        set(&t, "drawMs", self.totals.draw_ms.into());
        set(&t, "uploadMs", self.totals.upload_ms.into());
        set(&t, "decodeMs", self.totals.decode_ms.into());
        set(
            &t,
            "framesDecoded",
            (self.totals.frames_decoded as f64).into(),
        );
        set(&o, "totals", t.into());
        set(&o, "framesSkipped", (self.frames_skipped as f64).into());
        let pos = self.own_position.map_or(JsValue::NULL, |p| {
            js_sys::Array::of3(&p.x.into(), &p.y.into(), &p.z.into()).into()
        });
        set(&o, "ownPosition", pos);
        set(
            &o,
            "error",
            self.error
                .as_deref()
                .map_or(JsValue::NULL, JsValue::from_str),
        );
        if let Some(n) = self.net {
            let net = js_sys::Object::new();
            set(&net, "framesPerSecond", n.frames_per_second.into());
            set(&net, "bytesPerSecond", n.bytes_per_second.into());
            set(&net, "rttMs", n.rtt_ms.map_or(JsValue::NULL, JsValue::from));
            set(&net, "delayMs", n.delay_ms.into());
            set(&o, "net", net.into());
        }
        if let Some(p) = self.prediction {
            let js = js_sys::Object::new();
            set(&js, "corrections", (p.corrections as f64).into());
            set(&js, "lastShift", p.last_shift.into());
            set(&js, "maxShift", p.max_shift.into());
            set(&js, "lastError", p.last_error.into());
            set(&js, "maxError", p.max_error.into());
            set(&js, "pending", (p.pending as u32).into());
            set(&js, "lastResponse", opt_u32(p.last_response));
            set(&js, "maxResponse", p.max_response.into());
            set(&js, "movesSent", (p.moves_sent as f64).into());
            set(&o, "prediction", js.into());
        }
        let v = js_sys::Object::new();
        for (name, _) in crate::views::ALL {
            set(&v, name, self.views.get(name).into());
        }
        set(&o, "views", v.into());
        let d = js_sys::Object::new();
        let dr = &self.drawn;
        set(&d, "flightMarkers", (dr.flight_markers as u32).into());
        set(&d, "flightLegs", (dr.flight_legs as u32).into());
        set(&d, "blendDots", (dr.blend_dots as u32).into());
        set(&d, "cycleSamples", (dr.cycle_samples as u32).into());
        set(&d, "plotClips", (dr.plot_clips as u32).into());
        set(&o, "drawn", d.into());
        let text = |v: &Option<String>| v.as_deref().map_or(JsValue::NULL, JsValue::from_str);
        set(&o, "plotModel", text(&self.plot_model));
        set(&o, "plotClip", text(&self.plot_clip));
        if let Some(u) = &self.upload {
            let js = js_sys::Object::new();
            set(&js, "file", u.file.as_str().into());
            set(&js, "stage", u.stage.into());
            set(&js, "model", text(&u.model));
            set(&js, "character", opt_u32(u.character));
            set(&js, "message", u.message.as_str().into());
            set(&o, "upload", js.into());
        }
        set(&o, "gamepad", self.gamepad.into());
        set(&window, "footfall", o.into());
        if self.frames_drawn % 15 == 1 {
            self.show(&window);
            self.show_net(&window);
        }
    }

    fn show_net(&self, window: &web_sys::Window) {
        let Some(el) = window.document().and_then(|d| d.get_element_by_id("net")) else {
            return;
        };
        let text = match (self.views.net, self.net) {
            (true, Some(n)) => format!(
                "round trip {} · {:.0} frames/s · {:.1} kB/s · others drawn {:.0} ms behind · prediction: {} · frame work {:.2} ms",
                n.rtt_ms.map_or("–".into(), |r| format!("{r:.0} ms")),
                n.frames_per_second,
                n.bytes_per_second / 1000.0,
                n.delay_ms,
                self.prediction.map_or("–".into(), |p| format!(
                    "{} moves ahead, last correction {:.1} mm (largest {:.1} mm)",
                    p.pending,
                    p.last_shift * 1000.0,
                    p.max_shift * 1000.0
                )),
                self.work_ms
            ),
            (true, None) => format!("offline · frame work {:.2} ms", self.work_ms),
            (false, _) => String::new(),
        };
        el.set_text_content(Some(&text));
        let _ = el.set_attribute("class", if self.views.net { "shown" } else { "" });
    }

    fn show(&self, window: &web_sys::Window) {
        let Some(el) = window
            .document()
            .and_then(|d| d.get_element_by_id("status"))
        else {
            return;
        };
        let line = match &self.error {
            Some(e) => format!("⚠ {e}"),
            None if self.mode == "offline" => format!(
                "offline · {} characters · tick {} · WASD drives your character · drag to turn the camera, wheel to zoom, click a character to follow it · F footprints · N network · P flight paths · B blend graph · C cycles · I clip plot",
                self.characters, self.tick
            ),
            None if self.connected => format!(
                "connected · {} characters · tick {} · WASD drives your character · drag to turn the camera, wheel to zoom, click a character to follow it · F footprints · N network · P flight paths · B blend graph · C cycles · I clip plot · drop a .glb to add it",
                self.characters, self.tick
            ),
            None => "connecting…".to_owned(),
        };
        el.set_text_content(Some(&line));
        let _ = el.set_attribute("class", if self.error.is_some() { "error" } else { "" });
    }
}

/// Shows a fatal error (no WebGL2, a panic) on the page and in
/// `window.footfall.error`.
pub fn fatal(webgl2: bool, message: &str) {
    let status = Status {
        webgl2,
        error: Some(message.to_owned()),
        frames_drawn: 1,
        ..Default::default()
    };
    status.publish();
}
